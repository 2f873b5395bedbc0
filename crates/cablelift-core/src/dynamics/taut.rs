//! The paper's reduced model (2)–(5): payload pose and cable directions, every cable taut.

use nalgebra::{Matrix3, Matrix6, Rotation3, Vector3, Vector6};

use crate::control::robot::attach_acceleration;
use crate::error::{Error, Result};
use crate::math::hat;
use crate::model::Team;

/// Accelerations of the taut model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TautAccelerations {
    /// ẍ_L in I, m/s².
    pub payload_acceleration: Vector3<f64>,
    /// Ω̇_L in L, rad/s².
    pub payload_angular_acceleration: Vector3<f64>,
}

/// (2)–(5): given the payload attitude `r_l` and angular velocity `omega_l`, each cable's direction
/// `xi[k]` (unit, robot to attach point, in I) and `omega[k] = ξ_k × ξ̇_k`, and each robot's
/// thrust vector `thrust[k] = f_k R_k e3` (N, in I), returns ẍ_L and Ω̇_L and writes ω̇_k into
/// `omega_dot`. Every cable is taken taut (the model's assumption; see `cable_tensions`).
///
/// (2)–(3) are linear in `y = [ẍ_L + g e3; Ω̇_L]`: `M y = b` with the symmetric positive
/// definite 6×6 `M` of EQUATIONS §1, solved by Cholesky; ω̇_k follows from (4).
#[allow(clippy::too_many_arguments)]
pub fn taut_accelerations(
    team: &Team,
    gravity: f64,
    r_l: &Rotation3<f64>,
    omega_l: &Vector3<f64>,
    xi: &[Vector3<f64>],
    omega: &[Vector3<f64>],
    thrust: &[Vector3<f64>],
    omega_dot: &mut [Vector3<f64>],
) -> Result<TautAccelerations> {
    let n = team.len();
    for (name, len) in [
        ("xi", xi.len()),
        ("omega", omega.len()),
        ("thrusts", thrust.len()),
        ("omega_dot", omega_dot.len()),
    ] {
        if len != n {
            return Err(Error::InvalidInput(format!(
                "{name} has {len} rows, the team has {n} robots"
            )));
        }
    }
    let r = r_l.matrix();
    let j_l = &team.payload.inertia;
    let omega_hat = hat(omega_l);
    let mut m = Matrix6::zeros();
    m.fixed_view_mut::<3, 3>(0, 0)
        .copy_from(&(Matrix3::identity() * team.payload.mass));
    m.fixed_view_mut::<3, 3>(3, 3).copy_from(j_l);
    let mut b = Vector6::zeros();
    let mut b2 = -(omega_hat * (j_l * omega_l));
    for (k, robot) in team.robots.iter().enumerate() {
        let (mk, lk, rho) = (robot.mass, robot.cable_length, &robot.attach_point);
        let xxt = xi[k] * xi[k].transpose();
        let r_rho_hat = r * hat(rho);
        // M11 += m ξξᵀ; M12 −= m ξξᵀ R ρ̂; M22 += m (R ρ̂)ᵀ ξξᵀ (R ρ̂).
        let m12 = -(xxt * r_rho_hat) * mk;
        let mut m11 = m.fixed_view_mut::<3, 3>(0, 0);
        m11 += xxt * mk;
        let mut m12_view = m.fixed_view_mut::<3, 3>(0, 3);
        m12_view += m12;
        let mut m21_view = m.fixed_view_mut::<3, 3>(3, 0);
        m21_view += m12.transpose();
        let mut m22 = m.fixed_view_mut::<3, 3>(3, 3);
        m22 += r_rho_hat.transpose() * xxt * r_rho_hat * mk;
        // w_k = ξξᵀ u_k − m l ‖ω‖² ξ − m ξξᵀ R Ω̂² ρ
        let w = xxt * thrust[k]
            - xi[k] * (mk * lk * omega[k].norm_squared())
            - xxt * (r * (omega_hat * (omega_hat * rho))) * mk;
        let mut b1 = b.fixed_view_mut::<3, 1>(0, 0);
        b1 += w;
        b2 += hat(rho) * (r.transpose() * w);
    }
    b.fixed_view_mut::<3, 1>(3, 0).copy_from(&b2);
    let y = m
        .cholesky()
        .ok_or_else(|| {
            Error::InvalidInput("the taut model's mass matrix is not positive definite".into())
        })?
        .solve(&b);
    let y1: Vector3<f64> = y.fixed_rows::<3>(0).into();
    let payload_angular_acceleration: Vector3<f64> = y.fixed_rows::<3>(3).into();
    for (k, robot) in team.robots.iter().enumerate() {
        // (16) with the model's accelerations: a_k = ẍ_L + g e3 − R_L ρ̂_k Ω̇_L + R_L Ω̂_L² ρ_k.
        let a_k = attach_acceleration(
            &y1,
            r_l,
            omega_l,
            &payload_angular_acceleration,
            &robot.attach_point,
        );
        // (4) m_k l_k ω̇_k = ξ̂_k (m_k a_k − u_k)
        omega_dot[k] =
            xi[k].cross(&(a_k * robot.mass - thrust[k])) / (robot.mass * robot.cable_length);
    }
    Ok(TautAccelerations {
        payload_acceleration: y1 - Vector3::z() * gravity,
        payload_angular_acceleration,
    })
}

/// Cable tensions of the taut model, `T_k = ξ_kᵀ(m_k a_k − u_k) + m_k l_k ‖ω_k‖²` (N); a cable
/// is taut while its tension is positive.
#[allow(clippy::too_many_arguments)]
pub fn cable_tensions(
    team: &Team,
    gravity: f64,
    r_l: &Rotation3<f64>,
    omega_l: &Vector3<f64>,
    xi: &[Vector3<f64>],
    omega: &[Vector3<f64>],
    thrust: &[Vector3<f64>],
    accelerations: &TautAccelerations,
    tensions: &mut [f64],
) {
    let y1 = accelerations.payload_acceleration + Vector3::z() * gravity;
    for (k, robot) in team.robots.iter().enumerate() {
        let a_k = attach_acceleration(
            &y1,
            r_l,
            omega_l,
            &accelerations.payload_angular_acceleration,
            &robot.attach_point,
        );
        tensions[k] = xi[k].dot(&(a_k * robot.mass - thrust[k]))
            + robot.mass * robot.cable_length * omega[k].norm_squared();
    }
}

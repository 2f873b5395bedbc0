//! (9)–(10): the cable forces on the payload that produce a desired wrench.
//!
//! `P = [I₃ … I₃; ρ̂_1 … ρ̂_n]` maps the cable forces in L to the wrench about the payload's
//! centre of mass. With rank(P) = 6 the minimum-norm forces are `P† w = Pᵀ (P Pᵀ)⁻¹ w`: one 6×6
//! Cholesky solve with `P Pᵀ` factored once per team, then `μ_k^L = y₁ + y₂ × ρ_k` for
//! `y = (P Pᵀ)⁻¹ w` (the k-th block of `Pᵀ y` is `y₁ + ρ̂_kᵀ y₂`).

use nalgebra::{Cholesky, Const, Matrix3, Matrix6, Rotation3, SMatrix, Vector3, Vector6};

use crate::error::{Error, Result};
use crate::math::{eigenvalue_range6, hat};

/// Smallest ratio λ_min/λ_max of `P Pᵀ` taken as rank 6. Collinear attach points give exactly
/// zero; 1e-9 leaves room for rounding in attach points of any sensible size.
pub const RANK_TOLERANCE: f64 = 1e-9;

/// `P Pᵀ` of (10), `P = [I₃ … I₃; ρ̂_1 … ρ̂_n]` (6 × 3n), accumulated block by block so that no
/// 6 × 3n matrix is formed. It is positive definite exactly when rank(P) = 6.
#[must_use]
pub fn allocation_gram(rho: &[Vector3<f64>]) -> Matrix6<f64> {
    let mut gram = Matrix6::zeros();
    for r in rho {
        let mut block = SMatrix::<f64, 6, 3>::zeros();
        block
            .fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&Matrix3::identity());
        block.fixed_view_mut::<3, 3>(3, 0).copy_from(&hat(r));
        gram += block * block.transpose();
    }
    gram
}

/// The allocation of one team, with `P Pᵀ` factored.
#[derive(Debug, Clone)]
pub struct Allocation {
    gram: Cholesky<f64, Const<6>>,
}

impl Allocation {
    /// For attach points `rho` (in L, m). Refused when rank(P) < 6.
    pub fn new(rho: &[Vector3<f64>]) -> Result<Self> {
        let gram = allocation_gram(rho);
        let range = eigenvalue_range6(&gram);
        if rho.len() < 3 || range.is_none_or(|(lo, hi)| lo <= RANK_TOLERANCE * hi) {
            return Err(Error::InvalidInput(format!(
                "the {} attach points leave rank(P) < 6: the cables cannot apply every wrench",
                rho.len()
            )));
        }
        let gram = gram
            .cholesky()
            .ok_or_else(|| Error::InvalidInput("P Pᵀ is not positive definite".into()))?;
        Ok(Self { gram })
    }

    /// (9): `μ_k,des = R_L (P† [R_Lᵀ F; M])_k` for the force `force` (N, in I) and the moment
    /// `moment` (N m, in L); writes one force per attach point into `mu` (N, in I).
    pub fn distribute(
        &self,
        rho: &[Vector3<f64>],
        r_l: &Rotation3<f64>,
        force: &Vector3<f64>,
        moment: &Vector3<f64>,
        mu: &mut [Vector3<f64>],
    ) {
        let (y1, y2) = self.solve_gram(&(r_l.inverse() * force), moment);
        for (m, r) in mu.iter_mut().zip(rho) {
            *m = r_l * (y1 + y2.cross(r));
        }
    }

    /// `y = (P Pᵀ)⁻¹ [f; m]` split in its force and moment halves; the k-th block of `Pᵀ y`
    /// is then `y₁ + y₂ × ρ_k`.
    fn solve_gram(&self, f: &Vector3<f64>, m: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
        let y = self.gram.solve(&Vector6::new(f.x, f.y, f.z, m.x, m.y, m.z));
        (
            Vector3::new(y[0], y[1], y[2]),
            Vector3::new(y[3], y[4], y[5]),
        )
    }

    /// (9) with the cables kept within `max_angle` (rad) of vertical: of the cable forces that
    /// apply the wrench, the one nearest the minimum-norm forces with every force inside the
    /// cone of half-angle `max_angle` about +z (I). P's null space — internal forces between
    /// the cables — is what moves: the wrench stays exact. Found by Dykstra's alternating
    /// projections between the wrench's affine set (through `P†`) and the cones (closed form);
    /// returns the largest angle left (rad), above `max_angle` only when no such forces exist.
    /// `work` needs `3 n` entries; with fewer, the minimum-norm forces are returned.
    #[allow(clippy::too_many_arguments)]
    pub fn distribute_within_angle(
        &self,
        rho: &[Vector3<f64>],
        r_l: &Rotation3<f64>,
        force: &Vector3<f64>,
        moment: &Vector3<f64>,
        max_angle: f64,
        mu: &mut [Vector3<f64>],
        work: &mut [Vector3<f64>],
    ) -> f64 {
        self.distribute(rho, r_l, force, moment, mu);
        let angle = |v: &Vector3<f64>| v.xy().norm().atan2(v.z);
        if mu.iter().all(|m| angle(m) <= max_angle) {
            return mu.iter().map(angle).fold(0.0, f64::max);
        }
        let n = rho.len();
        if work.len() < 3 * n {
            return mu.iter().map(angle).fold(0.0, f64::max);
        }
        let t = max_angle.tan();
        // Dykstra: x ← P_affine(y + p); p ← y + p − x; y ← P_cone(x + q); q ← x + q − y.
        let (corrections, rest) = work.split_at_mut(n);
        let (x, cone_corr) = rest.split_at_mut(n);
        corrections.fill(Vector3::zeros());
        cone_corr.fill(Vector3::zeros());
        for _ in 0..200 {
            // Cone step on mu (+ its correction) into x.
            for k in 0..n {
                let v = mu[k] + cone_corr[k];
                x[k] = project_cone(&v, t);
                cone_corr[k] = v - x[k];
            }
            // Affine step: the forces nearest x (+ correction) that apply the wrench.
            for k in 0..n {
                mu[k] = x[k] + corrections[k];
            }
            self.project_affine(rho, r_l, force, moment, mu);
            for k in 0..n {
                corrections[k] = x[k] + corrections[k] - mu[k];
            }
            if mu.iter().all(|m| angle(m) <= max_angle + 1e-9) {
                break;
            }
        }
        mu.iter().map(angle).fold(0.0, f64::max)
    }

    /// `μ ← μ − P†(P μ − w)` in L: the nearest forces that apply the wrench (force in I,
    /// moment in L).
    fn project_affine(
        &self,
        rho: &[Vector3<f64>],
        r_l: &Rotation3<f64>,
        force: &Vector3<f64>,
        moment: &Vector3<f64>,
        mu: &mut [Vector3<f64>],
    ) {
        // Residual wrench in L.
        let mut f = -(r_l.inverse() * force);
        let mut m = -moment;
        for (v, r) in mu.iter().zip(rho) {
            let v_l = r_l.inverse() * v;
            f += v_l;
            m += r.cross(&v_l);
        }
        let (y1, y2) = self.solve_gram(&f, &m);
        for (v, r) in mu.iter_mut().zip(rho) {
            *v -= r_l * (y1 + y2.cross(r));
        }
    }
}

/// Projection onto the cone `‖v_xy‖ ≤ t v_z` (half-angle atan t about +z).
fn project_cone(v: &Vector3<f64>, t: f64) -> Vector3<f64> {
    let r = v.xy().norm();
    if r <= t * v.z {
        return *v;
    }
    if t * r <= -v.z {
        return Vector3::zeros();
    }
    let alpha = (t * r + v.z) / (1.0 + t * t);
    let radial = if r > 0.0 {
        v.xy() / r
    } else {
        nalgebra::Vector2::zeros()
    };
    Vector3::new(alpha * t * radial.x, alpha * t * radial.y, alpha)
}

/// (9)–(10) in one call (factors `P Pᵀ` each time; use [`Allocation`] in a loop).
pub fn distribute_wrench(
    rho: &[Vector3<f64>],
    r_l: &Rotation3<f64>,
    force: &Vector3<f64>,
    moment: &Vector3<f64>,
) -> Result<Vec<Vector3<f64>>> {
    let allocation = Allocation::new(rho)?;
    let mut mu = vec![Vector3::zeros(); rho.len()];
    allocation.distribute(rho, r_l, force, moment, &mut mu);
    Ok(mu)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use proptest::prelude::*;

    fn points(n: usize) -> impl Strategy<Value = Vec<Vector3<f64>>> {
        prop::collection::vec(
            prop::array::uniform3(-0.5f64..0.5).prop_map(Vector3::from),
            n,
        )
    }

    fn vec3() -> impl Strategy<Value = Vector3<f64>> {
        prop::array::uniform3(-5.0f64..5.0).prop_map(Vector3::from)
    }

    proptest! {
        #[test]
        fn the_forces_produce_the_wrench_with_minimum_norm(
            rho in (3usize..10).prop_flat_map(points),
            axis in vec3(), force in vec3(), moment in vec3(),
            perturbation in prop::collection::vec(vec3(), 10),
        ) {
            let r_l = Rotation3::new(axis * 0.3);
            let Ok(mu) = distribute_wrench(&rho, &r_l, &force, &moment) else {
                return Ok(()); // a degenerate draw (rank < 6) is refused
            };
            // Σ μ_k = F and Σ ρ_k × (R_Lᵀ μ_k) = M.
            let total: Vector3<f64> = mu.iter().sum();
            let torque: Vector3<f64> = rho.iter().zip(&mu).map(|(r, m)| r.cross(&(r_l.inverse() * m))).sum();
            assert_relative_eq!(total, force, epsilon = 1e-9 * (1.0 + force.norm()));
            assert_relative_eq!(torque, moment, epsilon = 1e-8 * (1.0 + moment.norm()));
            // Adding internal forces (a null-space vector of P) only increases the norm.
            let dz = &perturbation[..rho.len()];
            // Its null-space part: dz − P†P dz (in L), which applies no wrench.
            let dw = distribute_wrench(&rho, &Rotation3::identity(), &dz.iter().sum(),
                                       &rho.iter().zip(dz).map(|(r, d)| r.cross(d)).sum()).unwrap();
            let null: Vec<Vector3<f64>> = dz.iter().zip(&dw).map(|(d, w)| r_l * (d - w)).collect();
            let norm = |v: &[Vector3<f64>]| v.iter().map(|x| x.norm_squared()).sum::<f64>();
            let moved: Vec<Vector3<f64>> = mu.iter().zip(&null).map(|(m, z)| m + z * 0.1).collect();
            prop_assert!(norm(&moved) >= norm(&mu) - 1e-12);
        }
    }

    #[test]
    fn cables_are_kept_within_the_angle_with_the_same_wrench() {
        // Six cables and a large yaw moment: the minimum-norm forces lean far from vertical.
        let rho: Vec<Vector3<f64>> = (0..6)
            .map(|k| {
                let a = std::f64::consts::PI * k as f64 / 3.0;
                Vector3::new(0.45 * a.cos(), 0.45 * a.sin(), 0.011)
            })
            .collect();
        let allocation = Allocation::new(&rho).unwrap();
        let r_l = Rotation3::from_euler_angles(0.02, -0.01, 0.3);
        let force = Vector3::new(0.8, -0.3, 4.9);
        let moment = Vector3::new(0.05, -0.02, 0.4);
        let mut free = vec![Vector3::zeros(); 6];
        allocation.distribute(&rho, &r_l, &force, &moment, &mut free);
        let angle = |v: &Vector3<f64>| v.xy().norm().atan2(v.z);
        let free_max = free.iter().map(angle).fold(0.0, f64::max);
        let limit = 0.3;
        assert!(
            free_max > limit,
            "the test needs a case the minimum norm leaves outside: {free_max}"
        );
        let mut mu = vec![Vector3::zeros(); 6];
        let mut work = vec![Vector3::zeros(); 18];
        let worst = allocation
            .distribute_within_angle(&rho, &r_l, &force, &moment, limit, &mut mu, &mut work);
        assert!(worst <= limit + 1e-6, "largest angle {worst}");
        // Same wrench, to rounding.
        let total: Vector3<f64> = mu.iter().sum();
        let torque: Vector3<f64> = rho
            .iter()
            .zip(&mu)
            .map(|(r, m)| r.cross(&(r_l.inverse() * m)))
            .sum();
        assert_relative_eq!(total, force, epsilon = 1e-9);
        assert_relative_eq!(torque, moment, epsilon = 1e-9);
        // The minimum norm is the least total force; the constrained one pays for its angles.
        let norm = |v: &[Vector3<f64>]| v.iter().map(|x| x.norm_squared()).sum::<f64>();
        assert!(norm(&mu) > norm(&free));
        // Within the angle already: the minimum-norm forces are returned unchanged.
        let worst = allocation.distribute_within_angle(
            &rho,
            &r_l,
            &force,
            &Vector3::zeros(),
            1.2,
            &mut mu,
            &mut work,
        );
        allocation.distribute(&rho, &r_l, &force, &Vector3::zeros(), &mut free);
        assert_eq!(mu, free);
        assert!(worst <= 1.2);
    }

    #[test]
    fn collinear_points_are_refused() {
        let rho = [
            Vector3::new(-1.0, 0.0, 0.0),
            Vector3::zeros(),
            Vector3::new(1.0, 0.0, 0.0),
        ];
        assert!(Allocation::new(&rho).is_err());
    }
}

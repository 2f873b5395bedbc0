//! The payload controller (6)–(8): the force and moment the cables must apply to the payload.

use nalgebra::{Matrix3, Rotation3, Vector3};

use crate::config::PayloadGains;
use crate::math::{angular_velocity_error, attitude_error};

/// The payload's pose and rates as the controller sees them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PayloadPose {
    /// x_L in I, m.
    pub position: Vector3<f64>,
    /// ẋ_L in I, m/s.
    pub velocity: Vector3<f64>,
    /// R_L.
    pub attitude: Rotation3<f64>,
    /// Ω_L in L, rad/s.
    pub angular_velocity: Vector3<f64>,
}

/// What the payload should do now: position and derivatives (I), and attitude with angular
/// velocity and acceleration (desired frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PayloadTarget {
    pub position: Vector3<f64>,
    pub velocity: Vector3<f64>,
    pub acceleration: Vector3<f64>,
    pub attitude: Rotation3<f64>,
    pub angular_velocity: Vector3<f64>,
    pub angular_acceleration: Vector3<f64>,
}

/// The output of (6)–(7).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PayloadCommand {
    /// a_L,c of (6), including `g e3`, in I, m/s².
    pub acceleration: Vector3<f64>,
    /// F_des = m_L a_L,c, in I, N.
    pub force: Vector3<f64>,
    /// M_des in L, N m.
    pub moment: Vector3<f64>,
}

/// (6)–(8) with an integral of the position error, bounded on each axis (anti-windup).
#[derive(Debug, Clone, PartialEq)]
pub struct PayloadController {
    kp: Vector3<f64>,
    kd: Vector3<f64>,
    ki: Vector3<f64>,
    kr: Vector3<f64>,
    komega: Vector3<f64>,
    integral_limit: f64,
    mass: f64,
    inertia: Matrix3<f64>,
    gravity: f64,
    integral: Vector3<f64>,
}

impl PayloadController {
    #[must_use]
    pub fn new(gains: &PayloadGains, mass: f64, inertia: Matrix3<f64>, gravity: f64) -> Self {
        Self {
            kp: Vector3::from(gains.kp),
            kd: Vector3::from(gains.kd),
            ki: Vector3::from(gains.ki),
            kr: Vector3::from(gains.kr),
            komega: Vector3::from(gains.komega),
            integral_limit: gains.integral_limit,
            mass,
            inertia,
            gravity,
            integral: Vector3::zeros(),
        }
    }

    /// ∫ e_x dτ so far, m s.
    #[must_use]
    pub fn integral(&self) -> Vector3<f64> {
        self.integral
    }

    /// Forgets the integral (at a phase change).
    pub fn reset(&mut self) {
        self.integral = Vector3::zeros();
    }

    /// One control step of `dt` seconds: integrates e_x (clamped to ±`integral_limit` on each
    /// axis) and returns (6)–(7).
    pub fn update(
        &mut self,
        pose: &PayloadPose,
        target: &PayloadTarget,
        dt: f64,
    ) -> PayloadCommand {
        // (8) errors, "desired minus actual".
        let e_x = target.position - pose.position;
        let e_v = target.velocity - pose.velocity;
        let limit = Vector3::repeat(self.integral_limit);
        self.integral = (self.integral + e_x * dt).sup(&-limit).inf(&limit);
        // (6)
        let acceleration = self.kp.component_mul(&e_x)
            + self.kd.component_mul(&e_v)
            + self.ki.component_mul(&self.integral)
            + target.acceleration
            + Vector3::z() * self.gravity;
        // (7)
        let e_r = attitude_error(&pose.attitude, &target.attitude);
        let e_omega = angular_velocity_error(
            &pose.attitude,
            &target.attitude,
            &pose.angular_velocity,
            &target.angular_velocity,
        );
        let rel = pose.attitude.inverse() * target.attitude;
        let omega_d = rel * target.angular_velocity;
        let moment = self.kr.component_mul(&e_r)
            + self.komega.component_mul(&e_omega)
            + self.inertia * (rel * target.angular_acceleration)
            + omega_d.cross(&(self.inertia * omega_d));
        PayloadCommand {
            acceleration,
            force: acceleration * self.mass,
            moment,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fixtures::{payload_gains, payload_mass_inertia};
    use approx::assert_relative_eq;

    fn controller() -> PayloadController {
        let (mass, inertia) = payload_mass_inertia();
        PayloadController::new(&payload_gains(), mass, inertia, 9.81)
    }

    fn level(position: Vector3<f64>) -> PayloadPose {
        PayloadPose {
            position,
            velocity: Vector3::zeros(),
            attitude: Rotation3::identity(),
            angular_velocity: Vector3::zeros(),
        }
    }

    fn target(position: Vector3<f64>) -> PayloadTarget {
        PayloadTarget {
            position,
            velocity: Vector3::zeros(),
            acceleration: Vector3::zeros(),
            attitude: Rotation3::identity(),
            angular_velocity: Vector3::zeros(),
            angular_acceleration: Vector3::zeros(),
        }
    }

    #[test]
    fn on_target_at_rest_it_asks_for_the_weight_only() {
        let mut c = controller();
        let p = Vector3::new(0.1, -0.2, 0.3);
        let cmd = c.update(&level(p), &target(p), 0.004);
        assert_relative_eq!(
            cmd.force,
            Vector3::new(0.0, 0.0, 0.25 * 9.81),
            epsilon = 1e-15
        );
        assert!(cmd.moment.norm() < 1e-15);
    }

    #[test]
    fn errors_enter_with_their_gains_and_the_integral_is_bounded() {
        let mut c = controller();
        let cmd = c.update(
            &level(Vector3::zeros()),
            &target(Vector3::new(0.1, 0.0, -0.2)),
            0.004,
        );
        // K_p e_x + K_i ∫e_x: 3.08·0.1 + 0.5·0.1·0.004 on x, 6.25·(−0.2) + 1.0·(−0.2·0.004) on z.
        assert_relative_eq!(
            cmd.acceleration.x,
            3.08 * 0.1 + 0.5 * 0.1 * 0.004,
            epsilon = 1e-12
        );
        assert_relative_eq!(
            cmd.acceleration.z,
            9.81 - 6.25 * 0.2 - 0.2 * 0.004,
            epsilon = 1e-12
        );
        for _ in 0..100_000 {
            c.update(
                &level(Vector3::zeros()),
                &target(Vector3::new(0.1, 0.0, -0.2)),
                0.004,
            );
        }
        assert_relative_eq!(c.integral(), Vector3::new(0.1, 0.0, -0.1), epsilon = 1e-15);
    }

    #[test]
    fn a_small_tilt_is_opposed_by_the_attitude_gain() {
        let mut c = controller();
        let mut pose = level(Vector3::zeros());
        pose.attitude = Rotation3::from_euler_angles(0.01, 0.0, 0.0); // rolled +0.01 rad
        let cmd = c.update(&pose, &target(Vector3::zeros()), 0.004);
        // e_R ≈ −0.01 about x, so M_x ≈ −K_R,x · 0.01 (sin 0.01 exactly).
        assert_relative_eq!(cmd.moment.x, -0.55 * 0.01f64.sin(), epsilon = 1e-12);
    }

    #[test]
    fn on_a_spinning_target_the_moment_is_the_feedforward() {
        let mut c = controller();
        let w = Vector3::new(0.1, 0.2, 0.5);
        let dw = Vector3::new(0.3, -0.1, 0.2);
        let mut pose = level(Vector3::zeros());
        pose.angular_velocity = w;
        let mut t = target(Vector3::zeros());
        t.angular_velocity = w;
        t.angular_acceleration = dw;
        let cmd = c.update(&pose, &t, 0.004);
        // Euler's equation: M = J Ω̇ + Ω × J Ω.
        let j = payload_mass_inertia().1;
        assert_relative_eq!(cmd.moment, j * dw + w.cross(&(j * w)), epsilon = 1e-15);
    }
}

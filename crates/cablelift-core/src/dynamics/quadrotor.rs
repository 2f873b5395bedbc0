//! Quadrotor rotors: thrust and moments from rotor speeds, first-order speed lag, limits.
//!
//! X layout: rotor i sits at angle π/4 + iπ/2 from the body x axis, `arm_length` from the
//! centre (0 front-left, 1 rear-left, 2 rear-right, 3 front-right, seen from above with x
//! forward and z up). Rotors 0 and 2 spin counter-clockwise seen from above, so their drag
//! pushes the body clockwise (yaw moment −k_m ω²); rotors 1 and 3 spin clockwise (+k_m ω²).

use nalgebra::Vector3;

use crate::model::{Robot, Rotor};

pub use crate::control::mixer::YAW_SIGN;

/// Position of rotor i in the body frame, m (z = 0).
#[must_use]
pub fn rotor_position(arm_length: f64, i: usize) -> Vector3<f64> {
    let angle = std::f64::consts::FRAC_PI_4 + i as f64 * std::f64::consts::FRAC_PI_2;
    Vector3::new(arm_length * angle.cos(), arm_length * angle.sin(), 0.0)
}

/// Total thrust (N, along body z) and moment (N m, body frame) of four rotors at `speeds`
/// (rad/s).
#[must_use]
pub fn rotor_wrench(robot: &Robot, speeds: &[f64; 4]) -> (f64, Vector3<f64>) {
    let kf = robot.rotor.thrust_coefficient;
    let km = robot.rotor.moment_coefficient;
    // Arm projection on each body axis: rotor i is at (±a, ±a) with a = L/√2.
    let a = robot.arm_length * std::f64::consts::FRAC_1_SQRT_2;
    let f = speeds.map(|w| kf * w * w);
    let thrust = f.iter().sum();
    // x_i = a·[+, −, −, +], y_i = a·[+, +, −, −]; M = Σ r_i × f_i e3 + Σ s_i k_m ω_i² e3.
    let mx = a * (f[0] + f[1] - f[2] - f[3]);
    let my = -a * (f[0] - f[1] - f[2] + f[3]);
    let mz = km
        * (0..4)
            .map(|i| YAW_SIGN[i] * speeds[i] * speeds[i])
            .sum::<f64>();
    (thrust, Vector3::new(mx, my, mz))
}

/// The speed a rotor settles at for a command `c`, rad/s: the command within the rotor's range,
/// or zero for a command of zero (the rotor disarmed, as a robot on the ground stops it).
#[must_use]
#[inline]
pub fn commanded_speed(rotor: &Rotor, c: f64) -> f64 {
    if c == 0.0 {
        0.0
    } else {
        c.clamp(rotor.speed_min, rotor.speed_max)
    }
}

/// Advances rotor speeds by `dt` towards `command`: the command is clamped to the rotor's speed
/// range ([`commanded_speed`]), then followed with the exact solution of `τ ω̇ = ω_cmd − ω`
/// over the step. `decay` is `exp(−dt/τ)`, computed once per model.
#[inline]
pub fn rotor_step(rotor: &Rotor, speeds: &mut [f64; 4], command: &[f64; 4], decay: f64) {
    for (w, &c) in speeds.iter_mut().zip(command) {
        let target = commanded_speed(rotor, c);
        *w = target + (*w - target) * decay;
    }
}

/// The common speed of four rotors that gives `thrust` newtons, clamped to the speed range.
#[must_use]
pub fn speed_for_thrust(rotor: &Rotor, thrust: f64) -> f64 {
    (thrust.max(0.0) / (4.0 * rotor.thrust_coefficient))
        .sqrt()
        .clamp(rotor.speed_min, rotor.speed_max)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::load_scenario;
    use approx::assert_relative_eq;

    #[test]
    fn wrench_matches_the_sum_over_rotors() {
        let s = load_scenario("circle").unwrap();
        let robot = &s.team.robots[0];
        let speeds = [900.0, 1100.0, 1300.0, 1500.0];
        let (thrust, moment) = rotor_wrench(robot, &speeds);
        // Independent sum: r_i × (0, 0, f_i) + yaw terms.
        let mut expected = Vector3::zeros();
        let mut total = 0.0;
        for (i, &w) in speeds.iter().enumerate() {
            let f = robot.rotor.thrust_coefficient * w * w;
            total += f;
            expected += rotor_position(robot.arm_length, i).cross(&Vector3::new(0.0, 0.0, f));
            expected.z += YAW_SIGN[i] * robot.rotor.moment_coefficient * w * w;
        }
        assert_relative_eq!(thrust, total, epsilon = 1e-12);
        assert_relative_eq!(moment, expected, epsilon = 1e-12);
    }

    #[test]
    fn equal_speeds_give_no_moment_and_max_speed_the_max_thrust() {
        let s = load_scenario("circle").unwrap();
        let robot = &s.team.robots[0];
        let (_, moment) = rotor_wrench(robot, &[1000.0; 4]);
        assert!(moment.norm() < 1e-15);
        let (thrust, _) = rotor_wrench(robot, &[robot.rotor.speed_max; 4]);
        assert_relative_eq!(thrust, robot.max_thrust(), epsilon = 1e-12);
    }

    #[test]
    fn speed_lag_is_first_order_and_saturates() {
        let s = load_scenario("circle").unwrap();
        let rotor = s.team.robots[0].rotor;
        let dt: f64 = 1e-3;
        let decay = (-dt / rotor.time_constant).exp();
        let mut speeds = [rotor.speed_min; 4];
        let command = [1e6; 4]; // far above the limit: the target is speed_max
        let steps = (rotor.time_constant / dt).round() as usize;
        for _ in 0..steps {
            rotor_step(&rotor, &mut speeds, &command, decay);
        }
        // After one time constant: 1 − e⁻¹ of the way from speed_min to speed_max.
        let expected = rotor.speed_max
            - (rotor.speed_max - rotor.speed_min)
                * (-(steps as f64) * dt / rotor.time_constant).exp();
        assert_relative_eq!(speeds[0], expected, epsilon = 1e-9);
        for _ in 0..10_000 {
            rotor_step(&rotor, &mut speeds, &command, decay);
        }
        assert!(speeds.iter().all(|&w| w <= rotor.speed_max));
        assert_relative_eq!(speed_for_thrust(&rotor, 1e9), rotor.speed_max);
    }
}

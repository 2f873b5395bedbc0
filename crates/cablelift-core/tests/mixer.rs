//! The rotor mixer against the plant's own rotor model: the speeds it commands produce the
//! thrust and moment asked for, and saturation gives up yaw first.

use approx::assert_relative_eq;
use cablelift_core::control::mixer::Mixer;
use cablelift_core::dynamics::quadrotor::rotor_wrench;
use cablelift_core::model::load_scenario;
use nalgebra::Vector3;

#[test]
fn feasible_commands_are_reproduced_exactly() {
    let s = load_scenario("circle").unwrap();
    let robot = &s.team.robots[0];
    let mixer = Mixer::new(robot);
    let moment = Vector3::new(0.02, -0.015, 0.002);
    let speeds = mixer.speeds(3.0, &moment);
    let (thrust, m) = rotor_wrench(robot, &speeds);
    assert_relative_eq!(thrust, 3.0, epsilon = 1e-12);
    assert_relative_eq!(m, moment, epsilon = 1e-12);
}

#[test]
fn saturation_gives_up_yaw_before_roll_and_pitch() {
    let s = load_scenario("circle").unwrap();
    let robot = &s.team.robots[0];
    let mixer = Mixer::new(robot);
    // Near full thrust, a large yaw demand cannot fit; roll and pitch still do.
    let moment = Vector3::new(0.01, 0.01, 0.05);
    let speeds = mixer.speeds(3.9, &moment);
    let (thrust, m) = rotor_wrench(robot, &speeds);
    assert_relative_eq!(thrust, 3.9, epsilon = 1e-9);
    assert_relative_eq!(m.x, 0.01, epsilon = 1e-9);
    assert_relative_eq!(m.y, 0.01, epsilon = 1e-9);
    assert!(m.z.abs() < 0.05 && m.z >= 0.0, "{}", m.z);
    assert!(speeds.iter().all(|&w| w <= robot.rotor.speed_max + 1e-9));
}

/// Whether real rotor thrusts exist, each within `shares` of the sound range, that give total
/// thrust `thrust` and body moment `moment`: by the X layout's own geometry (rotor i at
/// π/4 + iπ/2, yaw signs −, +, −, +), independently of the mixer.
fn achievable(
    robot: &cablelift_core::model::Robot,
    shares: &[f64; 4],
    thrust: f64,
    moment: &Vector3<f64>,
) -> bool {
    let kf = robot.rotor.thrust_coefficient;
    let a = robot.arm_length * std::f64::consts::FRAC_1_SQRT_2;
    let c = robot.rotor.moment_coefficient / kf;
    let forward =
        nalgebra::Matrix4::new(1.0, 1.0, 1.0, 1.0, a, a, -a, -a, -a, a, a, -a, -c, c, -c, c);
    let t = forward.try_inverse().unwrap()
        * nalgebra::Vector4::new(thrust, moment.x, moment.y, moment.z);
    let (lo, hi) = (
        kf * robot.rotor.speed_min.powi(2),
        kf * robot.rotor.speed_max.powi(2),
    );
    (0..4).all(|i| t[i] >= shares[i] * lo - 1e-12 && t[i] <= shares[i] * hi + 1e-12)
}

#[test]
fn a_mixer_told_of_a_weak_rotor_keeps_thrust_and_tilt_and_gives_up_only_yaw() {
    use rand::{Rng, SeedableRng};
    let s = load_scenario("circle").unwrap();
    let robot = &s.team.robots[0];
    let mut rng = rand::rngs::StdRng::seed_from_u64(3);
    let max = robot.max_thrust();
    for _ in 0..200 {
        let rotor = rng.random_range(0..4);
        let share = rng.random_range(0.5..0.95);
        let mut shares = [1.0; 4];
        shares[rotor] = share;
        let mut mixer = Mixer::new(robot);
        mixer.set_effectiveness(shares);
        let thrust = rng.random_range(0.3..0.95) * max;
        let moment = Vector3::new(
            rng.random_range(-0.004..0.004),
            rng.random_range(-0.004..0.004),
            rng.random_range(-0.002..0.002),
        );
        let speeds = mixer.speeds(thrust, &moment);
        assert!(speeds
            .iter()
            .all(|w| *w >= robot.rotor.speed_min - 1e-9 && *w <= robot.rotor.speed_max + 1e-9));
        // What the rotors really give: the plant's model on their effective speeds.
        let effective = [0, 1, 2, 3].map(|i| speeds[i] * shares[i].sqrt());
        let (t, m) = rotor_wrench(robot, &effective);
        // The yaw moments achievable with the thrust and tilt asked for, on a grid.
        let yaws: Vec<f64> = (-2000..=2000)
            .map(|k| f64::from(k) * 5e-6)
            .filter(|&mz| {
                achievable(
                    robot,
                    &shares,
                    thrust,
                    &Vector3::new(moment.x, moment.y, mz),
                )
            })
            .collect();
        if let (Some(&lo), Some(&hi)) = (yaws.first(), yaws.last()) {
            // Thrust and tilt as asked, yaw the nearest achievable one to the one asked.
            assert_relative_eq!(t, thrust, epsilon = 1e-9);
            assert_relative_eq!(m.x, moment.x, epsilon = 1e-9);
            assert_relative_eq!(m.y, moment.y, epsilon = 1e-9);
            let nearest = moment.z.clamp(lo - 5e-6, hi + 5e-6);
            assert!(
                (m.z - nearest).abs() <= 5e-6,
                "yaw {} for {}, achievable [{lo}, {hi}]",
                m.z,
                moment.z
            );
        } else {
            // No yaw fits them: the thrust is still the asked one where the rotors give it
            // level, and roll and pitch are cut, never reversed.
            assert!(
                m.x * moment.x >= -1e-12 && m.y * moment.y >= -1e-12,
                "{m:?} for {moment:?}"
            );
            assert!(m.xy().norm() <= moment.xy().norm() + 1e-9);
        }
    }
}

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

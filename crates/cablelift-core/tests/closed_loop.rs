//! Flights on on-board sensing alone (`state = "estimated"`, the default): the paper's
//! Tables II–V met or beaten, the same seed giving the same flight, the agents blind to the
//! truth, and the team surviving lost messages and a lost camera.

use cablelift_core::agent::{Agent, AgentOptions, Oracle};
use cablelift_core::control::robot::CableState;
use cablelift_core::estimation::{chi_square_quantile, PayloadState};
use cablelift_core::model::{load_scenario, Scenario, ScenarioDocument};
use cablelift_core::sim::Plant;
use cablelift_core::world::{AbortReason, Metrics, Outcome, Phase, World};
use nalgebra::{Rotation3, UnitQuaternion, Vector3};

fn scenario(name: &str, overrides: &[(&str, &str)]) -> Scenario {
    let mut doc = ScenarioDocument::builtin(name).unwrap();
    for (k, v) in overrides {
        doc = doc.with_override_str(k, v).unwrap();
    }
    doc.scenario().unwrap()
}

fn fly(s: &Scenario) -> (Metrics, cablelift_core::world::FlightSummary) {
    let log = World::new(s).unwrap().run().unwrap();
    (log.metrics(), log.summary())
}

/// The paper's Tables II–V for one trajectory (PARAMS.md): tracking (mean, RMSE) per axis,
/// cable (angle mean, std, rate mean, std) per robot, pose RMSE, velocity RMSE.
struct Paper {
    tracking: [(f64, f64); 6],
    cable: [[f64; 4]; 3],
    pose_rmse: [f64; 6],
    velocity_rmse: Option<[f64; 6]>,
}

const CIRCLE: Paper = Paper {
    tracking: [
        (0.08765, 0.1115),
        (0.08808, 0.1074),
        (0.02059, 0.04933),
        (0.1075, 0.1162),
        (0.07797, 0.09696),
        (0.06725, 0.09472),
    ],
    cable: [
        [0.02097, 0.009218, 0.1222, 0.06856],
        [0.008134, 0.003879, 0.1255, 0.06745],
        [0.03679, 0.004616, 0.1351, 0.06956],
    ],
    pose_rmse: [0.01979, 0.01776, 0.01161, 0.07228, 0.09186, 0.08093],
    velocity_rmse: Some([0.09398, 0.07586, 0.02898, 0.1580, 0.1201, 0.2005]),
};

const LISSAJOUS: Paper = Paper {
    tracking: [
        (0.05398, 0.06521),
        (0.07835, 0.09220),
        (0.02969, 0.03242),
        (0.07979, 0.08352),
        (0.06234, 0.07312),
        (0.09793, 0.1136),
    ],
    cable: [
        [0.01671, 0.006406, 0.1242, 0.1084],
        [0.008968, 0.004869, 0.1281, 0.07214],
        [0.03540, 0.004647, 0.1306, 0.07574],
    ],
    pose_rmse: [0.03086, 0.02325, 0.03970, 0.06799, 0.1438, 0.05072],
    velocity_rmse: None,
};

fn beats(name: &str, paper: &Paper) {
    let (m, summary) = fly(&load_scenario(name).unwrap());
    assert_eq!(summary.last_phase, Phase::Done);
    assert!(m.samples > 1000, "{} rows in the window", m.samples);
    let axes = ["x", "y", "z", "roll", "pitch", "yaw"];
    for (a, axis) in axes.iter().enumerate() {
        let t = &m.tracking[a];
        eprintln!(
            "{name} tracking {axis}: {:.4}/{:.4} (paper {:.4}/{:.4}); pose RMSE {:.4} (paper {:.4})",
            t.mean, t.rmse, paper.tracking[a].0, paper.tracking[a].1, m.pose_estimation[a].rmse,
            paper.pose_rmse[a]
        );
        assert!(
            t.mean <= paper.tracking[a].0 && t.rmse <= paper.tracking[a].1,
            "{axis}"
        );
        assert!(
            m.pose_estimation[a].rmse <= paper.pose_rmse[a],
            "pose {axis}"
        );
    }
    for (k, (c, p)) in m.cable.iter().zip(&paper.cable).enumerate() {
        eprintln!(
            "{name} cable {}: angle {:.4}/{:.4}, rate {:.4}/{:.4} (paper {p:?})",
            k + 1,
            c.angle.mean,
            c.angle.std,
            c.rate.mean,
            c.rate.std
        );
        assert!(
            c.angle.mean <= p[0] && c.angle.std <= p[1],
            "cable {k} angle"
        );
        assert!(c.rate.mean <= p[2] && c.rate.std <= p[3], "cable {k} rate");
    }
    if let Some(v) = paper.velocity_rmse {
        for (a, (mine, theirs)) in m.velocity_estimation.iter().zip(v).enumerate() {
            eprintln!("{name} velocity {a}: {:.4} (paper {theirs:.4})", mine.rmse);
            assert!(mine.rmse <= theirs, "velocity {a}");
        }
    }
}

#[test]
fn the_circle_beats_the_papers_tables() {
    beats("circle", &CIRCLE);
}

#[test]
fn the_lissajous_beats_the_papers_tables() {
    beats("lissajous", &LISSAJOUS);
}

#[test]
fn four_and_six_robots_fly_on_their_own_estimates() {
    for name in ["square4", "hexagon6"] {
        let (m, summary) = fly(&load_scenario(name).unwrap());
        let rmse: Vec<f64> = m.tracking.iter().map(|s| s.rmse).collect();
        eprintln!("{name}: tracking RMSE {rmse:.4?}");
        assert_eq!(summary.last_phase, Phase::Done, "{name}");
        assert!(rmse[..3].iter().all(|e| *e <= 0.02), "{name} {rmse:?}");
        assert!(rmse[3..].iter().all(|e| *e <= 0.05), "{name} {rmse:?}");
        assert!(summary.all_taut, "{name}");
    }
}

#[test]
fn a_seed_gives_the_same_flight_bit_for_bit() {
    let s = scenario("circle", &[("trajectory.periods", "0.5")]);
    let a = World::new(&s).unwrap().run().unwrap();
    let b = World::new(&s).unwrap().run().unwrap();
    assert_eq!(a.payload_position, b.payload_position);
    assert_eq!(a.est_payload, b.est_payload);
    assert_eq!(a.rotor_speed, b.rotor_speed);
    let other = scenario("circle", &[("trajectory.periods", "0.5"), ("seed", "1")]);
    let c = World::new(&other).unwrap().run().unwrap();
    assert_ne!(a.payload_position, c.payload_position);
}

#[test]
fn an_agent_flying_on_estimates_ignores_any_truth_offered() {
    // Two copies of robot 1's agent get the same readings; one is also handed a made-up
    // "true" state at every step. With state = "estimated" its commands must not change.
    let s = load_scenario("circle").unwrap();
    let world = World::new(&s).unwrap();
    let mut plain = Agent::new(&s.agent_config(0).unwrap(), AgentOptions::default()).unwrap();
    let mut offered = plain.clone();
    let lie = Oracle {
        position: Vector3::new(5.0, -3.0, 2.0),
        velocity: Vector3::new(1.0, 1.0, 1.0),
        attitude: Rotation3::from_euler_angles(0.3, 0.2, 0.1),
        angular_velocity: Vector3::new(2.0, 0.0, 0.0),
        cable: CableState {
            direction: Vector3::x(),
            angular_velocity: Vector3::zeros(),
        },
        payload: PayloadState {
            position: Vector3::new(9.0, 9.0, 9.0),
            attitude: UnitQuaternion::identity(),
            velocity: Vector3::zeros(),
            angular_velocity: Vector3::zeros(),
        },
    };
    let mut sensors = cablelift_core::sim::Sensors::new(&s, world.plant().state());
    for i in 0..1000 {
        let reading = sensors.imu(world.plant().state(), 0);
        plain.on_imu(&reading).unwrap();
        offered.on_imu(&reading).unwrap();
        let t = i as f64 * 0.004;
        let a = plain.control(t, None).unwrap();
        let b = offered.control(t, Some(&lie)).unwrap();
        assert_eq!(a, b);
    }
}

#[test]
fn the_team_flies_through_lost_messages() {
    // A third of the attach-point messages lost, and twice the latency.
    let s = scenario(
        "circle",
        &[("network.loss", "0.3"), ("network.latency", "0.01")],
    );
    let (m, summary) = fly(&s);
    let rmse: Vec<f64> = m.tracking.iter().map(|s| s.rmse).collect();
    eprintln!("circle with 30 % loss: tracking RMSE {rmse:.4?}");
    assert_eq!(summary.last_phase, Phase::Done);
    assert!(rmse[..3].iter().all(|e| *e <= 0.03));
}

#[test]
fn robots_that_lose_their_tags_land_and_the_flight_is_aborted() {
    // Cameras that see nothing: the cable filters are never corrected, and at the tag
    // timeout (1 s after the lift, which needs them) a robot begins to land instead of
    // starting the trajectory; the flight ends there, aborted for the lost tag.
    let s = scenario("circle", &[("team.airframe.camera.max_view_angle", "1e-6")]);
    let mut world = World::new(&s).unwrap();
    let log = world.run().unwrap();
    assert!(log.phase.iter().all(|p| *p != Some(Phase::Fly)));
    match log.outcome {
        Some(Outcome::Aborted {
            reason: AbortReason::LostTag { .. },
            time,
        }) => assert!(time > s.phases.rest && time < 30.0, "{time}"),
        other => panic!("{other:?}"),
    }
    assert_eq!(world.trajectory_flown(), 0.0);
}

/// The NEES of robot 1's payload ESKF (12 dof) and of every cable EKF (4 dof) over the
/// trajectories of seeds `0..runs` of the circle with `sets`, each averaged over the seeds at each
/// step and then over the trajectory, against the two-sided 95 % band of a `runs`-run average.
fn consistency(runs: usize, sets: &[(&str, &str)]) {
    let mut payload = 0.0;
    let mut cable = 0.0;
    let mut count = 0.0;
    for seed in 0..runs {
        let seed = seed.to_string();
        let mut all = sets.to_vec();
        all.push(("seed", &seed));
        let s = scenario("circle", &all);
        let log = World::new(&s).unwrap().run().unwrap();
        let window = log.window();
        for &i in &window {
            payload += log.payload_nees[i].unwrap();
            cable += log.cable_nees[i].iter().sum::<f64>() / log.cable_nees[i].len() as f64;
        }
        count += window.len() as f64;
    }
    let (payload, cable) = (payload / count, cable / count);
    let band = |dof: usize| {
        (
            chi_square_quantile(dof * runs, 0.025) / runs as f64,
            chi_square_quantile(dof * runs, 0.975) / runs as f64,
        )
    };
    let (lo, hi) = band(12);
    eprintln!(
        "{sets:?}: payload ESKF NEES {payload:.2} in [{lo:.2}, {hi:.2}]; cable EKF NEES {cable:.2}"
    );
    assert!(
        (lo..=hi).contains(&payload),
        "{payload} outside [{lo}, {hi}]"
    );
    let (lo, hi) = band(4);
    assert!((lo..=hi).contains(&cable), "{cable} outside [{lo}, {hi}]");
}

#[test]
fn the_payload_filter_is_consistent_over_seeds() {
    // 10 seeds of the default circle. The 20-seed study is `cargo run --release --example
    // consistency`.
    consistency(10, &[]);
}

#[test]
fn in_truth_mode_the_filters_run_on_their_sensors_and_stay_consistent() {
    // Only the controllers read the truth: the filters are those of estimated mode, fed by the
    // robots' own sensors, and their NEES means the same.
    consistency(10, &[("state", "truth")]);
}

#[test]
fn the_take_off_calibration_finds_each_vio_offset() {
    // (17) on the ground: once calibrated, an agent's VIO position plus its d_k0 must be its
    // true position in I. Without VIO white noise, what is left is the cable filter's error
    // times l and the drift during the calibration: millimetres.
    let s = scenario("circle", &[("noise.vio_position", "0.0")]);
    let mut world = World::new(&s).unwrap();
    let mut log = cablelift_core::world::FlightLog::default();
    while world
        .agents()
        .iter()
        .any(|a| a.estimates().offset.is_none())
    {
        let t = world.plant().state().time + 0.004;
        world.run_until(t, &mut log).unwrap();
        assert!(t < 10.0, "no calibration");
    }
    let state = world.plant().state().clone();
    let mut sensors = world.sensors().clone();
    for (k, agent) in world.agents().iter().enumerate() {
        let offset = agent.estimates().offset.unwrap();
        let vio = sensors.imu(&state, k).vio_position;
        let error = (vio + offset - state.robots[k].body.position).norm();
        eprintln!("robot {}: d_k0 off by {error:.5} m", k + 1);
        assert!(error < 0.003, "robot {k}: {error} m");
    }
}

#[test]
fn images_mode_hands_out_exposures_and_flies_on_what_comes_back() {
    // A stand-in for the renderer and detector: the exact projection of the tag's centre and
    // its exact range. The flight must go as in `pixels` mode (which adds 0.5 px of noise).
    use cablelift_core::estimation::project;
    let s = scenario("circle", &[("measurement", "\"images\"")]);
    let mut world = World::new(&s).unwrap();
    assert!(world.run().is_err(), "run() refuses images mode");
    let mut log = cablelift_core::world::FlightLog::default();
    let mut instants = 0;
    loop {
        let exposures = world.next_exposures(&mut log).unwrap();
        if exposures.is_empty() {
            break;
        }
        instants += 1;
        assert_eq!(exposures.len(), 3);
        for e in exposures {
            let camera = &s.team.robots[e.robot].camera;
            let body = &e.robot_state;
            let tag = e.payload_state.position
                + e.payload_state.orientation * s.team.robots[e.robot].attach_point;
            let in_body = body.orientation.inverse() * (tag - body.position);
            let in_camera =
                camera.rotation_body_camera.inverse() * (in_body - camera.position_body_camera);
            let found = project(camera, &in_camera).map(|pixel| (pixel, in_camera.norm()));
            world.deliver(e.robot, e.time, found).unwrap();
        }
    }
    assert!(world.done());
    let m = log.metrics();
    let pixels = fly(&load_scenario("circle").unwrap()).0;
    eprintln!(
        "images mode ({instants} camera instants): tracking x RMSE {:.4} (pixels {:.4}), pose x \
         RMSE {:.4} (pixels {:.4})",
        m.tracking[0].rmse,
        pixels.tracking[0].rmse,
        m.pose_estimation[0].rmse,
        pixels.pose_estimation[0].rmse
    );
    assert!(instants > 500);
    for a in 0..6 {
        assert!(
            m.tracking[a].rmse <= 1.2 * pixels.tracking[a].rmse + 1e-3,
            "axis {a}"
        );
    }
    assert!(world.deliver(7, 0.0, None).is_err());
    assert!(world.deliver(0, 0.0, Some(([f64::NAN, 1.0], 0.5))).is_err());
}

#[test]
fn the_cable_filters_input_carries_what_the_payload_does_beyond_its_command() {
    // The circle flown in half its period: the payload tracks it with a lasting error, so its
    // acceleration departs from the commanded one by a slowly turning d. Robot 1's cable EKF
    // input (the commanded attach-point acceleration plus its estimate of d) must be closer to
    // the true attach point's acceleration, over what lasts (means over 0.5 s), than the
    // commanded acceleration alone is.
    let s = scenario(
        "circle",
        &[("trajectory.period", "3"), ("trajectory.periods", "2")],
    );
    let dt = 1.0 / s.rates.control;
    let rho = s.team.robots[0].attach_point;
    let mut world = World::new(&s).unwrap();
    let mut log = cablelift_core::world::FlightLog::default();
    let attach_velocity = |w: &World| {
        let b = &w.plant().state().payload;
        b.velocity + b.orientation * b.angular_velocity.cross(&rho)
    };
    let mut previous = attach_velocity(&world);
    let (mut with, mut without) = (Vec::new(), Vec::new());
    let mut t = 0.0;
    while !world.done() {
        t += dt;
        world.run_until(t, &mut log).unwrap();
        let now = attach_velocity(&world);
        let truth = (now - previous) / dt + Vector3::z() * s.physics.gravity;
        previous = now;
        let agent = &world.agents()[0];
        if agent.phase() != Phase::Fly {
            continue;
        }
        let input = agent.cable_filter().input_at(t).unwrap().acceleration;
        with.push(truth - input);
        without.push(truth - (input - agent.unrealized_acceleration()));
    }
    let window = (0.5 / dt) as usize;
    let slow_rms = |e: &[Vector3<f64>]| {
        let means: Vec<Vector3<f64>> = e
            .chunks_exact(window)
            .map(|c| c.iter().sum::<Vector3<f64>>() / c.len() as f64)
            .collect();
        (means.iter().map(|m| m.xy().norm_squared()).sum::<f64>() / means.len() as f64).sqrt()
    };
    let (a, b) = (slow_rms(&with), slow_rms(&without));
    eprintln!("horizontal input error over 0.5 s: {a:.4} m/s² with d, {b:.4} without");
    assert!(with.len() > 4 * window, "the flight reached its trajectory");
    assert!(
        b > 0.03,
        "the commanded acceleration misses what the payload does: {b}"
    );
    assert!(a < 0.6 * b, "{a} against {b}");
}

#[test]
fn the_agents_fly_on_what_they_are_told_of_their_sensors() {
    // Told the world's own pixel noise, the team flies bit for bit as when told nothing; told
    // four times the world's, its cable filters weigh the detections less and the flight
    // differs, although the world's sensors are the same.
    let base = [("trajectory.periods", "0.5")];
    let plain = World::new(&scenario("circle", &base))
        .unwrap()
        .run()
        .unwrap();
    let world = scenario("circle", &base);
    let told = world.noise.pixel.to_string();
    let same = World::new(&scenario(
        "circle",
        &[base[0], ("belief.noise.pixel", told.as_str())],
    ))
    .unwrap()
    .run()
    .unwrap();
    assert_eq!(plain.est_payload, same.est_payload);
    assert_eq!(plain.rotor_speed, same.rotor_speed);
    let four = (4.0 * world.noise.pixel).to_string();
    let doubting = scenario("circle", &[base[0], ("belief.noise.pixel", four.as_str())]);
    assert_eq!(doubting.noise, world.noise);
    let other = World::new(&doubting).unwrap().run().unwrap();
    assert_ne!(plain.est_payload, other.est_payload);
}

#[test]
fn a_flight_saved_halfway_and_resumed_gives_the_same_log() {
    // Gusts, network loss and sensor noise all draw from the run's streams: a saved flight
    // (a clone of the world and its log) run on from the middle gives the log of the flight
    // that was never interrupted, bit for bit.
    let s = scenario(
        "circle",
        &[
            ("trajectory.periods", "0.5"),
            ("wind.gust_std", "0.3"),
            ("network.loss", "0.1"),
        ],
    );
    let mut world = World::new(&s).unwrap();
    let mut log = cablelift_core::world::FlightLog::default();
    world.run_until(9.0, &mut log).unwrap();
    assert!(!world.done(), "saved in flight");
    let rows_at_save = log.payload_position.len();
    let (mut saved, mut saved_log) = (world.clone(), log.clone());
    let end = 1.0e3;
    world.run_until(end, &mut log).unwrap();
    saved.run_until(end, &mut saved_log).unwrap();
    assert!(world.done() && saved.done());
    let second = s.rates.control as usize;
    assert!(
        log.payload_position.len() > rows_at_save + second,
        "it flew on after the save"
    );
    assert_eq!(log.payload_position, saved_log.payload_position);
    assert_eq!(log.est_payload, saved_log.est_payload);
    assert_eq!(log.rotor_speed, saved_log.rotor_speed);
    assert_eq!(log.summary().outcome, saved_log.summary().outcome);
}

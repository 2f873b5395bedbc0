//! Each fault of `[[faults]]` does what its kind says: what the robots' inputs show of it
//! (recorded with `World::record_inputs`), what the plant does under it (closed forms where
//! there are ones), and refusals that name the key.

use cablelift_core::agent::Input;
use cablelift_core::model::{Scenario, ScenarioDocument};
use cablelift_core::sim::{AnalyticPlant, Plant};
use cablelift_core::world::{FlightLog, World};
use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

fn scenario(name: &str, faults: &str) -> Scenario {
    ScenarioDocument::load(name)
        .unwrap()
        .with_override_str("faults", faults)
        .unwrap()
        .scenario()
        .unwrap()
}

/// The true time the trajectory starts (the first log row of robot 1 in `fly`): the same in a
/// flight with faults, which all start after it.
fn trajectory_start(name: &str) -> f64 {
    let s = ScenarioDocument::load(name).unwrap().scenario().unwrap();
    let mut world = World::new(&s).unwrap();
    let mut log = FlightLog::for_plan(&s);
    world.run_until(15.0, &mut log).unwrap();
    let i = log
        .phase
        .iter()
        .position(|p| p.is_some_and(|p| format!("{p:?}") == "Fly"))
        .expect("the trajectory starts within 15 s");
    log.time[i]
}

/// A world of `s` flown to true time `until` with its inputs recorded.
fn flown(s: &Scenario, until: f64) -> (World, FlightLog) {
    let mut world = World::new(s).unwrap();
    world.record_inputs().unwrap();
    let mut log = FlightLog::for_plan(s);
    world.run_until(until, &mut log).unwrap();
    assert!(world.outcome().is_none(), "{:?}", world.outcome());
    (world, log)
}

/// Robot `k`'s detections as (stamp, pixel, arrival: the robot's clock at the control step
/// after which it came).
fn detections(world: &World, k: usize) -> Vec<(f64, [f64; 2], f64)> {
    let mut last_control = 0.0;
    let mut out = Vec::new();
    for input in &world.recording(k).unwrap().inputs {
        match input {
            Input::Control(t) => last_control = *t,
            Input::Detection(d) => out.push((d.stamp, d.pixel, last_control)),
            _ => {}
        }
    }
    out
}

#[test]
fn a_blind_camera_reports_nothing_for_its_window_and_sees_again_after() {
    let t0 = trajectory_start("circle");
    let s = scenario(
        "circle",
        "[{ kind = \"camera_blind\", robots = [0], start = 1.0, duration = 0.6 }]",
    );
    let (world, _) = flown(&s, t0 + 2.5);
    let (from, to) = (t0 + 1.0, t0 + 1.6);
    let seen = detections(&world, 0);
    // Stamps are the robots' clocks (a few ms off the true time) plus the camera's offset.
    assert!(!seen
        .iter()
        .any(|(t, ..)| (from + 0.02..to - 0.02).contains(t)));
    assert!(seen
        .iter()
        .any(|(t, ..)| (from - 0.3..from - 0.02).contains(t)));
    assert!(seen.iter().any(|(t, ..)| (to + 0.05..to + 0.6).contains(t)));
    // The others see on.
    assert!(detections(&world, 1)
        .iter()
        .any(|(t, ..)| (from + 0.02..to - 0.02).contains(t)));
}

#[test]
fn a_reflection_lies_25_px_beside_the_tag_in_every_frame_of_its_window() {
    // Rate 1: the first frame of the window is the reflection of the frame the fault-free
    // flight sees (the two flights are the same up to it).
    let t0 = trajectory_start("circle");
    let clean = scenario("circle", "[]");
    let faulty = scenario(
        "circle",
        "[{ kind = \"false_detections\", robots = [0], start = 1.0, rate = 1.0, pattern = \"reflection\" }]",
    );
    let (a, _) = flown(&clean, t0 + 1.3);
    let (b, _) = flown(&faulty, t0 + 1.3);
    let (a, b) = (detections(&a, 0), detections(&b, 0));
    let first = b
        .iter()
        .zip(&a)
        .position(|(x, y)| x != y)
        .expect("a frame in the window");
    assert!(
        (t0 + 1.0..t0 + 1.06).contains(&b[first].0),
        "{} from {t0}",
        b[first].0
    );
    assert_eq!(a[first].0, b[first].0);
    assert_eq!(b[first].1[0] - a[first].1[0], 25.0);
    assert_eq!(b[first].1[1], a[first].1[1]);
}

#[test]
fn a_latency_spike_holds_the_detections_up_by_its_latency() {
    let t0 = trajectory_start("circle");
    let s = scenario(
        "circle",
        "[{ kind = \"detection_latency\", robots = [0], start = 1.0, duration = 1.0, latency = 0.05 }]",
    );
    let latency = s.team.robots[0].camera.latency;
    let (world, _) = flown(&s, t0 + 2.6);
    let delays: Vec<(f64, f64)> = detections(&world, 0)
        .iter()
        .map(|(stamp, _, arrival)| (*stamp, arrival - stamp))
        .collect();
    let control = 1.0 / s.rates.control;
    // Arrival is the control step before the delivery, within a step; stamps carry the
    // camera's offset (a few ms at most in `circle`: none).
    for (stamp, delay) in &delays {
        let spiked = (t0 + 1.0 + 0.01..t0 + 1.99).contains(stamp);
        let expected = latency + if spiked { 0.05 } else { 0.0 };
        if (t0 + 0.5..t0 + 2.3).contains(stamp) {
            assert!(
                (delay - expected).abs() <= control + 0.01,
                "stamp {stamp}: delay {delay}, expected {expected}"
            );
        }
    }
    assert!(delays.iter().any(|(t, _)| (t0 + 1.1..t0 + 1.9).contains(t)));
}

#[test]
fn a_link_down_carries_nothing_between_its_ends_and_leaves_the_others() {
    let t0 = trajectory_start("circle");
    let s = scenario(
        "circle",
        "[{ kind = \"link\", robots = [0], peers = [1], start = 1.0, duration = 0.5, loss = 1.0 }]",
    );
    let (world, _) = flown(&s, t0 + 2.0);
    let heard = |to: usize, from: usize| -> Vec<f64> {
        world
            .recording(to)
            .unwrap()
            .inputs
            .iter()
            .filter_map(|i| match i {
                Input::Message(m) if m.robot == from => Some(m.stamp),
                _ => None,
            })
            .collect()
    };
    let window = t0 + 1.01..t0 + 1.49;
    assert!(!heard(1, 0).iter().any(|t| window.contains(t)));
    assert!(!heard(0, 1).iter().any(|t| window.contains(t)));
    assert!(heard(2, 0).iter().any(|t| window.contains(t)));
    assert!(heard(1, 2).iter().any(|t| window.contains(t)));
    assert!(heard(1, 0).iter().any(|t| *t > t0 + 1.55));
}

/// Robot `k`'s VIO positions with their stamps.
fn vio(world: &World, k: usize) -> Vec<(f64, Vector3<f64>)> {
    world
        .recording(k)
        .unwrap()
        .inputs
        .iter()
        .filter_map(|i| match i {
            Input::Imu(r) => Some((r.stamp, r.vio_position)),
            _ => None,
        })
        .collect()
}

#[test]
fn a_vio_jump_moves_the_reading_by_its_offset_and_a_reset_brings_it_to_zero() {
    let t0 = trajectory_start("circle");
    let s = scenario(
        "circle",
        "[{ kind = \"vio_jump\", robots = [1], start = 1.0, offset = [0.3, -0.2, 0.1] }, \
          { kind = \"vio_reset\", robots = [2], start = 1.5 }]",
    );
    let (world, _) = flown(&s, t0 + 2.0);
    let step = |k: usize, at: f64| {
        let v = vio(&world, k);
        let mean = |r: std::ops::Range<usize>| {
            let len = r.len() as f64;
            r.map(|j| v[j].1).sum::<Vector3<f64>>() / len
        };
        // The step across reading i less the motion beside it, each side a mean of six
        // readings (they carry 5 mm of white noise per axis); the onset is the reading near
        // the fault's start where that step is largest (stamps are the robot's clock).
        let across = |i: usize| {
            // Six readings' motion, from the two windows before the onset.
            let motion = mean(i - 6..i) - mean(i - 12..i - 6);
            mean(i..i + 6) - mean(i - 6..i) - motion
        };
        let i = (12..v.len() - 12)
            .filter(|&i| (v[i].0 - at).abs() < 0.02)
            .max_by(|&a, &b| across(a).norm().total_cmp(&across(b).norm()))
            .unwrap();
        (across(i), v[i - 1].1, v[i].1)
    };
    let (jump, ..) = step(1, t0 + 1.0);
    assert!(
        (jump - Vector3::new(0.3, -0.2, 0.1)).norm() < 0.01,
        "{jump:?}"
    );
    let (_, before, after) = step(2, t0 + 1.5);
    assert!(before.norm() > 0.3, "{before:?}");
    assert!(after.norm() < 0.02, "{after:?}");
}

#[test]
fn a_vio_drift_burst_carries_the_reading_off_at_its_rate() {
    let t0 = trajectory_start("circle");
    let s = scenario(
        "circle",
        "[{ kind = \"vio_drift\", robots = [0], start = 1.0, duration = 1.0, drift = 0.2 }]",
    );
    let (world, log) = flown(&s, t0 + 2.5);
    // VIO reading less the true displacement since the start: the error, one per IMU
    // reading; the log's rows are the control steps (the same rate in `circle`).
    let v = vio(&world, 0);
    let truth = |t: f64| {
        let i = log.time.iter().position(|x| *x >= t).unwrap();
        log.robot_position[i][0] - log.robot_position[0][0]
    };
    let error = |at: f64| {
        let (_, p) = v.iter().find(|(t, _)| *t >= at).unwrap();
        p - truth(at)
    };
    let grown = error(t0 + 2.05) - error(t0 + 0.95);
    let horizontal = grown.xy().norm();
    assert!((horizontal - 0.2).abs() < 0.02, "{grown:?}");
    assert!(grown.z.abs() < 0.02, "{grown:?}");
    let after = error(t0 + 2.45) - error(t0 + 2.05);
    assert!(
        after.norm() < 0.02,
        "the drift stops with the window: {after:?}"
    );
}

#[test]
fn a_weakened_rotor_takes_its_share_of_thrust_off_a_free_robot() {
    // A robot whose cable is released, at hover speed: its vertical acceleration over one step
    // is the thrust less gravity, and a rotor at share f takes (1 − f) k_f ω² of it.
    let s = ScenarioDocument::load("circle")
        .unwrap()
        .scenario()
        .unwrap();
    let fly = |share: f64| {
        let mut plant = AnalyticPlant::new(&s).unwrap();
        plant
            .set_state(&AnalyticPlant::hover_state(&s, 1.0))
            .unwrap();
        plant.release_cable(0).unwrap();
        plant.set_rotor_factor(0, 2, share).unwrap();
        let speeds = plant.state().robots[0].rotor_speeds;
        let commands: Vec<[f64; 4]> = plant
            .state()
            .robots
            .iter()
            .map(|r| r.rotor_speeds)
            .collect();
        let v0 = plant.state().robots[0].body.velocity.z;
        plant.step(&commands, 1).unwrap();
        (
            (plant.state().robots[0].body.velocity.z - v0) / plant.model().step(),
            speeds,
        )
    };
    let (sound, speeds) = fly(1.0);
    let (weak, _) = fly(0.4);
    let robot = &s.team.robots[0];
    let rotor_thrust = robot.rotor.thrust_coefficient * speeds[2] * speeds[2];
    let expected = 0.6 * rotor_thrust / robot.mass;
    assert!(
        ((sound - weak) - expected).abs() < 1e-6 * expected.max(1.0),
        "{sound} − {weak} against {expected}"
    );
    // And released, the sound robot carries its own weight and the share of the payload it
    // held: it accelerates up by that share's weight over its mass.
    let share = s.team.payload.mass / s.team.len() as f64;
    let up = share * s.physics.gravity / robot.mass;
    assert!((sound - up).abs() < 0.01 * up, "{sound} against {up}");
    assert!(AnalyticPlant::new(&s)
        .unwrap()
        .set_rotor_factor(0, 4, 0.5)
        .is_err());
}

#[test]
fn a_lost_robot_falls_free_of_the_payload_and_the_flight_ends_with_an_outcome() {
    let t0 = trajectory_start("square4");
    let s = scenario(
        "square4",
        "[{ kind = \"robot_lost\", robots = [3], start = 1.0 }]",
    );
    let mut world = World::new(&s).unwrap();
    let mut log = FlightLog::for_plan(&s);
    world.run_until(t0 + 1.0 + 0.1, &mut log).unwrap();
    let i = log.time.len() - 1;
    let (z0, t_start) = (log.robot_position[i][3].z, log.time[i]);
    world.run_until(t0 + 1.0 + 0.4, &mut log).unwrap();
    assert!(world.lost(3) && !world.lost(0));
    let j = log.time.len() - 1;
    assert!(log.cable_tension[i..=j].iter().all(|t| t[3] == 0.0));
    // Free fall from the row after the loss (its velocity then is that row's).
    let dt = log.time[j] - log.time[i];
    let vz = (log.robot_position[i][3].z - log.robot_position[i - 1][3].z)
        / (log.time[i] - log.time[i - 1]);
    let fallen = z0 + vz * dt - 0.5 * s.physics.gravity * dt * dt;
    assert!(
        (log.robot_position[j][3].z - fallen).abs() < 0.01,
        "{} against free fall's {fallen} after {dt} s from {t_start}",
        log.robot_position[j][3].z
    );
    while !world.done() {
        world
            .run_until(world.plant().state().time + 1.0, &mut log)
            .unwrap();
    }
    assert!(log.outcome.is_some());
}

#[test]
fn a_gust_peaks_at_its_speed_half_way_and_the_payload_mass_changes_by_its_factor() {
    let t0 = trajectory_start("circle");
    let s = scenario(
        "circle",
        "[{ kind = \"gust\", start = 1.0, duration = 2.0, speed = 3.0, direction = [0, 2, 0] }, \
          { kind = \"payload_mass\", start = 0.5, factor = 1.2 }]",
    );
    let mut world = World::new(&s).unwrap();
    let mut log = FlightLog::for_plan(&s);
    world.run_until(t0 + 0.9, &mut log).unwrap();
    assert_eq!(world.plant().wind_velocity(), Vector3::zeros());
    let mass = world.plant().model().scenario().team.payload.mass;
    assert!((mass - 1.2 * s.team.payload.mass).abs() < 1e-12);
    world.run_until(t0 + 2.0, &mut log).unwrap();
    let w = world.plant().wind_velocity();
    assert!((w - Vector3::new(0.0, 3.0, 0.0)).norm() < 0.01, "{w:?}");
    world.run_until(t0 + 2.5, &mut log).unwrap();
    // 1 − cos: a quarter of the way from its end, half its speed.
    let w = world.plant().wind_velocity();
    assert!((w.y - 1.5).abs() < 0.03, "{w:?}");
}

#[test]
fn faults_that_cannot_be_are_refused_naming_the_key() {
    let refused = |name: &str, faults: &str| {
        ScenarioDocument::load(name)
            .unwrap()
            .with_override_str("faults", faults)
            .unwrap()
            .scenario()
            .unwrap_err()
            .to_string()
    };
    let e = refused(
        "circle",
        "[{ kind = \"robot_lost\", robots = [2], start = 1.0 }]",
    );
    assert!(
        e.contains("faults") && e.contains("fewer than three"),
        "{e}"
    );
    let e = refused(
        "circle",
        "[{ kind = \"camera_blind\", robots = [0], start = 1.0 }, { kind = \"gust\", start = 0.0, duration = 1.0, speed = 3.0 }]",
    );
    assert!(e.contains("faults[1].direction"), "{e}");
    let e = refused(
        "circle",
        "[{ kind = \"camera_blind\", robots = [5], start = 1.0 }]",
    );
    assert!(
        e.contains("faults[0].robots") && e.contains("no robot 5"),
        "{e}"
    );
    let e = refused(
        "circle",
        "[{ kind = \"meteor\", robots = [0], start = 1.0 }]",
    );
    assert!(e.contains("faults"), "{e}");
}

#[test]
fn a_robot_blind_for_two_seconds_flies_on_the_payload_estimate_and_the_flight_completes() {
    use cablelift_core::agent::Noticed;
    use cablelift_core::world::Outcome;
    let t0 = trajectory_start("circle");
    let s = scenario(
        "circle",
        "[{ kind = \"camera_blind\", robots = [2], start = 2.0, duration = 2.0 }]",
    );
    let mut world = World::new(&s).unwrap();
    let log = world.run().unwrap();
    assert_eq!(log.outcome, Some(Outcome::Completed));
    let noticed = world.agents()[2].noticed();
    let lost = noticed
        .iter()
        .find(|(_, what)| *what == Noticed::TagLost)
        .expect("the robot notices its tag is gone");
    let back = noticed
        .iter()
        .find(|(_, what)| *what == Noticed::TagBack)
        .expect("and that it is back");
    // Three frames and a control step after the fault (the clocks are a few ms apart).
    let frame = 1.0 / s.team.robots[2].camera.frame_rate;
    let late = lost.0 - (t0 + 2.0);
    assert!(
        late > 0.0 && late < 3.0 * frame + 0.02,
        "noticed {late} s after"
    );
    assert!(
        (back.0 - (t0 + 4.0)).abs() < 2.0 * frame + 0.05,
        "back at {}",
        back.0
    );
    // The report gives the same notice, on the plant's clock, counted from the fault's start.
    let report = &world.fault_reports()[0];
    assert_eq!(report.detector, cablelift_core::world::Detector::OwnTag);
    let started = report.started.expect("the fault started");
    assert!(
        (started - (t0 + 2.0)).abs() < 1.5 / s.rates.control,
        "{started}"
    );
    let (_, by) = report.detected.expect("noticed");
    assert_eq!(by, 2);
    let delay = report.time_to_detect().unwrap();
    assert!(delay > 0.0 && delay < 3.0 * frame + 0.02, "{delay} s");
    assert!(world.false_alarms().is_empty());
    let peak = log
        .window()
        .iter()
        .map(|&i| (log.payload_position[i] - log.payload_position_des[i]).norm())
        .fold(0.0, f64::max);
    assert!(peak < 0.05, "peak error {peak} m");
}

#[test]
fn hexagon6_losing_a_robot_in_its_trajectory_shares_the_load_among_the_rest_and_completes() {
    use cablelift_core::agent::Noticed;
    use cablelift_core::world::Outcome;
    let t0 = trajectory_start("hexagon6");
    let s = scenario(
        "hexagon6",
        "[{ kind = \"robot_lost\", robots = [5], start = 2.0 }]",
    );
    let mut world = World::new(&s).unwrap();
    let log = world.run().unwrap();
    assert_eq!(log.outcome, Some(Outcome::Completed));
    // Every robot left noticed the silence within two message timeouts (and a control step).
    let timeout = s.estimation.payload.message_timeout;
    for k in 0..5 {
        let (t, _) = world.agents()[k]
            .noticed()
            .iter()
            .find(|(_, what)| *what == Noticed::PeerSilent(5))
            .copied()
            .expect("the loss is noticed");
        let late = t - (t0 + 2.0);
        assert!(
            late > 2.0 * timeout - 0.01 && late < 2.0 * timeout + 0.02,
            "robot {k}: {late} s"
        );
    }
    let report = &world.fault_reports()[0];
    assert_eq!(
        report.detector,
        cablelift_core::world::Detector::PeerSilence
    );
    let delay = report.time_to_detect().expect("noticed");
    assert!(
        delay > 2.0 * timeout - 0.02 && delay < 2.0 * timeout + 0.02,
        "{delay} s"
    );
    assert!(world.false_alarms().is_empty());
    let peak = log
        .window()
        .iter()
        .map(|&i| (log.payload_position[i] - log.payload_position_des[i]).norm())
        .fold(0.0, f64::max);
    assert!(peak < 0.1, "peak error {peak} m");
}

/// One random fault of each kind's TOML, for a team of `n`: parameters across their whole
/// domain (rates to 1, links down, rotors lost, gusts to 8 m/s, masses halved or doubled).
fn random_fault(kind: usize, n: usize, u: &mut impl FnMut() -> f64) -> String {
    let robot = ((u() * n as f64) as usize).min(n - 1);
    let start = 3.0 * u();
    let duration = 0.1 + 3.0 * u();
    match kind {
        0 => format!("{{ kind = \"camera_blind\", robots = [{robot}], start = {start}, duration = {duration} }}"),
        1 => {
            let pattern = ["random", "second_tag", "reflection"][((u() * 3.0) as usize).min(2)];
            format!(
                "{{ kind = \"false_detections\", robots = [{robot}], start = {start}, rate = {}, pattern = \"{pattern}\" }}",
                0.01 + 0.99 * u()
            )
        }
        2 => format!(
            "{{ kind = \"detection_latency\", robots = [{robot}], start = {start}, duration = {duration}, latency = {} }}",
            0.01 + 0.9 * u()
        ),
        3 => format!(
            "{{ kind = \"link\", robots = [{robot}], start = {start}, duration = {duration}, loss = {} }}",
            0.01 + 0.99 * u()
        ),
        4 => format!(
            "{{ kind = \"vio_jump\", robots = [{robot}], start = {start}, offset = [{}, {}, {}] }}",
            u() - 0.5,
            u() - 0.5,
            0.4 * (u() - 0.5)
        ),
        5 => format!(
            "{{ kind = \"vio_drift\", robots = [{robot}], start = {start}, duration = {duration}, drift = {} }}",
            0.01 + u()
        ),
        6 => format!("{{ kind = \"vio_reset\", robots = [{robot}], start = {start} }}"),
        7 => format!(
            "{{ kind = \"rotor\", robots = [{robot}], start = {start}, rotor = {}, factor = {} }}",
            ((u() * 4.0) as usize).min(3),
            0.99 * u()
        ),
        8 if n >= 4 => format!("{{ kind = \"robot_lost\", robots = [{robot}], start = {start} }}"),
        9 => format!(
            "{{ kind = \"gust\", start = {start}, duration = {duration}, speed = {}, direction = [{}, {}, {}] }}",
            0.1 + 8.0 * u(),
            u() - 0.5,
            u() - 0.5,
            0.2 * (u() - 0.5) + 1e-3
        ),
        _ => format!("{{ kind = \"payload_mass\", start = {start}, factor = {} }}", 0.5 + 1.5 * u()),
    }
}

#[test]
fn no_fault_ends_a_flight_without_an_outcome() {
    // Two random faults at once, of random kinds and sizes, on short flights of a three- and a
    // four-robot team: every flight runs to an outcome (no error, no panic, no hang), and one
    // that completes ends level, every robot finished.
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(0x853c_49e6_748f_ea9b);
    let mut u = move || rng.random::<f64>();
    for trial in 0..10 {
        let (name, n) = if trial % 2 == 0 {
            ("circle", 3)
        } else {
            ("square4", 4)
        };
        // At most one robot lost: a team of four keeps three.
        let first = ((u() * 11.0) as usize).min(10);
        let second = match ((u() * 11.0) as usize).min(10) {
            8 if first == 8 => 0,
            k => k,
        };
        let a = random_fault(first, n, &mut u);
        let b = random_fault(second, n, &mut u);
        let faults = format!("[{a}, {b}]");
        let s = ScenarioDocument::load(name)
            .unwrap()
            .with_override_str("trajectory.periods", "0.5")
            .unwrap()
            .with_override_str("seed", &trial.to_string())
            .unwrap()
            .with_override_str("faults", &faults)
            .unwrap()
            .scenario()
            .unwrap_or_else(|e| panic!("{faults}: {e}"));
        let mut world = World::new(&s).unwrap();
        let log = world.run().unwrap_or_else(|e| panic!("{faults}: {e}"));
        let outcome = log
            .outcome
            .clone()
            .unwrap_or_else(|| panic!("{faults}: no outcome"));
        if outcome.completed() {
            let q = world.plant().state().payload.orientation;
            let tilt = (q * Vector3::z()).z.clamp(-1.0, 1.0).acos();
            assert!(
                tilt < 10f64.to_radians(),
                "{faults}: completed tilted by {tilt} rad"
            );
        }
    }
}

#[test]
fn a_link_down_is_told_from_a_lost_robot_by_the_payload_keeping_its_support() {
    use cablelift_core::agent::Noticed;
    use cablelift_core::world::Outcome;
    // Robot 5's radio down for a second, its rotors and cable fine: the others find it silent,
    // as they would a lost robot, but the payload keeps its support, so they go on sharing the
    // wrench with it; robot 5, finding every peer silent, takes it as its own link.
    for name in ["hexagon6", "square4"] {
        let last = if name == "hexagon6" { 5 } else { 3 };
        let s = scenario(
            name,
            &format!(
                "[{{ kind = \"link\", robots = [{last}], start = 2.0, duration = 1.0, loss = 1.0 }}]"
            ),
        );
        let mut world = World::new(&s).unwrap();
        let log = world.run().unwrap();
        assert_eq!(log.outcome, Some(Outcome::Completed), "{name}");
        for k in 0..s.team.len() {
            let noticed = world.agents()[k].noticed();
            let silent = noticed
                .iter()
                .filter(|(_, what)| matches!(what, Noticed::PeerSilent(_)))
                .count();
            // The others each notice robot `last`; it notices every one of them.
            let expected = if k == last { s.team.len() - 1 } else { 1 };
            assert_eq!(silent, expected, "{name} robot {k}: {noticed:?}");
        }
        let peak = log
            .window()
            .iter()
            .map(|&i| (log.payload_position[i] - log.payload_position_des[i]).norm())
            .fold(0.0, f64::max);
        assert!(peak < 0.05, "{name}: peak error {peak} m");
    }
}

#[test]
fn a_payload_heavier_than_believed_is_lifted_to_its_reference_with_the_disturbance_estimate() {
    use cablelift_core::world::Outcome;
    // The payload 25 % heavier than the robots are told: 20 % of its weight, 1.96 m/s², goes
    // missing. With the payload loop's integral bounded at 0.1 m s (K_i × 0.1 = 0.1 m/s²: it
    // cannot hold the weight, so that what is measured is the estimate alone) the payload
    // flies centimetres low; the vertical disturbance estimate, cancelled, takes the sag out.
    let fly = |disturbance: &str| {
        let s = ScenarioDocument::load("circle")
            .unwrap()
            .with_override_str("gains.payload.integral_limit", "0.1")
            .unwrap()
            .with_override_str("payload.mass", "0.3125")
            .unwrap()
            .with_override_str("belief.payload.mass", "0.25")
            .unwrap()
            .with_override_str("estimation.payload.disturbance", disturbance)
            .unwrap()
            .scenario()
            .unwrap();
        let mut world = World::new(&s).unwrap();
        let log = world.run().unwrap();
        assert_eq!(log.outcome, Some(Outcome::Completed), "{disturbance}");
        log.summary().rmse[2]
    };
    let (without, with) = (fly("false"), fly("true"));
    assert!(
        with < 0.5 * without,
        "z RMSE {with} m with the estimate, {without} m without"
    );
}

#[test]
fn a_robot_whose_rotor_weakens_finds_it_and_the_team_lands_the_payload_safely() {
    use cablelift_core::agent::Noticed;
    use cablelift_core::world::{AbortReason, Detector, Outcome, MAX_ROBOT_TOUCHDOWN};
    // One rotor of robot 3 at 70 % of its thrust, 2 s into the trajectory. At 77 % of its
    // maximum thrust to hover it can no longer hold its yaw (its rotor and the one opposite
    // at 70 % at most, and the other pair no more than they for no yaw): it finds which rotor
    // from its gyro and rotor speeds, allocates on what that rotor gives, and asks the team to
    // land, which it does, the robot turning about its thrust axis.
    let t0 = trajectory_start("circle");
    let s = scenario(
        "circle",
        "[{ kind = \"rotor\", robots = [2], start = 2.0, rotor = 1, factor = 0.7 }]",
    );
    let mut world = World::new(&s).unwrap();
    let log = world.run().unwrap();
    match &log.outcome {
        Some(Outcome::Aborted {
            reason: AbortReason::LandedEarly { touchdown, .. },
            ..
        }) => assert!(*touchdown <= MAX_ROBOT_TOUCHDOWN, "{touchdown} m/s"),
        other => panic!("{other:?}"),
    }
    let (t, _) = world.agents()[2]
        .noticed()
        .iter()
        .find(|(_, what)| *what == Noticed::RotorWeak(1))
        .copied()
        .expect("the rotor is noticed");
    let late = t - (t0 + 2.0);
    assert!(late > 0.1 && late < 0.3, "{late} s");
    // The others were told by the landing (their own rotors are sound).
    for k in [0, 1] {
        assert!(
            !world.agents()[k]
                .noticed()
                .iter()
                .any(|(_, what)| matches!(what, Noticed::RotorWeak(_))),
            "robot {k}"
        );
        assert!(world.agents()[k].landing_early().is_some(), "robot {k}");
    }
    let report = &world.fault_reports()[0];
    assert_eq!(report.detector, Detector::OwnRotors);
    assert_eq!(report.detected.map(|(_, k)| k), Some(2));
    assert!(world.false_alarms().is_empty());
}

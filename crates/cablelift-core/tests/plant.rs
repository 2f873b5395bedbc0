//! The analytic plant: conservation laws, slack and taut cables, ground, determinism.

// Robots are indexed by k as in the paper.
#![allow(clippy::needless_range_loop)]

mod common;

use cablelift_core::dynamics::quadrotor::{rotor_wrench, speed_for_thrust};
use cablelift_core::dynamics::{BodyState, RobotState, TeamState};
use cablelift_core::model::{load_scenario, Scenario};
use cablelift_core::sim::{AnalyticPlant, Plant, SolverParameters};
use cablelift_core::Error;
use nalgebra::{UnitQuaternion, Vector3};

const NO_DRAG: [(&str, &str); 2] = [
    ("payload.drag", "{ linear = 0.0, quadratic = 0.0 }"),
    ("team.airframe.drag", "{ linear = 0.0, quadratic = 0.0 }"),
];

fn scenario(extra: &[(&str, &str)]) -> Scenario {
    let mut all: Vec<(&str, &str)> = NO_DRAG.to_vec();
    all.extend_from_slice(extra);
    common::circle(&all)
}

/// Total mechanical energy: kinetic (translation and rotation) plus gravitational, J.
fn energy(s: &Scenario, state: &TeamState) -> f64 {
    let g = s.physics.gravity;
    let body = |m: f64, j: &nalgebra::Matrix3<f64>, b: &BodyState| {
        0.5 * m * b.velocity.norm_squared()
            + 0.5 * b.angular_velocity.dot(&(j * b.angular_velocity))
            + m * g * b.position.z
    };
    let team = &s.team;
    body(team.payload.mass, &team.payload.inertia, &state.payload)
        + state
            .robots
            .iter()
            .zip(&team.robots)
            .map(|(r, spec)| body(spec.mass, &spec.inertia, &r.body))
            .sum::<f64>()
}

/// Linear momentum and angular momentum about the origin, in I.
fn momentum(s: &Scenario, state: &TeamState) -> (Vector3<f64>, Vector3<f64>) {
    let team = &s.team;
    let mut bodies = vec![(team.payload.mass, team.payload.inertia, state.payload)];
    for (r, spec) in state.robots.iter().zip(&team.robots) {
        bodies.push((spec.mass, spec.inertia, r.body));
    }
    let mut p = Vector3::zeros();
    let mut l = Vector3::zeros();
    for (m, j, b) in bodies {
        p += b.velocity * m;
        l += b.position.cross(&(b.velocity * m)) + b.orientation * (j * b.angular_velocity);
    }
    (p, l)
}

/// Distance from each robot to its attach point minus the cable length, m.
fn length_errors(s: &Scenario, state: &TeamState) -> Vec<f64> {
    s.team
        .robots
        .iter()
        .zip(&state.robots)
        .map(|(spec, r)| {
            let attach = state.payload.position + state.payload.orientation * spec.attach_point;
            (attach - r.body.position).norm() - spec.cable_length
        })
        .collect()
}

/// A taut team in the air: payload at `height`, each robot on its cable along `xi[k]`, with
/// the given payload velocity and body rate and each robot moving with its attach point plus a
/// swing `ξ̇_k = swing[k] × ξ_k` (so the cables start at their lengths and not separating).
#[allow(clippy::too_many_arguments)]
fn taut_state(
    s: &Scenario,
    height: f64,
    attitude: UnitQuaternion<f64>,
    xi: &[Vector3<f64>],
    payload_velocity: Vector3<f64>,
    payload_rate: Vector3<f64>,
    swing: &[Vector3<f64>],
    rotor_speeds: &[[f64; 4]],
) -> TeamState {
    let payload = BodyState {
        position: Vector3::new(0.0, 0.0, height),
        velocity: payload_velocity,
        orientation: attitude,
        angular_velocity: payload_rate,
    };
    let robots = s
        .team
        .robots
        .iter()
        .enumerate()
        .map(|(k, spec)| {
            let r = payload.orientation.to_rotation_matrix();
            let attach = payload.position + r * spec.attach_point;
            let attach_velocity = payload.velocity + r * payload_rate.cross(&spec.attach_point);
            let xi_k = xi[k].normalize();
            let xi_dot = swing[k].cross(&xi_k);
            RobotState {
                body: BodyState {
                    position: attach - xi_k * spec.cable_length,
                    velocity: attach_velocity - xi_dot * spec.cable_length,
                    orientation: UnitQuaternion::identity(),
                    angular_velocity: Vector3::new(0.01, -0.005 * k as f64, 0.02),
                },
                rotor_speeds: rotor_speeds[k],
            }
        })
        .collect();
    TeamState {
        time: 0.0,
        payload,
        robots,
    }
}

/// Rotor speeds at which each robot carries its weight and a third of the payload's.
fn shared_hover_speeds(s: &Scenario) -> Vec<f64> {
    let g = s.physics.gravity;
    s.team
        .robots
        .iter()
        .map(|r| speed_for_thrust(&r.rotor, (r.mass + s.team.payload.mass / 3.0) * g))
        .collect()
}

/// The circle without drag, ground off, every loop at `1/dt` Hz.
fn at_step(dt: f64) -> Scenario {
    let rate = format!("{}", 1.0 / dt);
    scenario(&[
        ("physics.ground", "false"),
        ("rates.physics", &rate),
        ("rates.control", &rate),
        ("rates.imu", &rate),
        ("team.airframe.camera.rate", &rate),
        // A frame of one step holds no 4 ms exposure (it only blurs rendered images).
        ("team.airframe.camera.exposure", "0.0"),
    ])
}

fn outward_cables(s: &Scenario, tilt: f64) -> Vec<Vector3<f64>> {
    s.team
        .robots
        .iter()
        .map(|r| Vector3::new(-r.attach_point.x * tilt, -r.attach_point.y * tilt, -1.0).normalize())
        .collect()
}

#[test]
fn a_spinning_swinging_team_conserves_momentum() {
    spinning_team_conserves_momentum(&[]);
}

#[test]
fn momentum_is_conserved_with_a_payload_inertia_off_its_axes() {
    // Principal axes not along the payload's body axes: the full-matrix path of the step.
    spinning_team_conserves_momentum(&[(
        "payload.inertia",
        // diag(0.005, 0.007, 0.01) turned 0.4 rad about z and 0.3 rad about x.
        "[[0.005343024193, -0.000811328511, 0.000329823204], \
          [-0.000811328511, 0.006918972385, -0.000780105237], \
          [0.000329823204, -0.000780105237, 0.009738003422]]",
    )]);
}

fn spinning_team_conserves_momentum(extra: &[(&str, &str)]) {
    // No gravity, drag, ground or rotor thrust: only the cables act, and they act internally.
    let mut overrides = vec![
        ("physics.gravity", "0.0"),
        ("physics.ground", "false"),
        ("team.airframe.rotor.speed_min", "0.0"),
    ];
    overrides.extend_from_slice(extra);
    let s = scenario(&overrides);
    let xi = outward_cables(&s, 1.5);
    let swing = [
        Vector3::new(0.5, -0.2, 0.0),
        Vector3::new(-0.3, 0.4, 0.1),
        Vector3::new(0.2, 0.3, -0.2),
    ];
    let attitude = UnitQuaternion::from_euler_angles(0.05, -0.03, 0.2);
    let state = taut_state(
        &s,
        1.0,
        attitude,
        &xi,
        Vector3::new(0.2, -0.1, 0.3),
        Vector3::new(0.4, -0.3, 1.5),
        &swing,
        &[[0.0; 4]; 3],
    );
    let mut plant = AnalyticPlant::new(&s).unwrap();
    plant.set_state(&state).unwrap();
    let (p0, l0) = momentum(&s, plant.state());
    let (mut taut_steps, mut slack_steps) = (0, 0);
    for _ in 0..10_000 {
        plant.step(&[[0.0; 4]; 3], 1).unwrap();
        for &t in plant.cable_taut() {
            if t {
                taut_steps += 1
            } else {
                slack_steps += 1
            }
        }
    }
    let (p1, l1) = momentum(&s, plant.state());
    // Each step adds rounding of a few ulp of the momenta; 10⁴ steps stay below 1e-11 of scale.
    let p_scale = 1.0;
    let l_scale = l0.norm();
    assert!(
        (p1 - p0).norm() < 1e-11 * p_scale,
        "linear momentum drifted by {:e}",
        (p1 - p0).norm()
    );
    assert!(
        (l1 - l0).norm() < 1e-11 * l_scale,
        "angular momentum drifted by {:e}",
        (l1 - l0).norm()
    );
    // The motion exercised both states of the cables, and impulses at each tautening.
    assert!(
        taut_steps > 1000 && slack_steps > 0,
        "taut {taut_steps}, slack {slack_steps}"
    );
}

/// Runs the hovering, rocking team for `seconds` at physics step `dt`, returning the largest
/// |E(t) − E(0) − W(t)| with W the rotor work, and the bound `dt Σ_b max|F_b| max|v_b|` (see
/// the test below).
fn energy_balance(dt: f64, seconds: f64) -> (f64, f64, usize) {
    let s = at_step(dt);
    let g = s.physics.gravity;
    let hover = shared_hover_speeds(&s);
    let speeds: Vec<[f64; 4]> = hover.iter().map(|&w| [w; 4]).collect();
    let xi = outward_cables(&s, 0.0);
    let swing = [
        Vector3::new(0.1, 0.0, 0.0),
        Vector3::new(0.0, 0.1, 0.0),
        Vector3::new(-0.05, 0.05, 0.0),
    ];
    let state = taut_state(
        &s,
        1.0,
        UnitQuaternion::identity(),
        &xi,
        Vector3::new(0.05, 0.0, 0.0),
        Vector3::new(0.02, 0.0, 0.05),
        &swing,
        &speeds,
    );
    let mut plant = AnalyticPlant::new(&s).unwrap();
    plant.set_state(&state).unwrap();
    let e0 = energy(&s, plant.state());
    let (mut work, mut worst) = (0.0, 0.0f64);
    // Largest net force (N) and speed (m/s) per body, payload first; largest moment (N m) and
    // rate (rad/s) per body, robots first and the payload last.
    let mut max_force = [0.0f64; 4];
    let mut max_speed = [0.0f64; 4];
    let mut max_moment = [0.0f64; 4];
    let mut max_rate = [0.0f64; 4];
    let steps = (seconds / dt).round() as usize;
    let mut slack_steps = 0;
    for i in 0..steps {
        let t = i as f64 * dt;
        // Rock each robot: ±1.5 % on opposite rotor pairs, at 0.7 Hz, out of phase.
        let commands: Vec<[f64; 4]> = (0..3)
            .map(|k| {
                let a = 0.015 * (2.0 * std::f64::consts::PI * 0.7 * t + k as f64).sin();
                let w = hover[k];
                [w * (1.0 + a), w * (1.0 - a), w * (1.0 + a), w * (1.0 - a)]
            })
            .collect();
        let before = plant.state().clone();
        plant.step(&commands, 1).unwrap();
        let after = plant.state();
        slack_steps += plant.cable_taut().iter().filter(|t| !**t).count();
        for k in 0..3 {
            let spec = &s.team.robots[k];
            let (b, a) = (&before.robots[k], &after.robots[k]);
            let (thrust, moment) = rotor_wrench(spec, &b.rotor_speeds);
            let u = b.body.orientation * Vector3::new(0.0, 0.0, thrust);
            // The scheme's own work: force times the mean of the velocities across the step.
            work += dt
                * (u.dot(&(b.body.velocity + a.body.velocity)) * 0.5
                    + moment.dot(&(b.body.angular_velocity + a.body.angular_velocity)) * 0.5);
            // Net force on the robot: thrust, weight and its cable's pull.
            let cable = plant.cable_tensions()[k];
            let net = u - Vector3::z() * spec.mass * g;
            max_force[k + 1] = max_force[k + 1].max(net.norm() + cable);
            max_speed[k + 1] = max_speed[k + 1].max(a.body.velocity.norm());
            max_moment[k] = max_moment[k].max(moment.norm());
            max_rate[k] = max_rate[k].max(a.body.angular_velocity.norm());
        }
        max_force[0] =
            max_force[0].max(s.team.payload.mass * g + plant.cable_tensions().iter().sum::<f64>());
        max_speed[0] = max_speed[0].max(after.payload.velocity.norm());
        let cable_moment: f64 = s
            .team
            .robots
            .iter()
            .zip(plant.cable_tensions())
            .map(|(r, t)| r.attach_point.norm() * t)
            .sum();
        max_moment[3] = max_moment[3].max(cable_moment);
        max_rate[3] = max_rate[3].max(after.payload.angular_velocity.norm());
        worst = worst.max((energy(&s, after) - e0 - work).abs());
    }
    let bound = dt
        * (max_force
            .iter()
            .zip(&max_speed)
            .map(|(f, v)| f * v)
            .sum::<f64>()
            + max_moment
                .iter()
                .zip(&max_rate)
                .map(|(m, w)| m * w)
                .sum::<f64>());
    (worst, bound, slack_steps)
}

#[test]
fn energy_changes_by_the_rotor_work_to_first_order_in_the_step() {
    // Semi-implicit Euler changes a body's kinetic energy under a net force F by dt F·(v + v⁺)/2
    // exactly, while positions move by dt v⁺: the energy account is off by ½ dt F·(v⁺ − v) per
    // step. Summed over a run that is ½ dt ∫ F·dv, which for slowly varying F is
    // ½ dt F·(v_end − v_start): at most dt max|F| max|v|, per body and per channel (net force
    // times speed, moment times rate, cable forces included). Halving dt must halve the error.
    let (err_1ms, bound_1ms, slack_1ms) = energy_balance(1e-3, 10.0);
    let (err_half, _, slack_half) = energy_balance(5e-4, 10.0);
    assert_eq!(
        (slack_1ms, slack_half),
        (0, 0),
        "no tautening event: every cable stays taut"
    );
    assert!(
        err_1ms <= bound_1ms,
        "|ΔE − W| = {err_1ms:e} J exceeds the bound {bound_1ms:e} J"
    );
    let ratio = err_1ms / err_half;
    assert!(
        (1.6..2.5).contains(&ratio),
        "first order: halving dt should halve the error, ratio {ratio}"
    );
    eprintln!("energy balance over 10 s: |ΔE − W| = {err_1ms:.3e} J at 1 ms (bound {bound_1ms:.3e} J), {err_half:.3e} J at 0.5 ms");
}

#[test]
fn a_robot_on_a_slack_cable_flies_freely_and_the_payload_does_not_feel_it() {
    let s = scenario(&[("physics.ground", "false")]);
    let g = s.physics.gravity;
    let hover = shared_hover_speeds(&s);
    let speeds: Vec<[f64; 4]> = hover.iter().map(|&w| [w; 4]).collect();
    let swing = [Vector3::zeros(); 3];
    let mut state = taut_state(
        &s,
        1.0,
        UnitQuaternion::identity(),
        &outward_cables(&s, 0.0),
        Vector3::zeros(),
        Vector3::zeros(),
        &swing,
        &speeds,
    );
    // Robot 3 is 15 cm closer to its attach point than its cable is long.
    state.robots[2].body.position.z -= 0.15;
    let run = |commands_3: [f64; 4]| {
        let mut plant = AnalyticPlant::new(&s).unwrap();
        plant.set_state(&state).unwrap();
        let mut commands = speeds.clone();
        commands[2] = commands_3;
        let mut states = Vec::new();
        for _ in 0..100 {
            let before = plant.state().robots[2];
            plant.step(&commands, 1).unwrap();
            assert!(!plant.cable_taut()[2]);
            assert_eq!(plant.cable_tensions()[2], 0.0);
            // Free flight: Δv = dt (u/m − g e3), exactly what thrust and gravity give.
            let (thrust, _) = rotor_wrench(&s.team.robots[2], &before.rotor_speeds);
            let u = before.body.orientation * Vector3::new(0.0, 0.0, thrust);
            let expected = before.body.velocity
                + (u / s.team.robots[2].mass - Vector3::z() * g) * s.physics_step();
            assert!((plant.state().robots[2].body.velocity - expected).norm() < 1e-14);
            states.push(plant.state().payload);
        }
        states
    };
    // Whatever robot 3 does on its slack cable, the payload moves the same, bit for bit.
    let a = run([1200.0, 1250.0, 1200.0, 1250.0]);
    let b = run([900.0, 900.0, 950.0, 950.0]);
    assert_eq!(a, b);
}

#[test]
fn cables_go_slack_and_taut_again_and_never_push() {
    let s = common::circle(&[]);
    let mut plant = AnalyticPlant::new(&s).unwrap();
    let w_max = s.team.robots[0].rotor.speed_max;
    let (mut taut, mut slack) = (0, 0);
    // Take off hard, then cut and restore thrust: cables tauten, slacken and tauten again.
    for i in 0..3000 {
        let phase = (i / 300) % 3;
        let w = match phase {
            0 => 0.95 * w_max,
            1 => 0.5 * w_max,
            _ => 0.9 * w_max,
        };
        plant.step(&[[w; 4]; 3], 1).unwrap();
        for (t, &is_taut) in plant.cable_tensions().iter().zip(plant.cable_taut()) {
            assert!(*t >= 0.0, "negative tension {t}");

            if is_taut {
                taut += 1
            } else {
                slack += 1
            }
        }
    }
    assert!(taut > 1000 && slack > 1000, "taut {taut}, slack {slack}");
}

#[test]
fn a_dropped_payload_is_caught_with_an_impulse_and_no_energy_is_created() {
    let s = scenario(&[("physics.ground", "false")]);
    let g = s.physics.gravity;
    // Robots hover in place (thrust = own weight, level); the payload starts 15 cm above the
    // height at which its cables are taut, at rest, and falls.
    let speeds: Vec<[f64; 4]> = s
        .team
        .robots
        .iter()
        .map(|r| [speed_for_thrust(&r.rotor, r.mass * g); 4])
        .collect();
    let mut state = taut_state(
        &s,
        1.0,
        UnitQuaternion::identity(),
        &outward_cables(&s, 0.0),
        Vector3::zeros(),
        Vector3::zeros(),
        &[Vector3::zeros(); 3],
        &speeds,
    );
    for r in &mut state.robots {
        r.body.angular_velocity = Vector3::zeros();
    }
    state.payload.position.z += 0.15;
    let mut plant = AnalyticPlant::new(&s).unwrap();
    plant.set_state(&state).unwrap();
    let mut balance = vec![energy(&s, plant.state())]; // E − W, W the rotor work
    let mut work = 0.0;
    let mut catch_step: Option<usize> = None;
    let mut peak_tension = 0.0f64;
    for i in 0..400 {
        let before = plant.state().clone();
        plant.step(&speeds, 1).unwrap();
        for k in 0..3 {
            let (thrust, _) = rotor_wrench(&s.team.robots[k], &before.robots[k].rotor_speeds);
            let u = before.robots[k].body.orientation * Vector3::new(0.0, 0.0, thrust);
            work += s.physics_step()
                * u.dot(&(before.robots[k].body.velocity + plant.state().robots[k].body.velocity))
                * 0.5;
        }
        balance.push(energy(&s, plant.state()) - work);
        if plant.cable_taut().iter().all(|t| *t) && catch_step.is_none() {
            catch_step = Some(i);
        }
        peak_tension = peak_tension.max(plant.cable_tensions()[0]);
    }
    let i = catch_step.expect("the cables tauten");
    // Free fall of 15 cm takes √(2 h / g) = 175 ms.
    assert!(
        (i as f64 * 1e-3 - (2.0 * 0.15 / g).sqrt()).abs() < 0.01,
        "caught at step {i}"
    );
    // Perfectly inelastic catch of the payload by the three robots: the relative speed
    // √(2 g h) is lost on the reduced mass m_L·3m_r/(m_L + 3m_r).
    let (m_l, m_r) = (s.team.payload.mass, 3.0 * s.team.robots[0].mass);
    let ideal_loss = 0.5 * m_l * m_r / (m_l + m_r) * 2.0 * g * 0.15;
    let lost = balance[i.saturating_sub(2)] - balance[i + 5];
    assert!(lost > 0.0, "energy was created: {lost:e} J");
    assert!(
        (lost - ideal_loss).abs() < 0.05 * ideal_loss,
        "lost {lost} J, inelastic catch loses {ideal_loss} J"
    );
    assert!(
        *balance.last().unwrap() < balance[0],
        "no energy is created over the whole drop"
    );
    // The catch is an impulse: the tension in that step is far above the static load.
    assert!(
        peak_tension > 20.0 * m_l * g / 3.0,
        "peak tension {peak_tension} N"
    );
    // And the cables end at their length.
    assert!(length_errors(&s, plant.state())
        .iter()
        .all(|e| e.abs() < 1e-6));
}

#[test]
fn taut_cable_lengths_stay_within_a_micrometre_over_a_minute() {
    let s = common::circle(&[("physics.ground", "false")]);
    let hover = shared_hover_speeds(&s);
    let speeds: Vec<[f64; 4]> = hover.iter().map(|&w| [w; 4]).collect();
    let swing = [
        Vector3::new(0.3, 0.0, 0.0),
        Vector3::new(0.0, 0.3, 0.0),
        Vector3::new(-0.2, 0.2, 0.0),
    ];
    let state = taut_state(
        &s,
        1.0,
        UnitQuaternion::identity(),
        &outward_cables(&s, 0.0),
        Vector3::new(0.2, 0.0, 0.0),
        Vector3::new(0.1, 0.0, 0.3),
        &swing,
        &speeds,
    );
    let mut plant = AnalyticPlant::new(&s).unwrap();
    plant.set_state(&state).unwrap();
    let mut worst = 0.0f64;
    let mut taut_samples = 0;
    for _ in 0..60_000 {
        plant.step(&speeds, 1).unwrap();
        for (e, taut) in length_errors(&s, plant.state())
            .iter()
            .zip(plant.cable_taut())
        {
            assert!(*e < 1e-6, "a cable is {e:e} m too long");
            if *taut {
                worst = worst.max(e.abs());
                taut_samples += 1;
            }
        }
    }
    assert!(taut_samples > 100_000, "{taut_samples}");
    assert!(worst < 1e-6, "taut length error {worst:e} m");
    eprintln!("largest taut cable length error over 60 s: {worst:.3e} m");
}

#[test]
fn the_ground_holds_the_payload_and_stops_falling_robots() {
    let s = common::circle(&[("team.airframe.rotor.speed_min", "0.0")]);
    let mut plant = AnalyticPlant::new(&s).unwrap();
    let ground = s.team.ground_height();
    // Rotors off: the robots fall onto the ground beside the resting payload.
    for _ in 0..3000 {
        plant.step(&[[0.0; 4]; 3], 1).unwrap();
        let st = plant.state();
        assert!(
            st.payload.position.z > -1e-6,
            "payload sank to {}",
            st.payload.position.z
        );
        for (r, spec) in st.robots.iter().zip(&s.team.robots) {
            assert!(r.body.position.z - spec.gear_height > ground - 1e-6);
        }
    }
    let st = plant.state();
    assert!(st.payload.velocity.norm() < 1e-6 && st.payload.position.norm() < 1e-6);
    for (r, spec) in st.robots.iter().zip(&s.team.robots) {
        assert!((r.body.position.z - spec.gear_height - ground).abs() < 1e-6);
        assert!(r.body.velocity.norm() < 1e-6);
    }
}

#[test]
fn the_same_seed_gives_the_same_flight_bit_for_bit() {
    let run = |seed: &str| {
        let s = common::circle(&[("wind.gust_std", "0.8"), ("seed", seed)]);
        let mut plant = AnalyticPlant::new(&s).unwrap();
        let w = 0.9 * s.team.robots[0].rotor.speed_max;
        plant.step(&[[w; 4]; 3], 2000).unwrap();
        plant.state().clone()
    };
    assert_eq!(run("7"), run("7"));
    assert_ne!(run("7"), run("8"));
}

#[test]
fn a_snapshot_restored_in_another_plant_continues_bit_for_bit() {
    // Gusts draw from the plant's stream and the solver starts from its last active set: a
    // snapshot carries both, so a fresh plant of the same scenario restored from it steps as
    // the original does. The bodies' state alone (`set_state`) does not: the gusts then go on
    // from the fresh plant's stream.
    let s = common::circle(&[("wind.gust_std", "0.8"), ("seed", "3")]);
    let w = 0.9 * s.team.robots[0].rotor.speed_max;
    let commands = [[w; 4]; 3];
    let mut original = AnalyticPlant::new(&s).unwrap();
    original.step(&commands, 700).unwrap();
    let snapshot = original.snapshot();
    assert_eq!(snapshot.state(), original.state());
    original.step(&commands, 700).unwrap();
    let mut resumed = AnalyticPlant::new(&s).unwrap();
    resumed.restore(&snapshot).unwrap();
    resumed.step(&commands, 700).unwrap();
    assert_eq!(resumed.state(), original.state());
    assert_eq!(resumed.cable_tensions(), original.cable_tensions());
    assert_eq!(resumed.wind_velocity(), original.wind_velocity());
    let mut state_only = AnalyticPlant::new(&s).unwrap();
    state_only.set_state(snapshot.state()).unwrap();
    state_only.step(&commands, 700).unwrap();
    assert_ne!(state_only.state(), original.state());
    // A snapshot of another team is refused and loses nothing.
    let other = AnalyticPlant::new(&load_scenario("square4").unwrap()).unwrap();
    let before = resumed.state().clone();
    assert!(resumed.restore(&other.snapshot()).is_err());
    assert_eq!(resumed.state(), &before);
}

#[test]
fn bad_commands_and_non_finite_states_are_refused_and_lose_nothing() {
    let s = common::circle(&[]);
    let mut plant = AnalyticPlant::new(&s).unwrap();
    let start = plant.state().clone();
    for bad in [
        vec![[1000.0; 4]; 2],
        vec![[1000.0, f64::NAN, 0.0, 0.0]; 3],
        vec![[-1.0; 4]; 3],
    ] {
        assert!(matches!(plant.step(&bad, 10), Err(Error::InvalidInput(_))));
        assert_eq!(plant.state(), &start);
    }
    // A velocity so large that the drag overflows: the error names the body, the state is kept.
    let mut wild = start.clone();
    wild.robots[1].body.velocity = Vector3::new(1e200, 0.0, 0.0);
    plant.set_state(&wild).unwrap();
    match plant.step(&[[1000.0; 4]; 3], 5) {
        Err(Error::NonFinite { body, quantity, .. }) => {
            assert_eq!((body.as_str(), quantity), ("robot 2", "velocity"));
        }
        other => panic!("expected a non-finite error, got {other:?}"),
    }
    assert_eq!(plant.state(), &wild);
    let mut nan = start.clone();
    nan.payload.angular_velocity.x = f64::NAN;
    assert!(matches!(plant.set_state(&nan), Err(Error::InvalidInput(_))));
}

#[test]
fn drag_carries_a_free_robot_to_the_wind_speed_with_its_time_constant() {
    // Linear drag only, a steady 1.5 m/s wind along x: a robot hovering on a slack cable
    // (thrust = weight, level) is blown along with v(t) = w (1 − e^{−c t/m}).
    let s = common::circle(&[
        ("physics.ground", "false"),
        ("payload.drag", "{ linear = 0.0, quadratic = 0.0 }"),
        ("team.airframe.drag", "{ linear = 0.05, quadratic = 0.0 }"),
        ("wind.velocity", "[1.5, 0.0, 0.0]"),
    ]);
    let g = s.physics.gravity;
    let spec = &s.team.robots[0];
    let speeds: Vec<[f64; 4]> = s
        .team
        .robots
        .iter()
        .map(|r| [speed_for_thrust(&r.rotor, r.mass * g); 4])
        .collect();
    let mut state = AnalyticPlant::initial_state(&s);
    for (r, w) in state.robots.iter_mut().zip(&speeds) {
        r.rotor_speeds = *w;
    }
    // The payload falls freely (no ground) away from the robots: the cables stay slack while
    // its fall lasts; the robots are all alike, so look at robot 1.
    let mut plant = AnalyticPlant::new(&s).unwrap();
    plant.set_state(&state).unwrap();
    let tau = spec.mass / 0.05; // 5 s
    let t = 0.1; // the payload falls 5 cm of its 10 cm of slack
    plant
        .step(&speeds, (t / s.physics_step()).round() as usize)
        .unwrap();
    assert!(
        plant.cable_taut().iter().all(|t| !*t),
        "the cables are slack"
    );
    let v = plant.state().robots[0].body.velocity;
    let expected = 1.5 * (1.0 - (-t / tau).exp());
    // Semi-implicit Euler follows the exponential to first order: relative error ≈ dt/(2τ).
    assert!(
        (v.x - expected).abs() < expected * 1e-3,
        "{} vs {expected}",
        v.x
    );
    assert!(v.z.abs() < 1e-12 && v.y.abs() < 1e-12, "{v}");
}

#[test]
fn one_plant_step_follows_the_taut_model_to_first_order() {
    use cablelift_core::dynamics::taut::{cable_tensions, taut_accelerations};
    use nalgebra::Rotation3;
    // Fixed taut states: the plant's velocity change over a step, divided by the step, must
    // approach the accelerations of (2)–(5), and its impulses over the step the tensions, as
    // O(dt).
    let run = |dt: f64, case: usize| -> (f64, f64) {
        let s = at_step(dt);
        let c = case as f64;
        let r_l = Rotation3::from_euler_angles(0.1 * c, -0.2 + 0.05 * c, 0.3);
        let omega_l = Vector3::new(0.3 - 0.1 * c, 0.2, -0.4 + 0.2 * c);
        let xi: Vec<Vector3<f64>> = (0..3)
            .map(|k| Vector3::new(0.2 * (k as f64 - 1.0), 0.1 * c - 0.1, -1.0).normalize())
            .collect();
        let omega: Vec<Vector3<f64>> = (0..3)
            .map(|k| {
                let w = Vector3::new(0.3 * c - 0.2, 0.2 * k as f64, 0.1);
                w - xi[k] * xi[k].dot(&w)
            })
            .collect();
        let thrust: Vec<Vector3<f64>> = (0..3)
            .map(|k| Vector3::new(0.2 * (c - 1.0), -0.1 * k as f64, 3.0 + 0.2 * k as f64))
            .collect();
        let mut omega_dot = vec![Vector3::zeros(); 3];
        let reduced = taut_accelerations(
            &s.team,
            s.physics.gravity,
            &r_l,
            &omega_l,
            &xi,
            &omega,
            &thrust,
            &mut omega_dot,
        )
        .unwrap();
        let mut tension = vec![0.0; 3];
        cable_tensions(
            &s.team,
            s.physics.gravity,
            &r_l,
            &omega_l,
            &xi,
            &omega,
            &thrust,
            &reduced,
            &mut tension,
        );
        assert!(tension.iter().all(|&t| t > 0.1), "a taut case: {tension:?}");
        // The plant state: robots on their cables, each turned so that its thrust is u_k.
        let payload = BodyState {
            position: Vector3::new(0.0, 0.0, 1.0),
            velocity: Vector3::zeros(),
            orientation: UnitQuaternion::from_rotation_matrix(&r_l),
            angular_velocity: omega_l,
        };
        let robots = (0..3)
            .map(|k| {
                let spec = &s.team.robots[k];
                let attach = payload.position + r_l * spec.attach_point;
                let attach_velocity = r_l * omega_l.cross(&spec.attach_point);
                let w = speed_for_thrust(&spec.rotor, thrust[k].norm());
                RobotState {
                    body: BodyState {
                        position: attach - xi[k] * spec.cable_length,
                        velocity: attach_velocity - omega[k].cross(&xi[k]) * spec.cable_length,
                        orientation: UnitQuaternion::rotation_between(&Vector3::z(), &thrust[k])
                            .unwrap(),
                        angular_velocity: Vector3::zeros(),
                    },
                    rotor_speeds: [w; 4],
                }
            })
            .collect();
        let mut plant = AnalyticPlant::new(&s).unwrap();
        plant
            .set_state(&TeamState {
                time: 0.0,
                payload,
                robots,
            })
            .unwrap();
        let commands: Vec<[f64; 4]> = plant
            .state()
            .robots
            .iter()
            .map(|r| r.rotor_speeds)
            .collect();
        // The scheme carries the cable's crossing speed as a small rate of its length from one step
        // to the next; a state set from outside has none, so its first step takes only half
        // the centripetal part of the tension. Compare the second step, whose start is dt away
        // from the reduced model's state.
        plant.step(&commands, 1).unwrap();
        let v1 = plant.state().payload.velocity;
        plant.step(&commands, 1).unwrap();
        let acc = (plant.state().payload.velocity - v1) / dt;
        let acc_err = (acc - reduced.payload_acceleration).norm()
            / reduced.payload_acceleration.norm().max(1.0);
        let t_err = plant
            .cable_tensions()
            .iter()
            .zip(&tension)
            .map(|(a, b)| (a - b).abs() / b)
            .fold(0.0, f64::max);
        (acc_err, t_err)
    };
    for case in 0..3 {
        let (a1, t1) = run(2e-4, case);
        let (a2, t2) = run(1e-4, case);
        // First order: small already, and halving with the step.
        assert!(a1 < 1e-2 && t1 < 1e-2, "case {case}: {a1:e}, {t1:e}");
        assert!(
            a2 < 0.65 * a1 && t2 < 0.65 * t1,
            "case {case}: {a1:e} → {a2:e}, {t1:e} → {t2:e}"
        );
    }
}

#[test]
fn cables_hold_their_length_in_a_fast_swing() {
    // Robots whirling at 8 m/s about their attach points (16 rad/s on 0.5 m cables), without
    // gravity: a large centripetal pull, and the length must still hold.
    let s = scenario(&[
        ("physics.gravity", "0.0"),
        ("physics.ground", "false"),
        ("team.airframe.rotor.speed_min", "0.0"),
    ]);
    let xi = outward_cables(&s, 1.0);
    let swing: Vec<Vector3<f64>> = xi
        .iter()
        .map(|x| x.cross(&Vector3::z()).normalize() * 16.0)
        .collect();
    let state = taut_state(
        &s,
        1.0,
        UnitQuaternion::identity(),
        &xi,
        Vector3::zeros(),
        Vector3::zeros(),
        &swing,
        &[[0.0; 4]; 3],
    );
    let mut plant = AnalyticPlant::new(&s).unwrap();
    plant.set_state(&state).unwrap();
    let speed = (state.robots[0].body.velocity - state.payload.velocity).norm();
    assert!(speed > 7.9, "relative speed {speed}");
    // Half a second, while the whirl stays symmetric and every cable taut (later it breaks
    // up into slack-and-catch, which the other tests cover).
    for _ in 0..500 {
        plant.step(&[[0.0; 4]; 3], 1).unwrap();
        assert!(plant.cable_taut().iter().all(|t| *t));
    }
    assert!(
        plant.max_cable_stretch() < 1e-6,
        "stretch {:e} m",
        plant.max_cable_stretch()
    );
}

#[test]
fn rotor_speed_differences_turn_the_robot_the_documented_way() {
    // A robot alone on a slack cable, level: speeding up rotor pairs must roll, pitch and yaw
    // it as the rotor layout says (0 front-left, 1 rear-left, 2 rear-right, 3 front-right;
    // 0 and 2 spin counter-clockwise, so their drag yaws the body clockwise).
    let s = scenario(&[("physics.ground", "false"), ("physics.gravity", "0.0")]);
    let (w, d) = (1200.0, 100.0);
    for (speeds, axis, sign) in [
        ([w + d, w + d, w, w], 0, 1.0), // left pair faster: roll right-handed about +x
        ([w + d, w, w, w + d], 1, -1.0), // front pair faster: nose up, about −y
        ([w + d, w, w + d, w], 2, -1.0), // counter-clockwise pair faster: yaw clockwise
    ] {
        let mut state = AnalyticPlant::initial_state(&s);
        for r in &mut state.robots {
            r.rotor_speeds = speeds;
        }
        let mut plant = AnalyticPlant::new(&s).unwrap();
        plant.set_state(&state).unwrap();
        plant.step(&[speeds; 3], 20).unwrap();
        let rate = plant.state().robots[0].body.angular_velocity;
        assert!(rate[axis] * sign > 1e-3, "axis {axis}: rate {rate}");
        for other in (0..3).filter(|&a| a != axis) {
            assert!(
                rate[other].abs() < 1e-9 * rate[axis].abs(),
                "axis {other}: {rate}"
            );
        }
    }
}

#[test]
fn a_failed_call_can_be_repeated_with_the_same_result() {
    // Gusts draw from the generator: a failing call gives the generator back too.
    let s = common::circle(&[("wind.gust_std", "0.5")]);
    let w = 0.9 * s.team.robots[0].rotor.speed_max;
    let mut plant = AnalyticPlant::new(&s).unwrap();
    let mut twin = AnalyticPlant::new(&s).unwrap();
    plant.step(&[[w; 4]; 3], 100).unwrap();
    twin.step(&[[w; 4]; 3], 100).unwrap();
    let good = plant.state().clone();
    let mut wild = good.clone();
    wild.robots[1].body.velocity = Vector3::new(1e200, 0.0, 0.0);
    plant.set_state(&wild).unwrap();
    assert!(plant.step(&[[w; 4]; 3], 10).is_err());
    plant.set_state(&good).unwrap();
    plant.step(&[[w; 4]; 3], 100).unwrap();
    twin.step(&[[w; 4]; 3], 100).unwrap();
    assert_eq!(plant.state(), twin.state());
}

#[test]
fn a_stretched_cable_is_taken_back_at_the_solvers_correction_speed() {
    // A taut hover with robot 1 set 2 mm beyond its cable: the solver pulls the stretch back at
    // most at `max_correction_speed`, so one 1 ms step takes back that speed × dt (and what
    // the step's forces add, the same for both settings), never the whole 2 mm at once.
    let s = scenario(&[("physics.ground", "false")]);
    let speeds = shared_hover_speeds(&s);
    let down = vec![-Vector3::z(); 3];
    let rotors: Vec<[f64; 4]> = speeds.iter().map(|&w| [w; 4]).collect();
    let zero = vec![Vector3::zeros(); 3];
    let mut state = taut_state(
        &s,
        1.0,
        UnitQuaternion::identity(),
        &down,
        Vector3::zeros(),
        Vector3::zeros(),
        &zero,
        &rotors,
    );
    state.robots[0].body.position.z += 0.002;
    let mut taken_back = Vec::new();
    for speed in [0.05, 0.01] {
        let params = SolverParameters {
            max_correction_speed: speed,
            ..SolverParameters::default()
        };
        let mut plant = AnalyticPlant::with_parameters(&s, params).unwrap();
        assert_eq!(plant.model().parameters(), &params);
        plant.set_state(&state).unwrap();
        plant.step(&rotors, 1).unwrap();
        let stretch = length_errors(&s, plant.state())[0];
        taken_back.push(0.002 - stretch);
    }
    let dt = s.physics_step();
    for (got, speed) in taken_back.iter().zip([0.05, 0.01]) {
        assert!(
            (got - speed * dt).abs() < 0.1 * speed * dt,
            "{got} vs {}",
            speed * dt
        );
    }
    // Parameters out of their domain are refused, naming the field.
    let bad = SolverParameters {
        refinement_tolerance: -1.0,
        ..SolverParameters::default()
    };
    let e = AnalyticPlant::with_parameters(&s, bad).unwrap_err();
    assert!(e.to_string().contains("refinement_tolerance"), "{e}");
}

/// The payload resting on the ground at the start with `velocity` (m/s, I), the robots at rest
/// above it on slack cables holding their own weight, under `extra`: its velocity after `t` s.
fn sliding(extra: &[(&str, &str)], velocity: Vector3<f64>, t: f64) -> (Vector3<f64>, Vector3<f64>) {
    let s = scenario(extra);
    let mut plant = AnalyticPlant::new(&s).unwrap();
    let mut state = AnalyticPlant::initial_state(&s);
    state.payload.velocity = velocity;
    plant.set_state(&state).unwrap();
    let commands: Vec<[f64; 4]> = state.robots.iter().map(|r| r.rotor_speeds).collect();
    let steps = (t / plant.model().step()).round() as usize;
    plant.step(&commands, steps).unwrap();
    (
        plant.state().payload.velocity,
        plant.state().payload.position,
    )
}

#[test]
fn a_payload_sliding_on_the_ground_slows_at_mu_g_and_one_pushed_below_mu_m_g_holds_still() {
    let g = 9.81;
    for mu in [0.2, 0.5] {
        let friction = mu.to_string();
        let sets = [
            ("physics.ground_friction", friction.as_str()),
            ("payload.drag", "{ linear = 0.0, quadratic = 0.0 }"),
        ];
        // Kinetic: v(t) = v₀ − μ g t until it stops (v₀/(μ g) = 0.2 s and more here).
        let (v, _) = sliding(&sets, Vector3::new(0.4, 0.3, 0.0), 0.08);
        let expected = 0.5 - mu * g * 0.08;
        assert!(
            (v.xy().norm() - expected).abs() < 1e-5,
            "μ {mu}: {} against {expected}",
            v.xy().norm()
        );
        // Along the sliding direction, to within the turn of a plate whose friction acts below
        // its centre of mass (it pitches, its contacts' loads part by a few per cent, and their
        // equal-and-opposite frictions no longer meet on the centre of mass: 0.07 % here).
        assert!((v.x / v.y - 4.0 / 3.0).abs() < 3e-3, "{v:?}");
        // And it stops: after twice the stopping time it is at rest.
        let (v, _) = sliding(
            &sets,
            Vector3::new(0.4, 0.3, 0.0),
            2.0 * 0.5 / (mu * g) + 0.05,
        );
        assert!(v.xy().norm() < 1e-6, "μ {mu}: {v:?}");
    }
    // Static: a 3 m/s wind pushes the payload with 0.18 N, below μ m g = 1.2 N: it holds still;
    // on a frictionless floor the same push slides it at F/m.
    let wind = [("wind.velocity", "[3.0, 0.0, 0.0]")];
    let held = [wind[0], ("physics.ground_friction", "0.5")];
    let (v, x) = sliding(&held, Vector3::zeros(), 1.0);
    assert!(v.norm() < 1e-6 && x.xy().norm() < 1e-6, "{v:?} {x:?}");
    let (v, _) = sliding(&wind, Vector3::zeros(), 0.5);
    let s = scenario(&[]);
    let push = s.team.payload.drag.quadratic * 9.0;
    assert!(
        (v.x - push / s.team.payload.mass * 0.5).abs() < 0.02,
        "{v:?}"
    );
    // Out of its domain the coefficient is refused, naming the key.
    let e = cablelift_core::model::ScenarioDocument::load("circle")
        .unwrap()
        .with_override_str("physics.ground_friction", "-0.1")
        .unwrap()
        .scenario()
        .unwrap_err()
        .to_string();
    assert!(e.contains("physics.ground_friction"), "{e}");
}

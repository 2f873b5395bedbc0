//! Every flight ends with a named outcome: each reason a flight can be stopped for, reached by a
//! scenario that provokes it, and the share of the trajectory flown.

use cablelift_core::model::{Scenario, ScenarioDocument};
use cablelift_core::sim::Plant;
use cablelift_core::world::{AbortReason, Outcome, World};

fn scenario(name: &str, sets: &[(&str, &str)]) -> Scenario {
    let mut d = ScenarioDocument::load(name).unwrap();
    for (k, v) in sets {
        d = d.with_override_str(k, v).unwrap();
    }
    d.scenario().unwrap()
}

/// The flight's outcome, the time it ended and the share of its trajectory flown.
fn fly(s: &Scenario) -> (Outcome, f64, f64) {
    let mut world = World::new(s).unwrap();
    let log = world.run().unwrap();
    let end = log.time.last().copied().unwrap_or(0.0);
    (log.outcome.clone().unwrap(), end, world.trajectory_flown())
}

fn reason(outcome: &Outcome) -> &AbortReason {
    match outcome {
        Outcome::Aborted { reason, .. } => reason,
        Outcome::Completed => panic!("the flight completed"),
    }
}

#[test]
fn the_paper_circle_completes_and_flies_all_of_its_trajectory() {
    let (outcome, _, flown) = fly(&scenario("circle", &[]));
    assert_eq!(outcome, Outcome::Completed);
    assert_eq!(flown, 1.0);
}

#[test]
fn a_completed_flight_ends_with_every_robot_set_down_beside_the_payload_its_rotors_stopped() {
    use cablelift_core::agent::Phase;
    use cablelift_core::dynamics::TeamState;
    for (name, seed) in [("square4", "1"), ("circle-real", "2")] {
        let s = scenario(name, &[("seed", seed)]);
        let mut world = World::new(&s).unwrap();
        let start = world.plant().state().clone();
        let log = world.run().unwrap();
        assert_eq!(log.outcome, Some(Outcome::Completed), "{name}");
        let end = world.plant().state();
        let ground = s.team.ground_height();
        let centre = |st: &TeamState| st.payload.position.xy();
        for k in 0..s.team.len() {
            let body = &end.robots[k].body;
            // On the ground, not bouncing (square4's floor is frictionless: a robot on it may
            // slide).
            let gear = body.position.z - s.team.robots[k].gear_height - ground;
            assert!(gear.abs() < 5e-3, "{name} robot {k}: gear {gear} m up");
            assert!(
                body.velocity.z.abs() < 0.01,
                "{name} robot {k}: {}",
                body.velocity
            );
            // Farther out from the payload than it flew (it swung out on its slack cable), its
            // cable slack at the end.
            let out = (body.position.xy() - centre(end)).norm();
            let before = (start.robots[k].body.position.xy() - centre(&start)).norm();
            assert!(out > before + 0.2, "{name} robot {k}: {out} vs {before}");
            assert_eq!(
                log.cable_tension.last().unwrap()[k],
                0.0,
                "{name} robot {k}"
            );
            // Its mission over on the ground: the rotors are commanded to stop.
            let agent = &world.agents()[k];
            assert_eq!(agent.phase(), Phase::Done);
            assert!(agent.setting_down() && agent.grounded());
            // Its rotors, built and calibrated unequally in circle-real, taken for sound.
            assert_eq!(agent.weak_rotor(), None, "{name} robot {k}");
        }
        assert!(
            world.false_alarms().is_empty(),
            "{name}: {:?}",
            world.false_alarms()
        );
        // The set-down is logged as its own phase, after the landing.
        let setdown = log
            .phase
            .iter()
            .position(|p| *p == Some(Phase::Setdown))
            .unwrap();
        let land = log
            .phase
            .iter()
            .position(|p| *p == Some(Phase::Land))
            .unwrap();
        assert!(setdown > land);
    }
}

#[test]
fn robots_that_start_closer_than_the_configured_separation_are_refused() {
    // The paper's robots start 0.534 m apart.
    let e = ScenarioDocument::load("circle")
        .unwrap()
        .with_override_str("safety.min_robot_distance", "0.6")
        .unwrap()
        .scenario()
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("safety.min_robot_distance") && e.contains("0.534 m apart"),
        "{e}"
    );
}

#[test]
fn robots_that_come_closer_than_the_configured_separation_stop_the_flight() {
    // The paper's robots start 0.534 m apart and draw together as the cables take the
    // payload's weight in the take-off.
    let (outcome, end, flown) = fly(&scenario(
        "circle",
        &[("safety.min_robot_distance", "0.53")],
    ));
    match reason(&outcome) {
        AbortReason::RobotsTooClose {
            distance, limit, ..
        } => assert!(*distance <= 0.53 && *limit == 0.53, "{distance}"),
        other => panic!("{other:?}"),
    }
    assert!(end > 0.1 && end < 3.0, "{end}");
    assert_eq!(flown, 0.0);
}

#[test]
fn a_thrust_the_rotors_cannot_give_stops_the_flight() {
    // A payload near the team's limit (96.8 % at its trajectory's peak) in a 6 m/s wind: the
    // controllers ask robot 1 for more than its rotors give, longer than the payload loop's
    // time constant 1/√k_p (0.57 s with the paper's gains).
    let s = scenario(
        "circle",
        &[
            ("payload.mass", "0.5"),
            ("state", "truth"),
            ("wind.velocity", "[6.0, 0.0, 0.0]"),
        ],
    );
    let (outcome, _, _) = fly(&s);
    match reason(&outcome) {
        AbortReason::InfeasibleThrust { demand, lasted, .. } => {
            let time_constant = 1.0 / s.gains.payload.kp[0].min(s.gains.payload.kp[1]).sqrt();
            assert!(
                *demand > 1.0 && *lasted > time_constant,
                "{demand} {lasted}"
            );
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn a_payload_that_touches_the_ground_in_flight_stops_it() {
    // A trajectory 2 mm above the payload's rest, flown in a 3 m/s down-draught that the plan
    // does not know of: the drag presses the payload onto the ground in the transfer.
    let (outcome, _, flown) = fly(&scenario(
        "circle",
        &[
            ("trajectory.height", "0.002"),
            ("wind.velocity", "[0.0, 0.0, -3.0]"),
        ],
    ));
    assert!(matches!(
        reason(&outcome),
        AbortReason::PayloadHitGround { .. }
    ));
    assert_eq!(flown, 0.0);
}

#[test]
fn a_robot_that_falls_to_the_ground_stops_the_flight() {
    // An IMU at 2 Hz: the robots fly on half-second-old readings and fall.
    let (outcome, end, _) = fly(&scenario("circle", &[("rates.imu", "2")]));
    assert!(
        matches!(reason(&outcome), AbortReason::RobotHitGround { .. }),
        "{outcome}"
    );
    assert!(end < 3.0);
}

#[test]
fn a_filter_that_leaves_its_domain_stops_the_flight_with_its_robot_and_name() {
    // Gusts of 3 m/s with the filters fed by their sensors but not flown on (truth mode), and
    // cable EKFs that do not recover from their gates (a filter that has lost its cable refuses
    // every detection from then on): the flight goes on long enough for a filter to leave its
    // domain (a cable EKF's rate or a payload ESKF's attitude uncertainty past its bound; which
    // one goes first depends on the filters' models, not on what this test checks); the step
    // that would take it there is undone and the flight stops naming the filter.
    let (outcome, end, _) = fly(&scenario(
        "circle",
        &[
            ("state", "truth"),
            ("wind.gust_std", "3"),
            ("estimation.cable.recover", "false"),
        ],
    ));
    let name = match reason(&outcome) {
        AbortReason::Diverged { filter, .. } => {
            assert!(
                *filter == "payload ESKF" || *filter == "cable EKF",
                "{filter}"
            );
            *filter
        }
        other => panic!("{other:?}"),
    };
    assert!(end > 1.0, "{end}");
    let text = outcome.to_string();
    assert!(
        text.contains(&format!("{name} diverged")) && text.contains("undone"),
        "{text}"
    );
}

#[test]
fn without_a_ground_there_is_nothing_to_hit_or_land_on() {
    let (outcome, _, flown) = fly(&scenario("circle", &[("physics.ground", "false")]));
    assert_eq!(outcome, Outcome::Completed);
    assert_eq!(flown, 1.0);
}

#[test]
fn a_plan_beyond_the_rotors_is_refused_before_it_flies() {
    // The paper's team at 77 % of its thrust at hover; 0.5 kg on three robots asks 96.8 % at
    // the trajectory's peak (accepted, with warnings), 0.53 kg 99.1 % (refused at 97 %); a
    // circle of 5 m asks more than the whole thrust in the 2 s transfer to its start.
    let paper = scenario("circle", &[]);
    assert!(paper.warnings.is_empty());
    let heavy = scenario("circle", &[("payload.mass", "0.5")]);
    assert_eq!(heavy.warnings.len(), 3);
    assert!(
        heavy.warnings[0].contains("96.8 %"),
        "{}",
        heavy.warnings[0]
    );
    let refuse = |sets: &[(&str, &str)], words: &[&str]| {
        let mut d = ScenarioDocument::load("circle").unwrap();
        for (k, v) in sets {
            d = d.with_override_str(k, v).unwrap();
        }
        let e = d.scenario().unwrap_err().to_string();
        for w in words {
            assert!(e.contains(w), "{e}");
        }
    };
    refuse(
        &[("payload.mass", "0.53")],
        &[
            "team.robots[0]",
            "99.1 %",
            "safety.max_thrust_fraction = 97 %",
        ],
    );
    refuse(
        &[("trajectory.height", "0.001")],
        &["0.0010 m above the ground", "phase transfer"],
    );
    refuse(
        &[("trajectory.radius", "5")],
        &["phase transfer", "more than its rotors give"],
    );
    // The limit is the scenario's to set: 0.51 kg asks 97.6 % of the trajectory.
    refuse(&[("payload.mass", "0.51")], &["97.6 %"]);
    scenario(
        "circle",
        &[
            ("payload.mass", "0.51"),
            ("safety.max_thrust_fraction", "0.98"),
        ],
    );
}

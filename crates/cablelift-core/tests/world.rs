//! Closed-loop flights on the true state (`state = "truth"`): the controllers alone, the
//! paper's trajectories tracked to within 2 cm and 0.02 rad.

mod common;

use cablelift_core::model::{Scenario, ScenarioDocument};
use cablelift_core::world::{Phase, World};

/// A built-in scenario flown on the true state.
fn truth(name: &str) -> Scenario {
    ScenarioDocument::builtin(name)
        .unwrap()
        .with_override_str("state", "\"truth\"")
        .unwrap()
        .scenario()
        .unwrap()
}

fn fly(name: &str) -> cablelift_core::world::FlightSummary {
    let s = truth(name);
    let mut world = World::new(&s).unwrap();
    let log = world.run().unwrap();
    let summary = log.summary();
    eprintln!("{name}: {summary:?}");
    summary
}

fn check(name: &str) {
    let s = fly(name);
    assert_eq!(s.last_phase, Phase::Done);
    for (axis, e) in ["x", "y", "z"].iter().zip(&s.rmse[..3]) {
        assert!(*e <= 0.02, "{axis} RMSE {e} m");
    }
    for (axis, e) in ["roll", "pitch", "yaw"].iter().zip(&s.rmse[3..]) {
        assert!(*e <= 0.02, "{axis} RMSE {e} rad");
    }
    assert!(s.all_taut);
    assert!(s.saturated_fraction <= 0.01);
    assert!(s.min_gear_clearance > 0.0);
}

#[test]
fn circle_flight_on_the_true_state() {
    check("circle");
}

#[test]
fn lissajous_flight_on_the_true_state() {
    check("lissajous");
}

#[test]
fn square4_flies_the_circle_on_the_true_state() {
    check("square4");
}

#[test]
fn hexagon6_flies_the_circle_on_the_true_state() {
    check("hexagon6");
}

#[test]
fn feeding_the_cable_rates_forward_is_what_makes_the_tracking() {
    // The choice the paper leaves open (EQUATIONS §3): ξ̇_des, ω̇_des from the trajectory's
    // jerk and snap, or zero. Zero leaves the cables lagging their desired directions.
    let s = truth("circle");
    let with = World::new(&s).unwrap().run().unwrap().summary();
    let without = World::new(&s)
        .unwrap()
        .without_cable_feedforward()
        .run()
        .unwrap()
        .summary();
    let planar = |r: &[f64; 6]| (r[0] * r[0] + r[1] * r[1]).sqrt();
    eprintln!(
        "circle, planar RMSE: {:.4} m with the feed-forward, {:.4} m without",
        planar(&with.rmse),
        planar(&without.rmse)
    );
    assert!(planar(&with.rmse) < 0.5 * planar(&without.rmse));
}

#[test]
fn the_null_space_option_flies_in_closed_loop() {
    // hexagon6 on the circle with the cables asked to stay within 0.07 rad of vertical. On
    // the circle every cable leans alike (the centripetal force is shared evenly), so the
    // minimum-norm forces already give the smallest largest angle and the option must leave
    // the flight as good; where the demand is uneven it pulls the cables in (unit test of
    // `distribute_within_angle`).
    let base = cablelift_core::model::ScenarioDocument::builtin("hexagon6")
        .unwrap()
        .with_override_str("state", "\"truth\"")
        .unwrap();
    let free = base.scenario().unwrap();
    let limited = base
        .with_override_str("gains.allocation.max_cable_angle", "0.07")
        .unwrap()
        .scenario()
        .unwrap();
    let a = World::new(&free).unwrap().run().unwrap().summary();
    let b = World::new(&limited).unwrap().run().unwrap().summary();
    eprintln!(
        "hexagon6: largest cable angle {:.4} rad (minimum norm) vs {:.4} rad (within 0.07)",
        a.max_cable_angle, b.max_cable_angle
    );
    assert_eq!(b.last_phase, Phase::Done);
    assert!(b.rmse[..3].iter().all(|e| *e <= 0.02));
    assert!(b.max_cable_angle <= a.max_cable_angle + 1e-3);
}

#[test]
fn the_attitude_rate_feed_forward_is_measured() {
    // Ω_k,des, Ω̇_k,des in (13): fed forward from the trajectory (the default) or zero. Either
    // tracks within the bounds; the test reports what the feed-forward changes.
    let s = truth("lissajous");
    let zero = World::new(&s)
        .unwrap()
        .without_attitude_rate_feedforward()
        .run()
        .unwrap()
        .summary();
    let fed = World::new(&s).unwrap().run().unwrap().summary();
    eprintln!(
        "lissajous RMSE x/y/z: {:.4}/{:.4}/{:.4} m with Ω_des = 0, {:.4}/{:.4}/{:.4} m with it fed forward",
        zero.rmse[0], zero.rmse[1], zero.rmse[2], fed.rmse[0], fed.rmse[1], fed.rmse[2]
    );
    for summary in [zero, fed] {
        assert_eq!(summary.last_phase, Phase::Done);
        assert!(summary.rmse[..3].iter().all(|e| *e <= 0.02));
    }
}

#[test]
fn the_payload_angular_acceleration_choice_is_measured() {
    // Ω̇_L in (16): the desired one (the default, zero for a level payload) or the one the
    // payload controller's moment implies. Both fly within the bounds; the test reports both.
    let s = truth("circle");
    let desired = World::new(&s).unwrap().run().unwrap().summary();
    let implied = World::new(&s)
        .unwrap()
        .with_implied_payload_angular_acceleration()
        .run()
        .unwrap()
        .summary();
    eprintln!(
        "circle RMSE x/y/z, roll/pitch: {:.4}/{:.4}/{:.4} m, {:.5}/{:.5} rad with the desired Ω̇_L; \
         {:.4}/{:.4}/{:.4} m, {:.5}/{:.5} rad with the implied one",
        desired.rmse[0], desired.rmse[1], desired.rmse[2], desired.rmse[3], desired.rmse[4],
        implied.rmse[0], implied.rmse[1], implied.rmse[2], implied.rmse[3], implied.rmse[4]
    );
    for summary in [desired, implied] {
        assert_eq!(summary.last_phase, Phase::Done);
        assert!(
            summary.rmse.iter().all(|e| *e <= 0.02),
            "{:?}",
            summary.rmse
        );
    }
}

#[test]
fn a_tilted_and_turned_payload_is_flown_on_the_circle() {
    // Payload attitude references: roll 0.1, pitch −0.05, yaw 0.3 rad held along the circle,
    // reached during the transfer and left during the landing, every derivative continuous.
    let s = cablelift_core::model::ScenarioDocument::builtin("circle")
        .unwrap()
        .with_override_str("state", "\"truth\"")
        .unwrap()
        .with_override_str("trajectory.attitude", "[0.1, -0.05, 0.3]")
        .unwrap()
        .scenario()
        .unwrap();
    let summary = World::new(&s).unwrap().run().unwrap().summary();
    eprintln!("tilted circle: {summary:?}");
    assert_eq!(summary.last_phase, Phase::Done);
    assert!(
        summary.rmse.iter().all(|e| *e <= 0.02),
        "{:?}",
        summary.rmse
    );
    assert!(summary.all_taut);
}

//! One physics step of the analytic plant for teams of 3 to 24 robots in taut hover.
//!
//! The budget in the name of the 3-robot case is 1 ms / 3000: the step time that simulates
//! the paper's team 3000× faster than real time at the default 1 ms step.

use std::hint::black_box;

use cablelift_core::model::{Scenario, ScenarioDocument};
use cablelift_core::sim::{AnalyticPlant, Plant};
use criterion::{criterion_group, criterion_main, Criterion};

/// The circle scenario with `n` robots whose attach points are evenly spaced on a circle:
/// of radius 0.3 m, or wider where neighbours would stand closer than 0.25 m (robots start above
/// their attach points, and the scenario refuses robots closer than twice their arm length).
fn team_of(n: usize) -> Scenario {
    let spacing = 0.25;
    let radius = f64::max(
        0.3,
        spacing / (2.0 * (std::f64::consts::PI / n as f64).sin()),
    );
    let robots: Vec<String> = (0..n)
        .map(|k| {
            let a = 2.0 * std::f64::consts::PI * k as f64 / n as f64;
            format!(
                "{{ attach_point = [{:.6}, {:.6}, 0.011], cable_length = 0.5 }}",
                radius * a.cos(),
                radius * a.sin()
            )
        })
        .collect();
    ScenarioDocument::builtin("circle")
        .unwrap()
        .with_override_str("team.robots", &format!("[{}]", robots.join(", ")))
        .unwrap()
        .with_override_str(
            "payload.contact_points",
            "[[0.1, 0.0, -0.011], [-0.05, 0.08, -0.011], [-0.05, -0.08, -0.011]]",
        )
        .unwrap()
        // (18)–(20) presume the paper's three-point numbering; a ring needs the Procrustes fit.
        .with_override_str("estimation.pose", "kabsch")
        .unwrap()
        .scenario()
        .unwrap()
}

fn step(c: &mut Criterion) {
    let mut group = c.benchmark_group("sim_step");
    for n in [3, 6, 12, 24] {
        let scenario = team_of(n);
        let hover = AnalyticPlant::hover_state(&scenario, 1.0);
        let commands: Vec<[f64; 4]> = hover.robots.iter().map(|r| r.rotor_speeds).collect();
        let mut plant = AnalyticPlant::new(&scenario).unwrap();
        plant.set_state(&hover).unwrap();
        plant.step(&commands, 1).unwrap();
        assert!(
            plant.cable_taut().iter().all(|t| *t),
            "n = {n}: every cable is taut"
        );
        let name = if n == 3 {
            "n3/budget_333ns".to_owned()
        } else {
            format!("n{n}")
        };
        group.bench_function(name, |b| {
            b.iter(|| plant.step(black_box(&commands), 1).unwrap());
        });
        assert!(
            plant.cable_taut().iter().all(|t| *t),
            "n = {n}: every cable stays taut"
        );
    }
    group.finish();
}

criterion_group!(benches, step);
criterion_main!(benches);

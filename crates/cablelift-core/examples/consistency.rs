//! Filter consistency over Monte-Carlo runs: the NEES of every robot's cable EKF and of
//! robot 1's payload ESKF, averaged over seeds at each control step of the trajectory phase,
//! against the two-sided 95 % χ² band of that average.
//! `cargo run --release --example consistency -- circle 20 [key=value …]`.

use cablelift_core::estimation::chi_square_quantile;
use cablelift_core::model::ScenarioDocument;
use cablelift_core::world::World;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let name = args.next().unwrap_or_else(|| "circle".into());
    let runs: usize = args.next().map_or(Ok(20), |s| s.parse())?;
    let mut document = ScenarioDocument::load(&name)?;
    for set in args {
        let (key, value) = set.split_once('=').ok_or("overrides are key=value")?;
        document = document.with_override_str(key, value)?;
    }
    let mut cable: Vec<Vec<f64>> = Vec::new();
    let mut payload: Vec<f64> = Vec::new();
    let mut robots = 0;
    for seed in 0..runs {
        let scenario = document
            .with_override_str("seed", &seed.to_string())?
            .scenario()?;
        let log = World::new(&scenario)?.run()?;
        let window = log.window();
        robots = scenario.team.len();
        if cable.is_empty() {
            cable = vec![vec![0.0; window.len()]; robots];
            payload = vec![0.0; window.len()];
        }
        let n = window.len().min(payload.len());
        for (j, &i) in window.iter().take(n).enumerate() {
            for (k, series) in cable.iter_mut().enumerate() {
                series[j] += log.cable_nees[i][k] / runs as f64;
            }
            payload[j] += log.payload_nees[i].unwrap_or(f64::NAN) / runs as f64;
        }
    }
    let report = |what: &str, dof: usize, series: &[f64]| {
        let low = chi_square_quantile(dof * runs, 0.025) / runs as f64;
        let high = chi_square_quantile(dof * runs, 0.975) / runs as f64;
        let mean = series.iter().sum::<f64>() / series.len() as f64;
        let inside = series.iter().filter(|v| (low..=high).contains(*v)).count() as f64
            / series.len() as f64;
        println!(
            "{what}: average NEES {mean:.3} ({dof} dof; 95 % band of a {runs}-run average \
             [{low:.3}, {high:.3}]); {:.1} % of steps inside",
            100.0 * inside
        );
        mean
    };
    println!(
        "{name}, {runs} seeds, {} steps of the trajectory phase",
        payload.len()
    );
    for (k, series) in cable.iter().enumerate().take(robots) {
        report(&format!("cable EKF of robot {}", k + 1), 4, series);
    }
    report("payload ESKF of robot 1", 12, &payload);
    Ok(())
}

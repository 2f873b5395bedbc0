//! Traces the cable EKFs' process noise through one flight:
//! `cargo run --release --example adapt_trace -- SCENARIO [key=value …]`.

use cablelift_core::model::ScenarioDocument;
use cablelift_core::world::{FlightLog, World};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let name = args.next().unwrap_or_else(|| "circle".into());
    let mut document = ScenarioDocument::load(&name)?;
    for set in args {
        let (key, value) = set.split_once('=').ok_or("overrides are key=value")?;
        document = document.with_override_str(key, value)?;
    }
    let scenario = document.scenario()?;
    let mut world = World::new(&scenario)?;
    let mut log = FlightLog::default();
    let mut t = 0.0;
    let mut last = (0.0, 0.0, 0usize);
    while !world.done() {
        t += 0.5;
        world.run_until(t, &mut log)?;
        let i = log.time.len() - 1;
        let a = &world.agents()[0];
        let (q, qg) = a.cable_filter().process_noise();
        let p = a.cable_filter().covariance();
        let c = a.detection_counts();
        let (mp, ma, n) = a.cable_filter().innovation_statistics();
        let (sp, sa) = (mp * n as f64, ma * n as f64);
        let k = (n - last.2).max(1) as f64;
        let (nis_p, nis_a) = ((sp - last.0) / k, (sa - last.1) / k);
        last = (sp, sa, n);
        println!(
            "t {t:5.1} {:?} q {q:.4} q_gain {qg:.4} σ_ξ {:.4} σ_rate {:.4} NEES {:.2} NIS/dof pos {nis_p:.2} all {nis_a:.2} payload {:.2} applied {} gated {}",
            a.phase(),
            (p[(0, 0)] + p[(1, 1)] + p[(2, 2)]).sqrt(),
            (p[(3, 3)] + p[(4, 4)] + p[(5, 5)]).sqrt(),
            log.cable_nees[i][0],
            log.payload_nees[i].unwrap_or(f64::NAN),
            c.applied,
            c.gated
        );
    }
    Ok(())
}

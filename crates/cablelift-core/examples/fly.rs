//! Flies a scenario and prints the paper's statistics:
//! `cargo run --release --example fly -- circle [key=value …]`.

use cablelift_core::model::ScenarioDocument;
use cablelift_core::world::World;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let name = args.next().unwrap_or_else(|| "circle".into());
    let mut document = ScenarioDocument::load(&name)?;
    for set in args {
        let (key, value) = set.split_once('=').ok_or("overrides are key=value")?;
        document = document.with_override_str(key, value)?;
    }
    let scenario = document.scenario()?;
    let start = std::time::Instant::now();
    let log = World::new(&scenario)?.run()?;
    let wall = start.elapsed().as_secs_f64();
    let m = log.metrics();
    let s = log.summary();
    println!(
        "{name}: {:.1} s simulated in {wall:.2} s, last phase {:?}, window {:.2}–{:.2} s",
        log.time.last().copied().unwrap_or(0.0),
        s.last_phase,
        m.window.0,
        m.window.1
    );
    let axes = ["x", "y", "z", "roll", "pitch", "yaw"];
    let vel = ["vx", "vy", "vz", "wx", "wy", "wz"];
    for (title, stats, names) in [
        ("tracking", &m.tracking, &axes),
        ("pose estimation", &m.pose_estimation, &axes),
        ("velocity estimation", &m.velocity_estimation, &vel),
    ] {
        print!("{title:>20}:");
        for (a, st) in names.iter().zip(stats.iter()) {
            print!("  {a} {:.4}/{:.4}", st.mean, st.rmse);
        }
        println!();
    }
    for (k, c) in m.cable.iter().enumerate() {
        println!(
            "  cable {}: angle {:.4}/{:.4} rad, rate {:.4}/{:.4} 1/s, NEES {:.2}",
            k + 1,
            c.angle.mean,
            c.angle.std,
            c.rate.mean,
            c.rate.std,
            c.nees
        );
    }
    println!("  payload NEES {:.2}", m.payload_nees);
    Ok(())
}

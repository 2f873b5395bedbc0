//! The NEES of robot 1's payload ESKF by block (x, Θ, v, Ω; 3 dof each) over the `Fly` phase,
//! averaged over seeds: which part of the payload filter a mismatch is in; and the position
//! block's along-track, cross-track and vertical parts (1 dof each), for telling a timing
//! error (along the velocity) from the others.
//! `cargo run --release --example payload_parts -- SCENARIO [seeds] [key=value …]`

use cablelift_core::estimation::PayloadState;
use cablelift_core::model::ScenarioDocument;
use cablelift_core::sim::Plant;
use cablelift_core::world::{FlightLog, Phase, World};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let name = args.next().unwrap_or_else(|| "circle".into());
    let seeds: usize = args.next().map_or(Ok(4), |s| s.parse())?;
    let mut document = ScenarioDocument::load(&name)?;
    for set in args {
        let (key, value) = set.split_once('=').ok_or("overrides are key=value")?;
        document = document.with_override_str(key, value)?;
    }
    let mut sums = [0.0; 5];
    let mut axes = [0.0; 3];
    let mut count = 0.0;
    for seed in 0..seeds {
        let scenario = document
            .with_override_str("seed", &seed.to_string())?
            .scenario()?;
        let dt = 1.0 / scenario.rates.control;
        let mut world = World::new(&scenario)?;
        let mut log = FlightLog::default();
        let mut t = 0.0;
        while !world.done() {
            t += dt;
            world.run_until(t, &mut log)?;
            let a = &world.agents()[0];
            if a.phase() != Phase::Fly {
                continue;
            }
            let b = &world.plant().state().payload;
            let truth = PayloadState {
                position: b.position,
                attitude: b.orientation,
                velocity: b.velocity,
                angular_velocity: b.angular_velocity,
            };
            if let (Some(f), true) = (
                a.payload_filter(),
                std::env::var("TRACE").is_ok() && seed == 0 && (t / 0.5).fract() < dt / 0.5 * 0.99,
            ) {
                let e = b.position - f.state().position;
                let p = f.covariance();
                println!(
                    "t {t:.1} err x {:+.4} {:+.4} {:+.4} σ {:.4} {:.4} {:.4} bias {:+.4} {:+.4} {:+.4} σ_b {:.4} {:.4} {:.4} parts {:?}",
                    e.x, e.y, e.z, p[(0, 0)].sqrt(), p[(1, 1)].sqrt(), p[(2, 2)].sqrt(),
                    f.measurement_bias()[0], f.measurement_bias()[1], f.measurement_bias()[2],
                    p[(12, 12)].sqrt(), p[(13, 13)].sqrt(), p[(14, 14)].sqrt(),
                    f.nees_parts(&truth).map(|v| (v * 100.0).round() / 100.0)
                );
            }
            if let Some(f) = a.payload_filter() {
                let parts = f.nees_parts(&truth);
                for (s, p) in sums.iter_mut().zip(parts) {
                    *s += p;
                }
                sums[4] += f.nees(&truth);
                let e = b.position - f.state().position;
                let pxx = f.covariance().fixed_view::<3, 3>(0, 0).into_owned();
                let along = b
                    .velocity
                    .try_normalize(1e-6)
                    .unwrap_or(nalgebra::Vector3::x());
                let up = nalgebra::Vector3::z();
                let side = up.cross(&along).normalize();
                for (k, d) in [along, side, up].iter().enumerate() {
                    axes[k] += e.dot(d).powi(2) / (d.transpose() * pxx * d)[(0, 0)];
                }
                count += 1.0;
            }
        }
    }
    println!(
        "{name}: payload ESKF NEES x {:.2} Θ {:.2} v {:.2} Ω {:.2} (3 dof each), all {:.2} (12)",
        sums[0] / count,
        sums[1] / count,
        sums[2] / count,
        sums[3] / count,
        sums[4] / count
    );
    println!(
        "x block per axis (1 dof each): along-track {:.2} cross-track {:.2} vertical {:.2}",
        axes[0] / count,
        axes[1] / count,
        axes[2] / count
    );
    Ok(())
}

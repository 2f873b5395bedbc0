//! One flight's summary and its tracking error over time (a development aid).
//! `cargo run --release --example one -- SCENARIO [on|off] [key=value …]` (on|off: the attitude-rate feed-forward)
use cablelift_core::model::ScenarioDocument;
use cablelift_core::world::World;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let name = args.next().unwrap_or_else(|| "circle".into());
    let ff = args.next().is_none_or(|a| a != "off");
    let mut document = ScenarioDocument::load(&name)?;
    for set in args {
        let (key, value) = set.split_once('=').ok_or("overrides are key=value")?;
        document = document.with_override_str(key, value)?;
    }
    let scenario = document.scenario()?;
    let mut world = World::new(&scenario)?;
    if !ff {
        world = world.without_attitude_rate_feedforward();
    }
    let log = world.run()?;
    let s = log.summary();
    println!(
        "rmse {:?} saturated {:.3} max cable angle {:.3}",
        s.rmse, s.saturated_fraction, s.max_cable_angle
    );
    for &i in log.window().iter().step_by(50) {
        let e = log.payload_position[i] - log.payload_position_des[i];
        let est = log.est_payload[i]
            .map(|p| p.position - log.payload_position[i])
            .unwrap_or_default();
        println!(
            "t {:.2} err {:+.3} {:+.3} {:+.3} est-err {:+.3} {:+.3} sat {}",
            log.time[i], e.x, e.y, e.z, est.x, est.y, log.rotor_at_limit[i]
        );
    }
    Ok(())
}

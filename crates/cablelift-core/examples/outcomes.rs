use cablelift_core::model::ScenarioDocument;
use cablelift_core::world::World;
fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let name = &args[0];
    for seed in 0..args.get(1).map_or(5, |s| s.parse().unwrap()) {
        let mut d = ScenarioDocument::load(name)?.with_override_str("seed", &seed.to_string())?;
        for set in &args[2..] {
            let (k, v) = set.split_once('=').unwrap();
            d = d.with_override_str(k, v)?;
        }
        let s = match d.scenario() {
            Ok(s) => s,
            Err(e) => {
                println!("{e}");
                return Ok(());
            }
        };
        let mut w = World::new(&s)?;
        let log = w.run()?;
        println!(
            "seed {seed}: {} flown {:.2} min dist {:.3}",
            log.outcome.as_ref().unwrap(),
            w.trajectory_flown(),
            log.summary().min_robot_distance
        );
    }
    Ok(())
}

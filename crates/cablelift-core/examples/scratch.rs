use cablelift_core::model::ScenarioDocument;
use cablelift_core::world::World;
fn main() {
    let mut d = ScenarioDocument::load("circle").unwrap();
    for set in std::env::args().skip(1) {
        let (k, v) = set.split_once('=').unwrap();
        d = d.with_override_str(k, v).unwrap();
    }
    let s = d.scenario().unwrap();
    let mut w = World::new(&s).unwrap();
    let log = w.run().unwrap();
    for a in w.agents() {
        println!(
            "{:?} {:?} start {:?}",
            a.detection_counts(),
            a.estimates().offset,
            s.team.robots[a.id()].attach_point
        );
    }
    let mut last = None;
    for i in 0..log.time.len() {
        if log.phase[i] != last || i % 125 == 0 {
            last = log.phase[i];
            let e = log.est_payload[i].map(|p| p.position);
            let ea = log.est_payload[i].map(|p| {
                let (r, pi, y) = p.attitude.euler_angles();
                [r, pi, y]
            });
            let (r, pi, y) = log.payload_attitude[i].euler_angles();
            println!(
                "   rpy {:.3?} est {:.3?} pnees {:.1?}",
                [r, pi, y],
                ea,
                log.payload_nees[i]
            );
            println!(
                "{:.3} {:?} xL {:.3?} est {:.3?} xi {:.3?} est {:.3?} nees {:.1?} T {:.2?}",
                log.time[i],
                log.phase[i],
                log.payload_position[i].as_slice(),
                e.map(|e| [e.x, e.y, e.z]),
                log.cable_direction[i][0].as_slice(),
                log.est_cable_direction[i][0].as_slice(),
                log.cable_nees[i],
                log.cable_tension[i]
            );
        }
    }
}

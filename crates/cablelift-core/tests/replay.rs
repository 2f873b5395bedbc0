//! A robot's recorded inputs, fed to a new agent built from the same configuration, give the
//! flight's commands to the bit: the on-board stack sees nothing but its inputs.

use cablelift_core::agent::{Agent, AgentOptions, Input};
use cablelift_core::model::{Scenario, ScenarioDocument};
use cablelift_core::world::{FlightLog, Phase, World};

fn scenario(name: &str, overrides: &[(&str, &str)]) -> Scenario {
    let mut doc = ScenarioDocument::builtin(name).unwrap();
    for (key, value) in overrides {
        doc = doc.with_override_str(key, value).unwrap();
    }
    doc.scenario().unwrap()
}

/// Flies `s` with its inputs recorded and replays every robot's; returns the commands compared.
fn fly_and_replay(s: &Scenario) -> usize {
    let mut world = World::new(s).unwrap();
    world.record_inputs().unwrap();
    let log = world.run().unwrap();
    assert_eq!(log.summary().last_phase, Phase::Done, "{:?}", log.outcome);
    let mut compared = 0;
    for k in 0..s.team.len() {
        let recording = world.recording(k).unwrap();
        let kinds = |f: fn(&Input) -> bool| recording.inputs.iter().filter(|i| f(i)).count();
        assert!(kinds(|i| matches!(i, Input::Imu(_))) > 1000);
        assert!(kinds(|i| matches!(i, Input::Detection(_))) > 100);
        assert!(kinds(|i| matches!(i, Input::Message(_))) > 1000);
        assert_eq!(
            kinds(|i| matches!(i, Input::Control(_))),
            recording.commands.len()
        );
        let mut agent = Agent::new(&s.agent_config(k).unwrap(), AgentOptions::default()).unwrap();
        let mut commands = recording.commands.iter();
        for input in &recording.inputs {
            if let Some(command) = agent.apply(input).unwrap() {
                let flown = commands.next().unwrap();
                // Bit for bit: `==` on the floats' bits, not within a tolerance.
                let bits = |w: &[f64; 4]| w.map(f64::to_bits);
                assert_eq!(bits(&command.rotor_speeds), bits(flown), "robot {k}");
                compared += 1;
            }
        }
        assert!(commands.next().is_none());
    }
    compared
}

#[test]
fn every_robot_replays_its_flight_bit_for_bit() {
    // Half a period of the paper's circle: take-off, calibration, lift, transfer, the
    // trajectory and the landing, with message loss and latency on the links.
    let s = scenario(
        "circle",
        &[("trajectory.periods", "0.5"), ("network.loss", "0.2")],
    );
    let compared = fly_and_replay(&s);
    assert!(compared > 3 * 2000, "{compared}");
}

#[test]
fn a_recording_starts_with_the_flight_and_needs_estimates() {
    let s = scenario("circle", &[]);
    let mut world = World::new(&s).unwrap();
    world.run_until(0.1, &mut FlightLog::default()).unwrap();
    assert!(world.record_inputs().is_err());
    assert!(world.recording(0).is_none());
    let truth = scenario("circle", &[("state", "\"truth\"")]);
    assert!(World::new(&truth).unwrap().record_inputs().is_err());
}

//! The faults of a flight as the world carries them out: which are on at each loop tick, what
//! each does to the cameras, the network, the VIOs and the plant, and which robots are lost.
//! The robots are told nothing; a fault is what their sensors show of it.

use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

use crate::agent::Noticed;
use crate::model::faults::{FalsePattern, Fault, FaultEffect, FaultKind};

/// Mixed into the seed for the faults' draws at run time ("faultrun" in ASCII): false
/// detections and the drift bursts' directions.
const STREAM: u64 = 0x6661_756c_7472_756e;

/// A fault's one-off effects, done once at its start (the windows' effects are the state's).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Event {
    VioJump { robot: usize, offset: Vector3<f64> },
    VioReset { robot: usize },
    RobotLost { robot: usize },
    PayloadMass { factor: f64 },
}

/// What is on at one instant, per robot and for the world.
#[derive(Debug, Clone)]
pub(crate) struct FaultState {
    faults: Vec<Fault>,
    /// When each fault started, s on the plant's clock (`None`: not yet).
    started: Vec<Option<f64>>,
    rng: Xoshiro256PlusPlus,
    /// Each drift fault's horizontal direction, drawn at the start.
    drift_directions: Vec<Vector3<f64>>,
    /// Per robot: no detection, a false detection's rate and pattern, extra latency (s), the
    /// VIO's drift velocity (m/s), each rotor's share of its thrust, lost.
    pub blind: Vec<bool>,
    pub false_detections: Vec<Option<(f64, FalsePattern)>>,
    pub latency: Vec<f64>,
    pub vio_drift: Vec<Vector3<f64>>,
    pub rotor_factor: Vec<[f64; 4]>,
    pub lost: Vec<bool>,
    /// Loss probability of each link, from → to (row-major, n × n).
    pub link_loss: Vec<f64>,
    /// The gusts' velocity now, m/s in I.
    pub gust: Vector3<f64>,
}

impl FaultState {
    /// `faults` for a team of `n` robots, with the seed's run-time draws.
    pub fn new(faults: &[Fault], n: usize, seed: u64) -> Self {
        Self {
            faults: faults.to_vec(),
            started: vec![None; faults.len()],
            rng: Xoshiro256PlusPlus::seed_from_u64(seed ^ STREAM),
            drift_directions: vec![Vector3::zeros(); faults.len()],
            blind: vec![false; n],
            false_detections: vec![None; n],
            latency: vec![0.0; n],
            vio_drift: vec![Vector3::zeros(); n],
            rotor_factor: vec![[1.0; 4]; n],
            lost: vec![false; n],
            link_loss: vec![0.0; n * n],
            gust: Vector3::zeros(),
        }
    }

    /// The faults, in the scenario's order, each with when it started (s, the plant's clock;
    /// `None`: not yet).
    pub fn faults(&self) -> impl Iterator<Item = (&Fault, Option<f64>)> {
        self.faults.iter().zip(self.started.iter().copied())
    }

    /// The faults' state at `now` (s, the plant's clock), `tau` s after the trajectory
    /// started (`None`: not yet started), and the one-off events of the faults that start now,
    /// in the order of the list.
    pub fn update(&mut self, now: f64, tau: Option<f64>, events: &mut Vec<Event>) {
        let n = self.blind.len();
        self.blind.fill(false);
        self.false_detections.fill(None);
        self.latency.fill(0.0);
        self.vio_drift.fill(Vector3::zeros());
        self.link_loss.fill(0.0);
        self.gust = Vector3::zeros();
        for f in &mut self.rotor_factor {
            *f = [1.0; 4];
        }
        let Some(tau) = tau else {
            return;
        };
        for (i, fault) in self.faults.iter().enumerate() {
            let on = fault.on(tau);
            let starts = on && self.started[i].is_none();
            if starts {
                self.started[i] = Some(now);
                if let FaultEffect::VioDrift { .. } = fault.effect {
                    let angle = std::f64::consts::TAU * self.rng.random::<f64>();
                    self.drift_directions[i] = Vector3::new(angle.cos(), angle.sin(), 0.0);
                }
                match fault.effect {
                    FaultEffect::VioJump { offset } => {
                        for &robot in &fault.robots {
                            events.push(Event::VioJump {
                                robot,
                                offset: Vector3::from(offset),
                            });
                        }
                    }
                    FaultEffect::VioReset => {
                        for &robot in &fault.robots {
                            events.push(Event::VioReset { robot });
                        }
                    }
                    FaultEffect::RobotLost => {
                        for &robot in &fault.robots {
                            events.push(Event::RobotLost { robot });
                        }
                    }
                    FaultEffect::PayloadMass { factor } => {
                        events.push(Event::PayloadMass { factor });
                    }
                    _ => {}
                }
            }
            if !on {
                continue;
            }
            for &k in &fault.robots {
                match fault.effect {
                    FaultEffect::CameraBlind => self.blind[k] = true,
                    FaultEffect::FalseDetections { rate, pattern } => {
                        let rate = self.false_detections[k].map_or(rate, |(r, _)| r.max(rate));
                        self.false_detections[k] = Some((rate, pattern));
                    }
                    FaultEffect::DetectionLatency { latency } => self.latency[k] += latency,
                    FaultEffect::VioDrift { drift } => {
                        self.vio_drift[k] += self.drift_directions[i] * drift;
                    }
                    FaultEffect::Rotor { rotor, factor } => {
                        let share = &mut self.rotor_factor[k][rotor];
                        *share = share.min(factor);
                    }
                    FaultEffect::Link { loss } => {
                        for j in 0..n {
                            let peer = if fault.peers.is_empty() {
                                j != k
                            } else {
                                fault.peers.contains(&j)
                            };
                            if peer {
                                for (a, b) in [(k, j), (j, k)] {
                                    let l = &mut self.link_loss[a * n + b];
                                    *l = l.max(loss);
                                }
                            }
                        }
                    }
                    _ => {}
                }
            }
            if let FaultEffect::Gust { speed, direction } = fault.effect {
                let duration = fault.duration.unwrap_or(f64::INFINITY);
                let phase = (tau - fault.start) / duration;
                let profile = 0.5 * (1.0 - (std::f64::consts::TAU * phase).cos());
                self.gust += Vector3::from(direction) * (speed * profile);
            }
        }
        // A lost robot's rotors stay stopped.
        for (k, lost) in self.lost.iter().enumerate() {
            if *lost {
                self.rotor_factor[k] = [0.0; 4];
            }
        }
    }

    /// A uniform draw in [0, 1) from the faults' run-time stream.
    pub fn uniform(&mut self) -> f64 {
        self.rng.random::<f64>()
    }
}

/// What a robot on board can notice of a fault, and how.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Detector {
    /// The robot itself finds its tag gone ([`crate::agent::Noticed::TagLost`]).
    OwnTag,
    /// The other robots find the robot's messages gone
    /// ([`crate::agent::Noticed::PeerSilent`]); for a link, either end.
    PeerSilence,
    /// The robot itself finds a rotor giving less thrust than its speed says
    /// ([`crate::agent::Noticed::RotorWeak`]).
    OwnRotors,
    /// No on-board detector looks for this kind: the team rides it out on its loops alone.
    None,
}

impl Detector {
    /// The detector of faults of `kind`.
    #[must_use]
    pub fn of(kind: FaultKind) -> Self {
        match kind {
            FaultKind::CameraBlind => Self::OwnTag,
            FaultKind::RobotLost | FaultKind::Link => Self::PeerSilence,
            FaultKind::Rotor => Self::OwnRotors,
            _ => Self::None,
        }
    }

    /// `"own_tag"`, `"peer_silence"`, `"own_rotors"` or `"none"`.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::OwnTag => "own_tag",
            Self::PeerSilence => "peer_silence",
            Self::OwnRotors => "own_rotors",
            Self::None => "none",
        }
    }
}

/// One fault of a flight and what the team noticed of it.
#[derive(Debug, Clone, PartialEq)]
pub struct FaultReport {
    pub kind: FaultKind,
    /// The robots it hits, from 0 (empty for the world's faults).
    pub robots: Vec<usize>,
    /// When it started, s on the plant's clock (`None`: the flight ended before).
    pub started: Option<f64>,
    /// How it can be noticed on board.
    pub detector: Detector,
    /// When a robot first noticed it, s on the plant's clock, and which robot (`None`: nobody
    /// did, or the kind has no detector).
    pub detected: Option<(f64, usize)>,
}

impl FaultReport {
    /// The time from the fault's start to its first notice, s.
    #[must_use]
    pub fn time_to_detect(&self) -> Option<f64> {
        Some(self.detected?.0 - self.started?)
    }
}

/// What a robot noticed that no fault of the list explains, s on the plant's clock: a false
/// alarm (a peer taken as silent on a lossy network that has no fault, say).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FalseAlarm {
    pub time: f64,
    pub robot: usize,
    pub noticed: Noticed,
}

/// How long after a fault's end a notice may still be its own, s: a silence is noticed two
/// message timeouts after it begins (0.2 s at the default 0.1 s), a tag's loss a few frames
/// after; a second covers both with room to spare.
pub(crate) const NOTICE_GRACE: f64 = 1.0;

/// Whether a notice at `t` (s, the plant's clock) falls in the window of `fault`, which started
/// at `started`: from its start to [`NOTICE_GRACE`] after its end.
pub(crate) fn in_window(fault: &Fault, started: f64, t: f64) -> bool {
    t >= started
        && fault
            .duration
            .is_none_or(|d| t <= started + d + NOTICE_GRACE)
}

/// Whether `noticed`, by robot `by`, is a notice of `fault` (robots from 0).
pub(crate) fn explains(fault: &Fault, by: usize, noticed: Noticed) -> bool {
    let hit = |k: usize| fault.robots.contains(&k);
    let peer = |k: usize| fault.peers.is_empty() || fault.peers.contains(&k);
    match (fault.effect, noticed) {
        (FaultEffect::CameraBlind, Noticed::TagLost) => hit(by),
        (FaultEffect::RobotLost, Noticed::PeerSilent(j)) => hit(j) && !hit(by),
        (FaultEffect::Rotor { rotor, .. }, Noticed::RotorWeak(i)) => hit(by) && i == rotor,
        // A link is silent from both ends.
        (FaultEffect::Link { .. }, Noticed::PeerSilent(j)) => {
            by != j && ((hit(j) && peer(by)) || (hit(by) && peer(j)))
        }
        _ => false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fault(effect: FaultEffect, robots: &[usize], peers: &[usize]) -> Fault {
        Fault {
            effect,
            robots: robots.to_vec(),
            peers: peers.to_vec(),
            start: 1.0,
            duration: None,
        }
    }

    #[test]
    fn a_notice_is_a_faults_only_when_the_fault_can_cause_it() {
        let link = fault(FaultEffect::Link { loss: 1.0 }, &[2], &[]);
        // Either end of a link finds the other silent; a third robot's silence is not it.
        assert!(explains(&link, 0, Noticed::PeerSilent(2)));
        assert!(explains(&link, 2, Noticed::PeerSilent(1)));
        assert!(!explains(&link, 0, Noticed::PeerSilent(1)));
        assert!(!explains(&link, 2, Noticed::TagLost));
        // A link fault on two robots cuts the link between them too.
        let pair = fault(FaultEffect::Link { loss: 1.0 }, &[0, 1], &[]);
        assert!(explains(&pair, 0, Noticed::PeerSilent(1)));
        assert!(explains(&pair, 2, Noticed::PeerSilent(0)));
        // A link to robot 0 only: robot 1 hears robot 2 on.
        let one = fault(FaultEffect::Link { loss: 1.0 }, &[2], &[0]);
        assert!(explains(&one, 0, Noticed::PeerSilent(2)));
        assert!(!explains(&one, 1, Noticed::PeerSilent(2)));
        assert!(!explains(&one, 2, Noticed::PeerSilent(1)));
        // A lost robot is noticed by the others, never by itself.
        let lost = fault(FaultEffect::RobotLost, &[3], &[]);
        assert!(explains(&lost, 1, Noticed::PeerSilent(3)));
        assert!(!explains(&lost, 3, Noticed::PeerSilent(1)));
        // A blind camera is noticed by its own robot.
        let blind = fault(FaultEffect::CameraBlind, &[1], &[]);
        assert!(explains(&blind, 1, Noticed::TagLost));
        assert!(!explains(&blind, 0, Noticed::TagLost));
        assert!(!explains(&blind, 0, Noticed::PeerSilent(1)));
        // A weak rotor is noticed by its own robot, that rotor.
        let rotor = fault(
            FaultEffect::Rotor {
                rotor: 0,
                factor: 0.5,
            },
            &[1],
            &[],
        );
        assert_eq!(Detector::of(rotor.effect.kind()), Detector::OwnRotors);
        assert!(explains(&rotor, 1, Noticed::RotorWeak(0)));
        assert!(!explains(&rotor, 1, Noticed::RotorWeak(2)));
        assert!(!explains(&rotor, 0, Noticed::RotorWeak(0)));
        assert!(!explains(&rotor, 1, Noticed::TagLost));
    }
}

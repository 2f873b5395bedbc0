//! The faults of a flight as the world carries them out: which are on at each loop tick, what
//! each does to the cameras, the network, the VIOs and the plant, and which robots are lost.
//! The robots are told nothing; a fault is what their sensors show of it.

use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

use crate::model::faults::{FalsePattern, Fault, FaultEffect};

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
    started: Vec<bool>,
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
            started: vec![false; faults.len()],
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

    /// The faults' state `tau` s after the trajectory started (`None`: not yet started), and
    /// the one-off events of the faults that start now, in the order of the list.
    pub fn update(&mut self, tau: Option<f64>, events: &mut Vec<Event>) {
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
            let starts = on && !self.started[i];
            if starts {
                self.started[i] = true;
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

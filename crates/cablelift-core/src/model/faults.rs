//! `[[faults]]`: what goes wrong in a flight, as scenario data. Each fault has a kind, the
//! robots it hits (indices from 0, as in `team.robots[k]`; messages number robots from 1) and a
//! time window counted from the start of the trajectory (the `fly` phase): `start` s after it,
//! for `duration` s (or to the end of the flight where the kind allows it). `start` is a
//! number, or `[earliest, latest]` for a time drawn per seed, uniformly, from a stream of its
//! own (so that a fault's draw moves no sensor's, gust's or imperfection's).
//!
//! The robots are told nothing of a fault: what they know of it is what their sensors show.

use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};

/// Mixed into the seed for the faults' stream ("faultsss" in ASCII).
const STREAM: u64 = 0x6661_756c_7473_7373;

/// What a fault does.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FaultKind {
    /// The robots' cameras see nothing (no detection) for the window.
    CameraBlind,
    /// Each camera frame of the robots, with probability `rate`, the detector reports a false
    /// detection instead of the tag (`pattern`: where it lies).
    FalseDetections,
    /// The robots' detections take `latency` s longer to reach them (stamped with their
    /// exposure, as every detection is).
    DetectionLatency,
    /// Messages from the robots to `peers` (every other robot when empty), and back, are lost
    /// with probability `loss` (1: the link is down).
    Link,
    /// The robots' VIO positions jump by `offset` (m, in each VIO's frame) at `start`.
    VioJump,
    /// The robots' VIO positions drift at `drift` m/s, along a horizontal direction drawn per
    /// seed, for the window (a scene the VIO tracks badly).
    VioDrift,
    /// The robots' VIO restarts at `start`: its frame's origin is where the robot is then, its
    /// heading error back to zero.
    VioReset,
    /// Rotor `rotor` (0–3) of each robot gives `factor` of its thrust and drag moment for the
    /// window (0: the rotor is lost).
    Rotor,
    /// The robots are lost at `start`: their rotors stop and their cables come free of the
    /// payload (a release, or a cable cut), and they fall.
    RobotLost,
    /// A gust of `speed` m/s along `direction`, a `1 − cos` profile over `duration` s (zero
    /// at both ends, `speed` in the middle), added to the wind.
    Gust,
    /// The payload's mass (and its inertia with it) is multiplied by `factor` at `start`: a
    /// pick-up (> 1) or a spill (< 1).
    PayloadMass,
}

impl FaultKind {
    /// The kind's name in a scenario file.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::CameraBlind => "camera_blind",
            Self::FalseDetections => "false_detections",
            Self::DetectionLatency => "detection_latency",
            Self::Link => "link",
            Self::VioJump => "vio_jump",
            Self::VioDrift => "vio_drift",
            Self::VioReset => "vio_reset",
            Self::Rotor => "rotor",
            Self::RobotLost => "robot_lost",
            Self::Gust => "gust",
            Self::PayloadMass => "payload_mass",
        }
    }

    /// Whether the kind hits chosen robots (`robots` required) or the whole world.
    fn hits_robots(self) -> bool {
        !matches!(self, Self::Gust | Self::PayloadMass)
    }

    /// Whether the kind lasts for a window (`duration`) or happens at an instant.
    fn lasts(self) -> Option<bool> {
        match self {
            // A window, which may also run to the end of the flight.
            Self::CameraBlind
            | Self::FalseDetections
            | Self::DetectionLatency
            | Self::Link
            | Self::VioDrift
            | Self::Rotor => None,
            Self::Gust => Some(true),
            Self::VioJump | Self::VioReset | Self::RobotLost | Self::PayloadMass => Some(false),
        }
    }

    /// The kind-specific keys it takes (each required).
    fn keys(self) -> &'static [&'static str] {
        match self {
            Self::CameraBlind | Self::VioReset | Self::RobotLost => &[],
            Self::FalseDetections => &["rate", "pattern"],
            Self::DetectionLatency => &["latency"],
            Self::Link => &["loss"],
            Self::VioJump => &["offset"],
            Self::VioDrift => &["drift"],
            Self::Rotor => &["rotor", "factor"],
            Self::Gust => &["speed", "direction"],
            Self::PayloadMass => &["factor"],
        }
    }
}

/// Where a false detection lies.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FalsePattern {
    /// Anywhere in the image, with a range anywhere the range gate could let through.
    Random,
    /// A second tag, fixed in the world 0.6 m beside the payload's centre (along I's x axis),
    /// seen where the camera would see it.
    SecondTag,
    /// A reflection of the tag, 25 px beside it in the image at its range.
    Reflection,
}

/// When a fault starts, s after the trajectory starts: a time, or a range drawn per seed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum FaultStart {
    At(f64),
    Between([f64; 2]),
}

/// One `[[faults]]` entry as the scenario writes it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FaultSpec {
    pub kind: FaultKind,
    /// The robots it hits, indices from 0 (every kind but `gust` and `payload_mass`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robots: Option<Vec<usize>>,
    pub start: FaultStart,
    /// How long it lasts, s; for a window kind, absent means to the end of the flight.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub duration: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rate: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pattern: Option<FalsePattern>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub latency: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub peers: Option<Vec<usize>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub loss: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub offset: Option<[f64; 3]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub drift: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rotor: Option<usize>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub factor: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub direction: Option<[f64; 3]>,
}

/// What a fault does, with its parameters, once checked.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FaultEffect {
    CameraBlind,
    FalseDetections {
        rate: f64,
        pattern: FalsePattern,
    },
    DetectionLatency {
        latency: f64,
    },
    Link {
        loss: f64,
    },
    VioJump {
        offset: [f64; 3],
    },
    VioDrift {
        drift: f64,
    },
    VioReset,
    Rotor {
        rotor: usize,
        factor: f64,
    },
    RobotLost,
    /// `direction` is a unit vector.
    Gust {
        speed: f64,
        direction: [f64; 3],
    },
    PayloadMass {
        factor: f64,
    },
}

impl FaultEffect {
    /// The kind of fault this is.
    #[must_use]
    pub fn kind(&self) -> FaultKind {
        match self {
            Self::CameraBlind => FaultKind::CameraBlind,
            Self::FalseDetections { .. } => FaultKind::FalseDetections,
            Self::DetectionLatency { .. } => FaultKind::DetectionLatency,
            Self::Link { .. } => FaultKind::Link,
            Self::VioJump { .. } => FaultKind::VioJump,
            Self::VioDrift { .. } => FaultKind::VioDrift,
            Self::VioReset => FaultKind::VioReset,
            Self::Rotor { .. } => FaultKind::Rotor,
            Self::RobotLost => FaultKind::RobotLost,
            Self::Gust { .. } => FaultKind::Gust,
            Self::PayloadMass { .. } => FaultKind::PayloadMass,
        }
    }
}

/// A fault of the flight, checked, its start drawn for the scenario's seed.
#[derive(Debug, Clone, PartialEq)]
pub struct Fault {
    pub effect: FaultEffect,
    /// The robots it hits (empty for the world's faults).
    pub robots: Vec<usize>,
    /// The other ends of a link fault (every other robot when empty).
    pub peers: Vec<usize>,
    /// s after the trajectory starts.
    pub start: f64,
    /// s; `None`: to the end of the flight (or an instant, for the kinds that are one).
    pub duration: Option<f64>,
}

impl Fault {
    /// Whether the fault is on `tau` s after the trajectory started (an instant's fault is on
    /// from its start).
    #[must_use]
    pub fn on(&self, tau: f64) -> bool {
        tau >= self.start && self.duration.is_none_or(|d| tau < self.start + d)
    }
}

/// The longest a detection may be held up by a latency fault, s: a detection later than the
/// cable filter's history is dropped as too old anyway.
pub const MAX_FAULT_LATENCY: f64 = 1.0;

/// The largest VIO jump accepted, m, and the largest drift rate, m/s.
pub const MAX_VIO_JUMP: f64 = 10.0;
pub const MAX_VIO_DRIFT: f64 = 5.0;

/// The largest gust accepted, m/s (a gale's gust, far past what a small quadrotor flies in).
pub const MAX_GUST: f64 = 30.0;

/// The largest change of the payload's mass accepted, as a factor either way.
pub const MAX_MASS_FACTOR: f64 = 10.0;

/// Checks `specs` for a team of `robots` and draws the starts for `seed`: every error names
/// its key (`faults[2].rate`) and says why.
pub fn resolve(
    specs: &[FaultSpec],
    robots: usize,
    seed: u64,
) -> std::result::Result<Vec<Fault>, (String, String)> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed ^ STREAM);
    let mut faults = Vec::with_capacity(specs.len());
    for (i, spec) in specs.iter().enumerate() {
        let key = |name: &str| format!("faults[{i}].{name}");
        let fail = |name: &str, why: String| Err((key(name), why));
        let kind = spec.kind;
        // Keys that belong to another kind.
        let given: [(&str, bool); 10] = [
            ("rate", spec.rate.is_some()),
            ("pattern", spec.pattern.is_some()),
            ("latency", spec.latency.is_some()),
            ("peers", spec.peers.is_some()),
            ("loss", spec.loss.is_some()),
            ("offset", spec.offset.is_some()),
            ("drift", spec.drift.is_some()),
            ("rotor", spec.rotor.is_some()),
            ("factor", spec.factor.is_some()),
            ("speed", spec.speed.is_some()),
        ];
        let allowed = |name: &str| {
            kind.keys().contains(&name) || (name == "peers" && kind == FaultKind::Link)
        };
        for (name, set) in given
            .iter()
            .chain(std::iter::once(&("direction", spec.direction.is_some())))
        {
            if *set && !allowed(name) {
                return fail(name, format!("a {} fault takes no {name}", kind.name()));
            }
            if !*set && kind.keys().contains(name) {
                return fail(name, format!("a {} fault needs {name}", kind.name()));
            }
        }
        // The robots.
        let hit = match (&spec.robots, kind.hits_robots()) {
            (Some(list), true) => {
                if list.is_empty() {
                    return fail("robots", "lists no robot".into());
                }
                check_robots(list, robots).map_err(|why| (key("robots"), why))?;
                list.clone()
            }
            (None, true) => return fail("robots", format!("a {} fault needs robots", kind.name())),
            (Some(_), false) => {
                return fail(
                    "robots",
                    format!("a {} fault hits the whole team: no robots", kind.name()),
                )
            }
            (None, false) => Vec::new(),
        };
        let peers = match &spec.peers {
            Some(list) => {
                check_robots(list, robots).map_err(|why| (key("peers"), why))?;
                if let Some(k) = list.iter().find(|k| hit.contains(k)) {
                    return fail("peers", format!("robot {k} is at both ends of the link"));
                }
                list.clone()
            }
            None => Vec::new(),
        };
        // The window.
        let start = match spec.start {
            FaultStart::At(t) => {
                if !(t.is_finite() && t >= 0.0) {
                    return fail("start", format!("must be finite and not negative (s after the trajectory starts), got {t}"));
                }
                t
            }
            FaultStart::Between([lo, hi]) => {
                if !(lo.is_finite() && hi.is_finite() && lo >= 0.0 && hi >= lo) {
                    return fail("start", format!("a range [earliest, latest] needs 0 ≤ earliest ≤ latest, finite, got [{lo}, {hi}]"));
                }
                lo + (hi - lo) * rng.random::<f64>()
            }
        };
        let duration = match (spec.duration, kind.lasts()) {
            (Some(_), Some(false)) => {
                return fail(
                    "duration",
                    format!("a {} fault happens at an instant: no duration", kind.name()),
                )
            }
            (None, Some(true)) => {
                return fail(
                    "duration",
                    format!("a {} fault needs a duration", kind.name()),
                )
            }
            (Some(d), _) => {
                if !(d.is_finite() && d > 0.0) {
                    return fail(
                        "duration",
                        format!("must be positive and finite, s, got {d}"),
                    );
                }
                Some(d)
            }
            (None, _) => None,
        };
        let unit = |name: &str,
                    v: f64,
                    lo_open: bool,
                    hi: f64|
         -> std::result::Result<f64, (String, String)> {
            let ok = v.is_finite() && if lo_open { v > 0.0 } else { v >= 0.0 } && v <= hi;
            if ok {
                Ok(v)
            } else {
                Err((
                    key(name),
                    format!(
                        "must be in {}0, {hi}], got {v}",
                        if lo_open { "(" } else { "[" }
                    ),
                ))
            }
        };
        let effect = match kind {
            FaultKind::CameraBlind => FaultEffect::CameraBlind,
            FaultKind::FalseDetections => FaultEffect::FalseDetections {
                rate: unit("rate", spec.rate.unwrap_or_default(), true, 1.0)?,
                pattern: spec.pattern.unwrap_or(FalsePattern::Random),
            },
            FaultKind::DetectionLatency => FaultEffect::DetectionLatency {
                latency: unit(
                    "latency",
                    spec.latency.unwrap_or_default(),
                    true,
                    MAX_FAULT_LATENCY,
                )?,
            },
            FaultKind::Link => FaultEffect::Link {
                loss: unit("loss", spec.loss.unwrap_or_default(), true, 1.0)?,
            },
            FaultKind::VioJump => {
                let offset = spec.offset.unwrap_or_default();
                let size = offset.iter().map(|v| v * v).sum::<f64>().sqrt();
                if !(size.is_finite() && size <= MAX_VIO_JUMP) {
                    return fail(
                        "offset",
                        format!(
                            "a jump must be finite and at most {MAX_VIO_JUMP} m, got {offset:?}"
                        ),
                    );
                }
                FaultEffect::VioJump { offset }
            }
            FaultKind::VioDrift => FaultEffect::VioDrift {
                drift: unit("drift", spec.drift.unwrap_or_default(), true, MAX_VIO_DRIFT)?,
            },
            FaultKind::VioReset => FaultEffect::VioReset,
            FaultKind::Rotor => {
                let rotor = spec.rotor.unwrap_or_default();
                if rotor > 3 {
                    return fail(
                        "rotor",
                        format!("a quadrotor's rotors are 0–3, got {rotor}"),
                    );
                }
                let factor = spec.factor.unwrap_or_default();
                if !(factor.is_finite() && (0.0..1.0).contains(&factor)) {
                    return fail("factor", format!("a weakened rotor gives a share in [0, 1) of its thrust (0: lost), got {factor}"));
                }
                FaultEffect::Rotor { rotor, factor }
            }
            FaultKind::RobotLost => FaultEffect::RobotLost,
            FaultKind::Gust => {
                let speed = unit("speed", spec.speed.unwrap_or_default(), true, MAX_GUST)?;
                let d = spec.direction.unwrap_or_default();
                let norm = d.iter().map(|v| v * v).sum::<f64>().sqrt();
                if !(norm.is_finite() && norm > 1e-9) {
                    return fail(
                        "direction",
                        format!("must be a finite, non-zero vector, got {d:?}"),
                    );
                }
                FaultEffect::Gust {
                    speed,
                    direction: d.map(|v| v / norm),
                }
            }
            FaultKind::PayloadMass => {
                let factor = spec.factor.unwrap_or_default();
                if !(factor.is_finite()
                    && (1.0 / MAX_MASS_FACTOR..=MAX_MASS_FACTOR).contains(&factor))
                {
                    return fail("factor", format!("the payload's mass changes by a factor in [{}, {MAX_MASS_FACTOR}], got {factor}", 1.0 / MAX_MASS_FACTOR));
                }
                FaultEffect::PayloadMass { factor }
            }
        };
        faults.push(Fault {
            effect,
            robots: hit,
            peers,
            start,
            duration,
        });
    }
    let mut lost: Vec<usize> = faults
        .iter()
        .filter(|f| f.effect == FaultEffect::RobotLost)
        .flat_map(|f| f.robots.iter().copied())
        .collect();
    lost.sort_unstable();
    lost.dedup();
    if robots - lost.len().min(robots) < 3 {
        return Err((
            "faults".into(),
            format!(
                "loses {} of {robots} robots: fewer than three cannot hold a payload",
                lost.len()
            ),
        ));
    }
    Ok(faults)
}

fn check_robots(list: &[usize], robots: usize) -> std::result::Result<(), String> {
    for (j, k) in list.iter().enumerate() {
        if *k >= robots {
            return Err(format!(
                "no robot {k} in a team of {robots} (indices from 0)"
            ));
        }
        if list[..j].contains(k) {
            return Err(format!("robot {k} is listed twice"));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(kind: FaultKind) -> FaultSpec {
        FaultSpec {
            kind,
            robots: Some(vec![0]),
            start: FaultStart::At(1.0),
            duration: None,
            rate: None,
            pattern: None,
            latency: None,
            peers: None,
            loss: None,
            offset: None,
            drift: None,
            rotor: None,
            factor: None,
            speed: None,
            direction: None,
        }
    }

    #[test]
    fn a_drawn_start_lies_in_its_range_and_follows_the_seed() {
        let mut s = spec(FaultKind::CameraBlind);
        s.start = FaultStart::Between([2.0, 5.0]);
        let starts: Vec<f64> = (0..200)
            .map(|seed| resolve(std::slice::from_ref(&s), 3, seed).unwrap()[0].start)
            .collect();
        assert!(starts.iter().all(|t| (2.0..=5.0).contains(t)));
        let mean = starts.iter().sum::<f64>() / starts.len() as f64;
        assert!((mean - 3.5).abs() < 0.25, "{mean}");
        assert_eq!(resolve(&[s.clone()], 3, 7), resolve(&[s], 3, 7));
    }

    #[test]
    fn keys_of_another_kind_and_missing_keys_are_named() {
        let mut s = spec(FaultKind::CameraBlind);
        s.rate = Some(0.1);
        assert_eq!(resolve(&[s], 3, 0).unwrap_err().0, "faults[0].rate");
        let s = spec(FaultKind::Gust);
        assert_eq!(resolve(&[s], 3, 0).unwrap_err().0, "faults[0].speed");
        let mut s = spec(FaultKind::Rotor);
        s.rotor = Some(4);
        s.factor = Some(0.5);
        assert_eq!(resolve(&[s], 3, 0).unwrap_err().0, "faults[0].rotor");
        let mut s = spec(FaultKind::CameraBlind);
        s.robots = Some(vec![3]);
        assert_eq!(resolve(&[s], 3, 0).unwrap_err().0, "faults[0].robots");
        let mut s = spec(FaultKind::RobotLost);
        s.robots = Some(vec![0, 1]);
        assert_eq!(resolve(&[s.clone()], 4, 0).unwrap_err().0, "faults");
        assert!(resolve(&[s], 5, 0).is_ok());
    }
}

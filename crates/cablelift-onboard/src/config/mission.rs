//! What the team is asked to fly: the payload's reference trajectory and the phases around it.

/// Where the controllers read the state from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "lowercase"))]
pub enum StateSource {
    /// A true state the caller hands each control step, as a simulator can (controller
    /// development, upper bound of performance).
    Truth,
    /// Each robot's own on-board estimates (the paper's system).
    #[default]
    Estimated,
}

/// The payload's reference trajectory during the flight phase, chosen by its `kind`.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(tag = "kind", rename_all = "lowercase"))]
pub enum Trajectory {
    Hover(HoverTrajectory),
    Circle(CircleTrajectory),
    Lissajous(LissajousTrajectory),
    Waypoints(WaypointsTrajectory),
}

impl Trajectory {
    /// The payload attitude held along the trajectory, roll–pitch–yaw (rad).
    #[must_use]
    pub fn attitude(&self) -> [f64; 3] {
        match self {
            Trajectory::Hover(t) => t.attitude,
            Trajectory::Circle(t) => t.attitude,
            Trajectory::Lissajous(t) => t.attitude,
            Trajectory::Waypoints(t) => t.attitude,
        }
    }

    /// The `kind` written in the scenario file.
    #[must_use]
    pub fn kind(&self) -> &'static str {
        match self {
            Trajectory::Hover(_) => "hover",
            Trajectory::Circle(_) => "circle",
            Trajectory::Lissajous(_) => "lissajous",
            Trajectory::Waypoints(_) => "waypoints",
        }
    }
}

/// Through `points`, at rest at the first and the last, on the minimum-snap spline (the
/// piecewise degree-7 polynomial that minimises ∫ snap², continuous to its sixth derivative).
/// Each segment's duration is given in `durations`, or follows from `speed`: the segment's
/// length over it.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct WaypointsTrajectory {
    /// Payload positions in I, m (at least two).
    pub points: Vec<[f64; 3]>,
    /// Seconds from each point to the next (one fewer than the points).
    #[cfg_attr(
        feature = "serde",
        serde(default, skip_serializing_if = "Option::is_none")
    )]
    pub durations: Option<Vec<f64>>,
    /// Average speed along each segment, m/s, when `durations` is absent.
    #[cfg_attr(
        feature = "serde",
        serde(default, skip_serializing_if = "Option::is_none")
    )]
    pub speed: Option<f64>,
    /// Payload attitude held along the trajectory, roll–pitch–yaw (rad, yaw applied last);
    /// level when absent.
    #[cfg_attr(feature = "serde", serde(default, skip_serializing_if = "is_level"))]
    pub attitude: [f64; 3],
}

impl WaypointsTrajectory {
    /// The times at the points, from 0 (s): the durations, or the segments' lengths over the
    /// speed; `None` when neither is given.
    #[must_use]
    pub fn times(&self) -> Option<Vec<f64>> {
        let durations: Vec<f64> = match (&self.durations, self.speed) {
            (Some(d), _) => d.clone(),
            (None, Some(v)) => self
                .points
                .windows(2)
                .map(|w| {
                    let d: f64 = (0..3).map(|i| (w[1][i] - w[0][i]).powi(2)).sum();
                    d.sqrt() / v
                })
                .collect(),
            (None, None) => return None,
        };
        let mut t = vec![0.0];
        for d in durations {
            t.push(t.last().copied().unwrap_or(0.0) + d);
        }
        Some(t)
    }
}

/// Hold the payload still at `position` for `duration` seconds.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct HoverTrajectory {
    /// Payload position in I, m.
    pub position: [f64; 3],
    /// s.
    pub duration: f64,
    /// Payload attitude held along the trajectory, roll–pitch–yaw (rad, yaw applied last);
    /// level when absent. It is reached during the transfer and left during the landing.
    #[cfg_attr(feature = "serde", serde(default, skip_serializing_if = "is_level"))]
    pub attitude: [f64; 3],
}

/// (31) `[r cos(2πt/T), r sin(2πt/T), h]`.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct CircleTrajectory {
    /// r, m.
    pub radius: f64,
    /// T, s.
    pub period: f64,
    /// h, m.
    pub height: f64,
    /// Number of periods flown.
    pub periods: f64,
    /// Payload attitude held along the trajectory, roll–pitch–yaw (rad, yaw applied last);
    /// level when absent. It is reached during the transfer and left during the landing.
    #[cfg_attr(feature = "serde", serde(default, skip_serializing_if = "is_level"))]
    pub attitude: [f64; 3],
}

/// (32) `[A_x (1 − cos(2πt/T)), A_y sin(4πt/T), h]`.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct LissajousTrajectory {
    /// A_x, m.
    pub ax: f64,
    /// A_y, m.
    pub ay: f64,
    /// T, s.
    pub period: f64,
    /// h, m.
    pub height: f64,
    /// Number of periods flown.
    pub periods: f64,
    /// Payload attitude held along the trajectory, roll–pitch–yaw (rad, yaw applied last);
    /// level when absent. It is reached during the transfer and left during the landing.
    #[cfg_attr(feature = "serde", serde(default, skip_serializing_if = "is_level"))]
    pub attitude: [f64; 3],
}

#[cfg(feature = "serde")]
fn is_level(attitude: &[f64; 3]) -> bool {
    *attitude == [0.0; 3]
}

/// The phases of a flight, in order (rest, take-off, calibrate, lift, transfer, fly, land). Durations in s, speeds in m/s.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct Phases {
    /// How far below taut each robot starts, m: robot k starts at rest `l_k − start_slack`
    /// above its attach point, its rotors holding its own weight, its cable slack.
    pub start_slack: f64,
    /// Time on the ground before the robots take off, s.
    pub rest: f64,
    /// Climb speed of the robots until their cables are taut, m/s.
    pub takeoff_speed: f64,
    /// Time spent with taut cables and the payload on the ground, to calibrate d_k0, s.
    pub calibration: f64,
    /// Duration of the lift from the ground to the trajectory's height, s.
    pub lift: f64,
    /// Duration of the transfer to the trajectory's start, s.
    pub transfer: f64,
    /// Whether the flight ends with a landing.
    pub land: bool,
    /// Duration of the descent to the ground, s.
    pub landing: f64,
    /// Duration of each robot's swing down beside the landed payload, s: a quarter turn about
    /// its attach point on a slack cable, from above the attach point to level with it (then
    /// it creeps down to the ground and stops its rotors). The default, 5 s, swings a robot
    /// 0.9 m from its attach point at a peak speed of 0.5 m/s (the smoothstep's peak rate is
    /// 35/16 of its mean).
    #[cfg_attr(feature = "serde", serde(default = "default_setdown"))]
    pub setdown: f64,
    /// Whether the payload starts resting on a floor (the robots then set themselves down on
    /// it after a landing; in free space they hold where the landing ends). Not a scenario
    /// key: the world's `physics.ground` tells the robots.
    #[cfg_attr(feature = "serde", serde(skip, default = "on_a_floor"))]
    pub floor: bool,
}

#[cfg(feature = "serde")]
fn on_a_floor() -> bool {
    true
}

/// [`Phases::setdown`] when a scenario does not give it, s.
pub const DEFAULT_SETDOWN: f64 = 5.0;

#[cfg(feature = "serde")]
fn default_setdown() -> f64 {
    DEFAULT_SETDOWN
}

//! How a flight ends: it completes, or it is stopped for a named reason at a known time.

use std::fmt;

use crate::agent::Phase;
use crate::error::Error;

/// The fastest a robot setting itself down may touch the ground, m/s (a landing gear's
/// touch-down that common flight stacks stay below, and what a safe landing of the payload may
/// take).
pub const MAX_ROBOT_TOUCHDOWN: f64 = 0.5;

/// How a flight ended.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// Every robot flew its mission to the end: the whole trajectory, and, when the plan lands
    /// (`phases.land`) on a ground, the payload set down level at its rest height. Without a
    /// landing the mission ends holding the trajectory's last point.
    Completed,
    /// The flight was stopped at `time` (s, the plant's clock) for `reason`.
    Aborted { reason: AbortReason, time: f64 },
}

/// Why a flight was stopped.
#[derive(Debug, Clone, PartialEq)]
pub enum AbortReason {
    /// A robot's filter could not go on: its state or covariance stopped being finite, or left
    /// the domain where its numbers mean anything (robot indices from 0).
    Diverged {
        robot: usize,
        filter: &'static str,
        detail: String,
    },
    /// The simulated world could not go on: a body's state became non-finite, the contact
    /// solver failed, or an agent computed a non-finite command.
    NumericalFailure { detail: String },
    /// The flight had not ended after `limit` s; robot 1 was in `phase`.
    TimeLimit { limit: f64, phase: Phase },
    /// A robot had not seen its tag for a second in flight and began to land alone.
    LostTag { robot: usize },
    /// A robot's controllers asked for more thrust than its rotors give, `demand` times their
    /// maximum at the end, for longer than the payload loop can ride out (`lasted` s).
    InfeasibleThrust {
        robot: usize,
        demand: f64,
        lasted: f64,
    },
    /// Two robots' centres came within `distance` m of each other, closer than `limit`.
    RobotsTooClose {
        robots: (usize, usize),
        distance: f64,
        limit: f64,
    },
    /// A robot's landing gear touched the ground in flight.
    RobotHitGround { robot: usize },
    /// A robot setting itself down came down on the ground at `speed` m/s, faster than
    /// [`MAX_ROBOT_TOUCHDOWN`].
    RobotLandedHard { robot: usize, speed: f64 },
    /// At the end of a flight that lands, a robot had not set itself down: its landing gear
    /// `height` m above the ground, or its rotors still running (it found no ground).
    RobotNotLanded { robot: usize, height: f64 },
    /// The payload touched the ground during the transfer or the trajectory.
    PayloadHitGround { phase: Phase },
    /// At the end the payload was not on the ground: its lowest contact point `height` m up.
    PayloadNotLanded { height: f64 },
    /// At the end the payload lay tilted by `tilt` rad: a contact point `height` m off its
    /// height at rest.
    PayloadTilted { tilt: f64, height: f64 },
    /// Every robot finished, but the trajectory was flown for `flown` of its planned length.
    TrajectoryNotFlown { flown: f64 },
    /// The team set the payload down before the trajectory's end (after `flown` of it) because
    /// it had lost robots and the rest could not carry the payload with margin (the most any
    /// robot would need at hover, `share` of its maximum thrust); the payload's lowest point
    /// came down on the ground at `touchdown` m/s (no robot left touched it: that ends a
    /// flight as [`AbortReason::RobotHitGround`]).
    LandedEarly {
        flown: f64,
        share: f64,
        touchdown: f64,
    },
}

impl Outcome {
    /// `"completed"` or `"aborted"`.
    #[must_use]
    pub fn status(&self) -> &'static str {
        match self {
            Outcome::Completed => "completed",
            Outcome::Aborted { .. } => "aborted",
        }
    }

    /// Whether the flight completed.
    #[must_use]
    pub fn completed(&self) -> bool {
        matches!(self, Outcome::Completed)
    }
}

impl AbortReason {
    /// The reason's name, as the run folder's `metrics.json` writes it.
    #[must_use]
    pub fn name(&self) -> &'static str {
        match self {
            AbortReason::Diverged { .. } => "diverged",
            AbortReason::NumericalFailure { .. } => "numerical_failure",
            AbortReason::TimeLimit { .. } => "time_limit",
            AbortReason::LostTag { .. } => "lost_tag",
            AbortReason::InfeasibleThrust { .. } => "infeasible_thrust",
            AbortReason::RobotsTooClose { .. } => "robots_too_close",
            AbortReason::RobotHitGround { .. } => "robot_hit_ground",
            AbortReason::RobotLandedHard { .. } => "robot_landed_hard",
            AbortReason::RobotNotLanded { .. } => "robot_not_landed",
            AbortReason::PayloadHitGround { .. } => "payload_hit_ground",
            AbortReason::PayloadNotLanded { .. } => "payload_not_landed",
            AbortReason::PayloadTilted { .. } => "payload_tilted",
            AbortReason::TrajectoryNotFlown { .. } => "trajectory_not_flown",
            AbortReason::LandedEarly { .. } => "landed_early",
        }
    }

    /// The robot it concerns, if one (from 0; the first of two robots too close).
    #[must_use]
    pub fn robot(&self) -> Option<usize> {
        match self {
            AbortReason::Diverged { robot, .. }
            | AbortReason::LostTag { robot }
            | AbortReason::InfeasibleThrust { robot, .. }
            | AbortReason::RobotHitGround { robot }
            | AbortReason::RobotLandedHard { robot, .. }
            | AbortReason::RobotNotLanded { robot, .. } => Some(*robot),
            AbortReason::RobotsTooClose { robots, .. } => Some(robots.0),
            _ => None,
        }
    }

    /// The reason for an error the world's step returned, when the error ends the flight
    /// rather than reports a bad call: a diverged filter of robot `robot` (if the error came
    /// from an agent), a non-finite number or a failed solver.
    pub(crate) fn from_error(error: &Error, robot: Option<usize>) -> Option<Self> {
        match (error, robot) {
            (Error::Diverged { filter, reason, .. }, Some(robot)) => Some(AbortReason::Diverged {
                robot,
                filter,
                detail: reason.clone(),
            }),
            (Error::Diverged { .. } | Error::NonFinite { .. } | Error::Solver { .. }, _) => {
                Some(AbortReason::NumericalFailure {
                    detail: error.to_string(),
                })
            }
            _ => None,
        }
    }
}

impl fmt::Display for AbortReason {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            AbortReason::Diverged {
                robot,
                filter,
                detail,
            } => write!(f, "robot {}'s {filter} diverged: {detail}", robot + 1),
            AbortReason::NumericalFailure { detail } => write!(f, "numerical failure: {detail}"),
            AbortReason::TimeLimit { limit, phase } => write!(
                f,
                "the flight did not end within {limit:.1} s (robot 1 was in phase {})",
                phase.name()
            ),
            AbortReason::LostTag { robot } => write!(
                f,
                "robot {} lost its tag (no accepted detection for a second) and began to land",
                robot + 1
            ),
            AbortReason::InfeasibleThrust {
                robot,
                demand,
                lasted,
            } => write!(
                f,
                "robot {}'s controllers asked for {:.0} % of its maximum thrust for {lasted:.2} s",
                robot + 1,
                100.0 * demand
            ),
            AbortReason::RobotsTooClose {
                robots,
                distance,
                limit,
            } => write!(
                f,
                "robots {} and {} came {distance:.3} m apart (safety.min_robot_distance = \
                 {limit:.3} m)",
                robots.0 + 1,
                robots.1 + 1
            ),
            AbortReason::RobotHitGround { robot } => {
                write!(f, "robot {}'s landing gear hit the ground", robot + 1)
            }
            AbortReason::RobotLandedHard { robot, speed } => write!(
                f,
                "robot {} came down on the ground at {speed:.2} m/s setting itself down (at most \
                 {MAX_ROBOT_TOUCHDOWN} m/s)",
                robot + 1
            ),
            AbortReason::RobotNotLanded { robot, height } => write!(
                f,
                "the flight ended with robot {} not set down on the ground (its landing gear \
                 {height:.3} m up)",
                robot + 1
            ),
            AbortReason::PayloadHitGround { phase } => {
                write!(f, "the payload hit the ground in phase {}", phase.name())
            }
            AbortReason::PayloadNotLanded { height } => write!(
                f,
                "the flight ended with the payload {height:.3} m above the ground"
            ),
            AbortReason::PayloadTilted { tilt, height } => write!(
                f,
                "the flight ended with the payload tilted by {tilt:.3} rad (a contact point \
                 {height:.3} m off its height at rest)"
            ),
            AbortReason::TrajectoryNotFlown { flown } => write!(
                f,
                "every robot finished, but only {:.0} % of the trajectory was flown",
                100.0 * flown
            ),
            AbortReason::LandedEarly {
                flown,
                share,
                touchdown,
            } => write!(
                f,
                "the team landed the payload early, after {:.0} % of the trajectory, for robots \
                 lost or a robot's weak rotor (the robots needing {:.0} % of their maximum \
                 thrust to hover); the payload touched down at {touchdown:.2} m/s",
                100.0 * flown,
                100.0 * share
            ),
        }
    }
}

impl fmt::Display for Outcome {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Outcome::Completed => write!(f, "completed"),
            Outcome::Aborted { reason, time } => write!(f, "aborted at {time:.3} s: {reason}"),
        }
    }
}

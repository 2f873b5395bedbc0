//! How a flight ends: it completes, or it is stopped for a named reason at a known time.

use std::fmt;

use crate::agent::Phase;
use crate::error::Error;

/// How a flight ended.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// Every robot flew its mission to the end and landed.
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
        }
    }

    /// The robot it concerns, if one (from 0).
    #[must_use]
    pub fn robot(&self) -> Option<usize> {
        match self {
            AbortReason::Diverged { robot, .. } => Some(*robot),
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
                "the flight did not end within {limit} s (robot 1 was in phase {})",
                phase.name()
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

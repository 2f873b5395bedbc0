//! The one error type of cablelift, on board and in the simulated world.

use thiserror::Error;

/// Everything that can go wrong in cablelift, by kind. The Python bindings map each variant to
/// an exception class of the tree rooted at `cablelift.CableliftError`.
#[derive(Debug, Clone, Error, PartialEq)]
pub enum Error {
    /// A scenario could not be read: syntax, unknown key, wrong type, missing value, unknown
    /// scenario name. `origin` names the file (or built-in scenario), `key` the key path.
    #[error("{}", located(origin, key, message))]
    Config {
        origin: String,
        key: String,
        message: String,
    },
    /// A scenario that reads fine but describes a team that cannot exist or cannot fly.
    #[error("{}", located(origin, key, message))]
    Model {
        origin: String,
        key: String,
        message: String,
    },
    /// A number became non-finite (a simulated body's state, an agent's rotor command or
    /// payload estimate); the state was left as it was before the call.
    #[error("the {quantity} of the {body} became non-finite at t = {time:.4} s")]
    NonFinite {
        body: String,
        quantity: &'static str,
        time: f64,
    },
    /// A filter's state or covariance stopped being finite, or left the domain where its
    /// numbers mean anything, in one step; the filter was left as it was before that step.
    #[error("the {filter} diverged at t = {time:.4} s: {reason}")]
    Diverged {
        filter: &'static str,
        reason: String,
        time: f64,
    },
    /// The constraint solver found no tensions and contact forces for a step (dependent
    /// constraints, or a problem beyond its pivot budget); the state was restored.
    #[error("the constraint solver failed at t = {time:.4} s: {reason}")]
    Solver { reason: String, time: f64 },
    /// An argument of a library call that is out of its domain (shape, finiteness, range).
    #[error("{0}")]
    InvalidInput(String),
}

fn located(origin: &str, key: &str, message: &str) -> String {
    match (origin.is_empty(), key.is_empty()) {
        (false, false) => format!("{origin}: {key}: {message}"),
        (false, true) => format!("{origin}: {message}"),
        (true, false) => format!("{key}: {message}"),
        (true, true) => message.to_owned(),
    }
}

/// `Result` with cablelift's [`enum@Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;

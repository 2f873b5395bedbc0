//! The immutable parameters of a team and of a run: payload, robots, cables, cameras, noise,
//! rates, gains, trajectory and flight phases. Read from TOML scenario files (the same files in
//! Rust and Python), validated once, then shared read-only. The parts a robot is told (its airframe, gains, filter
//! tuning, trajectory and phases) are `cablelift_onboard::config`'s types, re-exported here.

mod document;
pub mod faults;
pub mod feasibility;
pub mod imperfect;
mod scenario;
pub mod shape;
pub mod spec;
mod team;
pub mod value;

pub use cablelift_onboard::config::*;
pub use cablelift_onboard::control::{allocation_gram, RANK_TOLERANCE};
pub use document::{builtin_names, builtin_text, load_scenario, ScenarioDocument};
pub use scenario::{Limits, Scenario};
pub use spec::*;
pub use team::{Payload, Team};

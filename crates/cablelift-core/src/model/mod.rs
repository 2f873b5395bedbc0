//! The immutable parameters of a team and of a run: payload, robots, cables, cameras, noise,
//! rates, gains, trajectory and flight phases. Read from TOML scenario files (the same files in
//! Rust and Python), validated once, then shared read-only.

mod document;
pub mod feasibility;
mod scenario;
pub mod shape;
pub mod spec;
mod team;
pub mod value;

pub use document::{builtin_names, builtin_text, load_scenario, ScenarioDocument};
pub use scenario::{Limits, Scenario, RANK_TOLERANCE};
pub use spec::*;
pub use team::{allocation_gram, Camera, Payload, Robot, Team};

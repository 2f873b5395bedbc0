//! The parameters a robot is told before it flies, as plain values: its airframe and camera
//! ([`Robot`], [`Camera`]), the controller gains ([`Gains`]), the filters' tuning
//! ([`Estimation`]), and the mission ([`Trajectory`], [`Phases`]).
//!
//! [`Robot::check`] and [`Camera::check`] check an airframe;
//! [`crate::agent::AgentConfig::check`] checks a whole configuration with them. With the `serde` feature they (de)serialise with the key names of a
//! cablelift scenario file, unknown keys rejected.

mod filters;
mod gains;
mod mission;
mod robot;

pub use filters::{CableFilter, Estimation, PayloadFilter, PayloadModel, PoseMethodSpec, Tuning};
pub use gains::{AllocationOptions, CableGains, Gains, PayloadGains, RobotGains};
pub use mission::{
    CircleTrajectory, HoverTrajectory, LissajousTrajectory, Phases, StateSource, Trajectory,
    WaypointsTrajectory, DEFAULT_SETDOWN,
};
pub use robot::{Camera, Drag, Lens, Robot, Rotor};

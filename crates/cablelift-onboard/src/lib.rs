//! cablelift-onboard: the on-board stack of one robot of a team of quadrotors that carry one
//! rigid payload on cables (Li, Ge, Loianno, "Cooperative Transportation of Cable Suspended
//! Payloads With MAVs Using Monocular Vision and Inertial Sensing", RA-L 2021).
//!
//! This crate is what runs on a robot. It holds no simulator, reads no file and links no
//! Python: an [`agent::Agent`] is built from an [`agent::AgentConfig`] (what the robot is told)
//! and fed its own sensor readings and the messages of the other robots; each control step it
//! returns its rotor speeds and its message. `cablelift-core` flies agents in a simulated world.
//!
//! Conventions: inertial frame I with z up and gravity `−g e3`; `R_A` maps frame-A coordinates
//! to I; angular velocities are in the body frame; SI units throughout (m, kg, s, rad, N).

pub mod agent;
pub mod config;
pub mod control;
pub mod error;
pub mod estimation;
#[cfg(test)]
mod fixtures;
pub mod math;

pub use error::{Error, Result};

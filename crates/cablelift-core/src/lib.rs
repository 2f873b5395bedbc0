//! cablelift-core: estimation, control and simulation of a team of quadrotors that carry one
//! rigid payload on cables (Li, Ge, Loianno, "Cooperative Transportation of Cable Suspended
//! Payloads With MAVs Using Monocular Vision and Inertial Sensing", RA-L 2021).
//!
//! Conventions: inertial frame I with z up and gravity `−g e3`; `R_A` maps frame-A coordinates
//! to I; angular velocities are in the body frame; SI units throughout (m, kg, s, rad, N).

pub mod agent;
pub mod control;
pub mod dynamics;
pub mod error;
pub mod estimation;
pub mod math;
pub mod model;
pub mod sim;
pub mod world;

pub use error::{Error, Result};

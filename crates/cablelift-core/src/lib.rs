//! cablelift-core: a simulated world for a team of quadrotors that carry one rigid payload on
//! cables (Li, Ge, Loianno, "Cooperative Transportation of Cable Suspended Payloads With MAVs
//! Using Monocular Vision and Inertial Sensing", RA-L 2021): scenario files, the equations of
//! motion, the plant, sensors, network, the multi-rate world loop and the metrics.
//!
//! The robots' on-board stack is the `cablelift-onboard` crate, which depends on nothing here;
//! its modules are re-exported under the same names (`agent`, `control`, `estimation`, `math`,
//! `error`), so `cablelift_core::agent::Agent` is `cablelift_onboard::agent::Agent`.
//!
//! Conventions: inertial frame I with z up and gravity `−g e3`; `R_A` maps frame-A coordinates
//! to I; angular velocities are in the body frame; SI units throughout (m, kg, s, rad, N).

pub use cablelift_onboard::{agent, control, error, estimation, math};

pub mod dynamics;
pub mod model;
pub mod sim;
pub mod world;

pub use error::{Error, Result};

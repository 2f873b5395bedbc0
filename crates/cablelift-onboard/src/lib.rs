//! cablelift-onboard: the on-board stack of one robot of a team of quadrotors that carry one
//! rigid payload on cables (Li, Ge, Loianno, "Cooperative Transportation of Cable Suspended
//! Payloads With MAVs Using Monocular Vision and Inertial Sensing", RA-L 2021).
//!
//! This crate is what runs on a robot. It holds no simulator, reads no file and links no
//! Python: its dependencies are nalgebra, statrs (the χ² quantiles of the filters' gates) and
//! thiserror, and with the `serde` feature serde. `cablelift-core` flies the same agents in a
//! simulated world.
//!
//! # Running it on a robot
//!
//! 1. **Tell the robot what it flies with**: an [`agent::AgentConfig`] holds everything the
//!    stack knows of the world — its own airframe, rotors, camera and cable
//!    ([`config::Robot`]), every robot's attach point, cable length and camera rate, the
//!    payload's mass, inertia and drag ([`agent::AssumedPayload`]), gravity, the IMU and
//!    control rates, the gains ([`config::Gains`]), the filters' tuning
//!    ([`config::Estimation`]), the noise it assumes of its sensors ([`agent::AssumedNoise`]),
//!    the trajectory and the flight's phases. These are plain values: fill them in from the
//!    robot's own configuration. [`agent::AgentConfig::check`] names the first field that is
//!    wrong; [`agent::Agent::new`] runs it.
//! 2. **Feed it its own sensors**, each time stamped on the robot's own clock (s):
//!    [`agent::Agent::on_imu`] at the IMU rate with the VIO position, velocity and attitude in
//!    the robot's VIO frame, the gyro and the measured rotor speeds
//!    ([`agent::ImuReading`]); [`agent::Agent::on_detection`] with each tag detection of the
//!    downward camera when the image processing delivers it, stamped at its exposure
//!    ([`agent::Detection`]: the tag centre's pixel and its range from its apparent size) —
//!    the cable EKF replays its history for it, up to `estimation.cable.history` seconds.
//! 3. **Exchange messages**: hand every [`agent::Message`] received from another robot to
//!    [`agent::Agent::on_message`] (in any order, lost ones are fine); messages older than
//!    `estimation.payload.message_timeout` are not used. A message's age is the receiver's
//!    clock minus the sender's stamp, so the robots' clocks should agree to well within that
//!    timeout: a difference reads as age.
//! 4. **Step the controllers** at the control rate: [`agent::Agent::control`] returns a
//!    [`agent::Command`], the four rotor speeds for the speed controllers (rad/s, the order of
//!    [`control::mixer::YAW_SIGN`]) and the message to broadcast to the others.
//!
//! The robot's inputs in the order they came ([`agent::Input`], fed with
//! [`agent::Agent::apply`]) are all it ever sees: a log of them replays a flight to the bit.
//! No call allocates in flight. A non-finite IMU reading, or a filter that leaves its domain, is
//! an [`Error`] and the filter is left as it was; a detection that is not finite is rejected
//! (`Update::Rejected`) and a message that is not is dropped, as a lost one. The trajectory and
//! phases are taken as given: a simulator checks them with the scenario; on a robot, check
//! them where they are written.
//!
//! # What runs where
//!
//! The equations are those of the paper, numbered as in it:
//!
//! | module | what | equations |
//! |---|---|---|
//! | [`estimation::tag`] | the attach point seen in the camera | (25)–(26) |
//! | [`estimation::cable`] | the cable EKF: direction ξ and rate ξ̇ | (27)–(30) |
//! | [`estimation::offset`] | the VIO offset d_k0, calibrated before the lift | (17) |
//! | [`estimation::pose`] | the payload's pose from the attach points | (18)–(20) |
//! | [`estimation::payload`] | the payload ESKF | (21)–(24) |
//! | [`estimation::kalman`] | the shared gated Joseph-form update | |
//! | [`control::payload`] | the payload controller | (6)–(8) |
//! | [`control::allocation`] | the cable forces of a wrench | (9)–(10) |
//! | [`control::robot`] | cable controller, attach acceleration, attitude | (11)–(16) |
//! | [`control::mixer`] | thrust and moment to rotor speeds | |
//! | [`control::trajectory`] | the circle, the Lissajous curve, minimum snap | (31)–(32) |
//! | [`agent`] | the mission and the pipeline of one control step | |
//!
//! One control step of [`agent::Agent::control`]: the mission moves on (take-off until the
//! cable is taut, the team's calibration, lift, transfer, trajectory, landing); the payload
//! estimate takes the attach points known now; the payload controller, the allocation and the
//! cable controller give a thrust vector; the attitude controller and the mixer give the
//! rotor speeds.
//!
//! # Conventions
//!
//! Inertial frame I with z up and gravity `−g e3`; `R_A` maps frame-A coordinates to I (a
//! robot's VIO frame I_k is its own inertial frame, offset from I by d_k0 and turned by its yaw
//! drift); angular velocities are in the body frame; SI units throughout (m, kg, s, rad, N).
//! A *rate* in a configuration is a frequency (Hz); the cable's *rate* ξ̇ is its direction's
//! derivative (1/s); a body's turning is its *angular velocity* (rad/s).

pub mod agent;
pub mod config;
pub mod control;
pub mod error;
pub mod estimation;
#[cfg(test)]
mod fixtures;
pub mod math;

pub use error::{Error, Result};

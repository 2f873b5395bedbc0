//! What a robot's own sensors give its on-board stack: the IMU-rate reading of its
//! visual-inertial odometry, gyro and rotor speeds, and the tag detections of its camera.
//! A simulator makes them from its plant; on a robot they come from the drivers.
//!
//! An [`Input`] is one call of the stack, a reading, a detection, a message or a control step;
//! a robot's inputs in the order they came are all it ever sees, so feeding them to a new
//! [`super::Agent`] built from the same [`super::AgentConfig`] gives the same commands to the
//! bit ([`super::Agent::apply`]). That is how a recorded flight, simulated or real, is replayed.

use nalgebra::{UnitQuaternion, Vector3};

use super::Message;

/// One IMU-rate reading of a robot's own sensors.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImuReading {
    /// The robot's own clock, s.
    pub stamp: f64,
    /// The VIO's position and velocity of the robot in its VIO frame I_k, m and m/s.
    pub vio_position: Vector3<f64>,
    pub vio_velocity: Vector3<f64>,
    /// The VIO's attitude of the robot, body to I_k.
    pub vio_attitude: UnitQuaternion<f64>,
    /// Angular velocity from the gyro, rad/s in the body frame.
    pub gyro: Vector3<f64>,
    /// Rotor speeds as measured by the speed controllers, rad/s.
    pub rotor_speeds: [f64; 4],
}

/// A tag detection in one camera image.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Detection {
    /// Exposure time on the robot's own clock, s.
    pub stamp: f64,
    /// The tag centre's pixel.
    pub pixel: [f64; 2],
    /// Distance from the camera to the tag, from its apparent size, m.
    pub range: f64,
}

/// One call of a robot's on-board stack. (A message is boxed: it is several times the size of
/// the other inputs, and a recording holds many of each.)
#[derive(Debug, Clone, PartialEq)]
pub enum Input {
    /// [`super::Agent::on_imu`].
    Imu(ImuReading),
    /// [`super::Agent::on_detection`], when the detection reaches the stack (its stamp is the
    /// exposure's).
    Detection(Detection),
    /// [`super::Agent::on_message`], when the message arrives.
    Message(Box<Message>),
    /// [`super::Agent::control`] at this time of the robot's own clock, s, on its own estimates.
    Control(f64),
}

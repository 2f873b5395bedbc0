//! What a robot's own sensors give its on-board stack: the IMU-rate reading of its
//! visual-inertial odometry, gyro and rotor speeds, and the tag detections of its camera.
//! A simulator makes them from its plant; on a robot they come from the drivers.

use nalgebra::{UnitQuaternion, Vector3};

/// One IMU-rate reading of a robot's own sensors.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImuReading {
    /// The robot's own clock, s.
    pub stamp: f64,
    /// VIO position and velocity in the robot's VIO frame I_k, m and m/s.
    pub position: Vector3<f64>,
    pub velocity: Vector3<f64>,
    /// VIO attitude, body to I_k.
    pub attitude: UnitQuaternion<f64>,
    /// Body rate, rad/s in the body frame.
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

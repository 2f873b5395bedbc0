//! The robot's own airframe as it is told: mass, inertia, rotors, drag, camera, its cable and
//! its attach point on the payload.

use nalgebra::{Matrix3, Rotation3, Vector3};

/// One rotor with its speed controller.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct Rotor {
    /// Thrust coefficient k_f: thrust = k_f ω², N/(rad/s)².
    pub thrust_coefficient: f64,
    /// Drag-moment coefficient k_m: yaw moment = k_m ω², N m/(rad/s)².
    pub moment_coefficient: f64,
    /// Lowest speed the speed controller holds while armed, rad/s.
    pub speed_min: f64,
    /// Highest speed, rad/s: thrust saturates at k_f speed_max².
    pub speed_max: f64,
    /// Time constant of the first-order lag from commanded to actual speed, s.
    pub time_constant: f64,
}

/// Linear and quadratic air drag, `F = −(c₁ + c₂‖v_rel‖) v_rel` with `v_rel` the velocity
/// relative to the air.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct Drag {
    /// Linear coefficient c₁, N s/m.
    #[cfg_attr(feature = "serde", serde(default))]
    pub linear: f64,
    /// Quadratic coefficient c₂, N s²/m².
    #[cfg_attr(feature = "serde", serde(default))]
    pub quadratic: f64,
}

/// Camera lens model.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "lowercase"))]
pub enum Lens {
    /// Pinhole with no distortion.
    Pinhole,
    /// Equidistant fisheye (OpenCV's `cv::fisheye` model, coefficients k1…k4).
    Fisheye,
}

/// A robot's tag camera, resolved.
#[derive(Debug, Clone, PartialEq)]
pub struct Camera {
    pub lens: Lens,
    /// Image size, px.
    pub width: u32,
    pub height: u32,
    /// Focal lengths and principal point, px.
    pub fx: f64,
    pub fy: f64,
    pub cx: f64,
    pub cy: f64,
    /// Fisheye coefficients k1…k4.
    pub distortion: [f64; 4],
    /// R_C^B: camera to body.
    pub rotation_body_camera: Rotation3<f64>,
    /// x_C^B: camera centre in the body frame, m.
    pub position_body_camera: Vector3<f64>,
    /// Frame rate, Hz.
    pub frame_rate: f64,
    /// Exposure-to-measurement latency, s.
    pub latency: f64,
    /// Largest ray-to-tag-normal angle still detected, rad.
    pub max_view_angle: f64,
    /// Exposure time, s (`images` mode's motion blur).
    pub exposure: f64,
    /// Defocus blur σ, px (`images` mode).
    pub defocus: f64,
}

/// One robot with its cable.
#[derive(Debug, Clone, PartialEq)]
pub struct Robot {
    /// Mass m_k, kg.
    pub mass: f64,
    /// Inertia J_k about the centre of mass, in B_k, kg m².
    pub inertia: Matrix3<f64>,
    /// Centre-to-rotor distance, m.
    pub arm_length: f64,
    /// Height of the centre of mass above the landing gear's feet, m.
    pub gear_height: f64,
    pub rotor: Rotor,
    pub drag: Drag,
    pub camera: Camera,
    /// Cable length l_k, m.
    pub cable_length: f64,
    /// Attach point ρ_k of the cable, in L, m.
    pub attach_point: Vector3<f64>,
}

impl Robot {
    /// Largest total thrust of the four rotors, N.
    #[must_use]
    pub fn max_thrust(&self) -> f64 {
        4.0 * self.rotor.thrust_coefficient * self.rotor.speed_max.powi(2)
    }
}

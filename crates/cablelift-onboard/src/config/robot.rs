//! The robot's own airframe as it is told: mass, inertia, rotors, drag, camera, its cable and
//! its attach point on the payload.

use nalgebra::{Matrix3, Rotation3, Vector3};

use crate::error::{Error, Result};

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

/// `Err(InvalidInput)` naming `what` unless `v` is positive and finite.
fn positive(what: &str, v: f64) -> Result<()> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(Error::InvalidInput(format!(
            "{what} must be positive and finite, got {v}"
        )))
    }
}

impl Camera {
    /// `Ok` when the camera's geometry describes one: positive finite focal lengths, a finite
    /// principal point and distortion, an orthonormal `rotation_body_camera` (to 1e-9) and a
    /// finite mount position. Otherwise the first thing wrong, naming the field.
    pub fn check_geometry(&self) -> Result<()> {
        positive("camera.fx", self.fx)?;
        positive("camera.fy", self.fy)?;
        let finite = |what: &str, values: &[f64]| {
            if values.iter().all(|v| v.is_finite()) {
                Ok(())
            } else {
                Err(Error::InvalidInput(format!(
                    "{what} must be finite, got {values:?}"
                )))
            }
        };
        finite("camera.cx, cy", &[self.cx, self.cy])?;
        finite("camera.distortion", &self.distortion)?;
        finite(
            "camera.position_body_camera",
            self.position_body_camera.as_slice(),
        )?;
        let r = self.rotation_body_camera.matrix();
        let off = (r.transpose() * r - Matrix3::identity()).abs().max();
        if !(off <= 1e-9 && (r.determinant() - 1.0).abs() <= 1e-9) {
            return Err(Error::InvalidInput(format!(
                "camera.rotation_body_camera must be a rotation (orthonormal, det +1), got {r}"
            )));
        }
        Ok(())
    }

    /// [`Camera::check_geometry`], and a positive frame rate, latency and exposure not
    /// negative, and a largest view angle in (0, π]: the first thing wrong, naming the field.
    pub fn check(&self) -> Result<()> {
        self.check_geometry()?;
        positive("camera.frame_rate", self.frame_rate)?;
        for (what, v) in [
            ("camera.latency", self.latency),
            ("camera.exposure", self.exposure),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::InvalidInput(format!(
                    "{what} must be finite and not negative, got {v}"
                )));
            }
        }
        if !(self.max_view_angle > 0.0 && self.max_view_angle <= std::f64::consts::PI) {
            return Err(Error::InvalidInput(format!(
                "camera.max_view_angle must be in (0, π], got {}",
                self.max_view_angle
            )));
        }
        Ok(())
    }
}

impl Robot {
    /// `Ok` when the airframe can fly: positive finite mass, arm, cable length and rotor
    /// coefficients, a symmetric positive definite inertia, `0 ≤ speed_min < speed_max`, a
    /// positive speed time constant, finite drag and attach point, and a camera that passes
    /// [`Camera::check`]. Otherwise the first thing wrong, naming the field.
    pub fn check(&self) -> Result<()> {
        positive("robot.mass", self.mass)?;
        positive("robot.arm_length", self.arm_length)?;
        positive("robot.cable_length", self.cable_length)?;
        positive(
            "robot.rotor.thrust_coefficient",
            self.rotor.thrust_coefficient,
        )?;
        positive(
            "robot.rotor.moment_coefficient",
            self.rotor.moment_coefficient,
        )?;
        positive("robot.rotor.time_constant", self.rotor.time_constant)?;
        positive("robot.rotor.speed_max", self.rotor.speed_max)?;
        if !(self.rotor.speed_min >= 0.0 && self.rotor.speed_min < self.rotor.speed_max) {
            return Err(Error::InvalidInput(format!(
                "robot.rotor.speed_min must be in [0, speed_max = {}), got {}",
                self.rotor.speed_max, self.rotor.speed_min
            )));
        }
        let j = &self.inertia;
        let symmetric = (j - j.transpose()).abs().max() <= 1e-12 * j.abs().max();
        if !(j.iter().all(|v| v.is_finite()) && symmetric && j.cholesky().is_some()) {
            return Err(Error::InvalidInput(format!(
                "robot.inertia must be symmetric positive definite, got {j}"
            )));
        }
        let finite = [
            self.gear_height,
            self.drag.linear,
            self.drag.quadratic,
            self.attach_point.x,
            self.attach_point.y,
            self.attach_point.z,
        ];
        if !finite.iter().all(|v| v.is_finite())
            || self.drag.linear < 0.0
            || self.drag.quadratic < 0.0
        {
            return Err(Error::InvalidInput(
                "robot.gear_height, drag (not negative) and attach_point must be finite".into(),
            ));
        }
        self.camera.check()
    }
}

#[cfg(test)]
mod tests {
    use crate::fixtures::robot;
    use nalgebra::{Rotation3, Vector3};

    /// A field's name and how to spoil it.
    type Spoil = (&'static str, fn(&mut super::Robot));

    #[test]
    fn the_papers_robot_passes_and_each_impossible_part_is_named() {
        assert!(robot(0).check().is_ok());
        let cases: [Spoil; 9] = [
            ("robot.mass", |r| r.mass = 0.0),
            ("robot.cable_length", |r| r.cable_length = f64::NAN),
            ("robot.rotor.speed_min", |r| {
                r.rotor.speed_min = r.rotor.speed_max
            }),
            ("robot.rotor.time_constant", |r| {
                r.rotor.time_constant = -0.01
            }),
            ("robot.inertia", |r| r.inertia[(0, 1)] = 1e-3),
            ("robot.inertia", |r| r.inertia[(2, 2)] = -1e-3),
            ("camera.fx", |r| r.camera.fx = -275.0),
            ("camera.rotation_body_camera", |r| {
                r.camera.rotation_body_camera =
                    Rotation3::from_matrix_unchecked(r.camera.rotation_body_camera.matrix() * 1.1);
            }),
            ("camera.frame_rate", |r| r.camera.frame_rate = 0.0),
        ];
        for (field, spoil) in cases {
            let mut r = robot(1);
            spoil(&mut r);
            let e = r.check().unwrap_err().to_string();
            assert!(e.contains(field), "{field}: {e}");
        }
        // The camera's geometry alone does not need a frame rate.
        let mut r = robot(2);
        r.camera.frame_rate = 0.0;
        r.camera.position_body_camera = Vector3::new(0.0, 0.0, 0.01);
        assert!(r.camera.check_geometry().is_ok());
    }
}

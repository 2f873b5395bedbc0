//! The resolved, validated team: payload, robots with their cables and cameras.

use nalgebra::{Matrix3, Matrix6, Rotation3, SMatrix, Vector3};

use super::spec::{Drag, Lens, Rotor};
use crate::math::hat;

/// The rigid payload.
#[derive(Debug, Clone, PartialEq)]
pub struct Payload {
    /// Mass m_L, kg.
    pub mass: f64,
    /// Inertia J_L about the centre of mass, in L, kg m² (symmetric positive definite).
    pub inertia: Matrix3<f64>,
    /// Air drag on the payload.
    pub drag: Drag,
    /// Points that touch the ground, in L, m.
    pub contact_points: Vec<Vector3<f64>>,
    /// Outer diameter of the tags at the attach points, m.
    pub tag_diameter: f64,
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
    pub rate: f64,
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

/// Payload and robots.
#[derive(Debug, Clone, PartialEq)]
pub struct Team {
    pub payload: Payload,
    pub robots: Vec<Robot>,
}

impl Team {
    /// Number of robots n.
    #[must_use]
    pub fn len(&self) -> usize {
        self.robots.len()
    }

    /// Whether the team has no robot (never true for a validated team).
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.robots.is_empty()
    }

    /// Height of the ground plane in I, m: the payload rests on it at the start with L = I, so
    /// it is the lowest of the payload's contact points.
    #[must_use]
    pub fn ground_height(&self) -> f64 {
        self.payload
            .contact_points
            .iter()
            .map(|c| c.z)
            .fold(f64::INFINITY, f64::min)
    }

    /// Payload plus robots, kg.
    #[must_use]
    pub fn total_mass(&self) -> f64 {
        self.payload.mass + self.robots.iter().map(|r| r.mass).sum::<f64>()
    }

    /// `P Pᵀ` of (10) for this team's attach points (see [`allocation_gram`]).
    #[must_use]
    pub fn allocation_gram(&self) -> Matrix6<f64> {
        let rho: Vec<Vector3<f64>> = self.robots.iter().map(|r| r.attach_point).collect();
        allocation_gram(&rho)
    }
}

/// `P Pᵀ` of (10), `P = [I₃ … I₃; ρ̂_1 … ρ̂_n]` (6 × 3n), accumulated block by block so that no
/// 6 × 3n matrix is formed. It is positive definite exactly when rank(P) = 6.
#[must_use]
pub fn allocation_gram(rho: &[Vector3<f64>]) -> Matrix6<f64> {
    let mut gram = Matrix6::zeros();
    for r in rho {
        let mut block = SMatrix::<f64, 6, 3>::zeros();
        block
            .fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&Matrix3::identity());
        block.fixed_view_mut::<3, 3>(3, 0).copy_from(&hat(r));
        gram += block * block.transpose();
    }
    gram
}

//! The resolved, validated team: payload, robots with their cables and cameras.

use nalgebra::{Matrix3, Matrix6, Vector3};

use super::{allocation_gram, Drag, Robot};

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

//! The maximal-coordinate model: payload and robots are free rigid bodies; each cable is a
//! unilateral distance constraint `‖x_k − p_k‖ ≤ l_k` between the robot's centre of mass and its
//! attach point; the ground is a unilateral constraint on the payload's contact points and on
//! each robot's landing gear. Constraint forces are the multipliers of a complementarity
//! problem (a cable pulls, never pushes; the ground pushes, never pulls).
//!
//! Every constraint is a row with a gap `g ≥ 0` (cable: `l − d`; contact: height above the
//! ground), a Jacobian `ġ = J V` over the payload's linear and angular velocity and one robot's
//! linear velocity, and the velocity-product term `J̇ V` of `g̈ = J V̇ + J̇ V`. The rows feed both
//! the acceleration-level problem of [`taut_accelerations_maximal`] (exact tensions) and the
//! velocity-level time step of the simulator.

use nalgebra::{Matrix3, UnitQuaternion, Vector3};

use super::lcp::Lcp;
use crate::error::{Error, Result};
use crate::model::Team;

/// Position, velocity, attitude and angular velocity of one rigid body.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyState {
    /// Centre of mass in I, m.
    pub position: Vector3<f64>,
    /// Velocity of the centre of mass in I, m/s.
    pub velocity: Vector3<f64>,
    /// Body-to-world rotation.
    pub orientation: UnitQuaternion<f64>,
    /// Angular velocity in the body frame, rad/s.
    pub angular_velocity: Vector3<f64>,
}

impl BodyState {
    /// At rest at `position`, level.
    #[must_use]
    pub fn at_rest(position: Vector3<f64>) -> Self {
        Self {
            position,
            velocity: Vector3::zeros(),
            orientation: UnitQuaternion::identity(),
            angular_velocity: Vector3::zeros(),
        }
    }

    /// Whether every number is finite; else which quantity is not.
    #[must_use]
    pub fn non_finite(&self) -> Option<&'static str> {
        // Rates first: a blow-up starts in a rate and reaches the pose in the same step.
        if !self.velocity.iter().all(|v| v.is_finite()) {
            Some("velocity")
        } else if !self.angular_velocity.iter().all(|v| v.is_finite()) {
            Some("angular velocity")
        } else if !self.position.iter().all(|v| v.is_finite()) {
            Some("position")
        } else if !self.orientation.coords.iter().all(|v| v.is_finite()) {
            Some("orientation")
        } else {
            None
        }
    }
}

/// One robot: its rigid body and its rotor speeds (rad/s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotState {
    pub body: BodyState,
    pub rotor_speeds: [f64; 4],
}

/// The whole team at one instant.
#[derive(Debug, PartialEq)]
pub struct TeamState {
    /// Simulated time, s.
    pub time: f64,
    pub payload: BodyState,
    pub robots: Vec<RobotState>,
}

impl Clone for TeamState {
    fn clone(&self) -> Self {
        Self {
            time: self.time,
            payload: self.payload,
            robots: self.robots.clone(),
        }
    }

    /// Reuses the robots' buffer: copying a state of the same team allocates nothing.
    fn clone_from(&mut self, source: &Self) {
        self.time = source.time;
        self.payload = source.payload;
        self.robots.clone_from(&source.robots);
    }
}

/// What a constraint row ties together.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ConstraintKind {
    /// Cable k.
    Cable(usize),
    /// Payload contact point i on the ground.
    PayloadContact(usize),
    /// Robot k's landing gear on the ground.
    RobotContact(usize),
}

/// Marks a row that involves no robot.
pub(crate) const NO_ROBOT: usize = usize::MAX;

/// One unilateral constraint at the current configuration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Row {
    pub kind: ConstraintKind,
    /// ∂ġ/∂v_L (I).
    pub payload_linear: Vector3<f64>,
    /// ∂ġ/∂Ω_L (L).
    pub payload_angular: Vector3<f64>,
    /// J_L⁻¹ ∂ġ/∂Ω_L: the payload's change of angular velocity per unit impulse of this row.
    pub payload_angular_response: Vector3<f64>,
    /// The robot in the row, or [`NO_ROBOT`].
    pub robot: usize,
    /// ∂ġ/∂v_k (I).
    pub robot_linear: Vector3<f64>,
    /// g, m (≥ 0 when satisfied).
    pub gap: f64,
    /// ġ = J V at the velocities the row was made with, m/s.
    pub rate: f64,
    /// J̇ V: the part of g̈ that comes from velocities, m/s².
    pub velocity_term: f64,
    /// How strongly `velocity_term` depends on the velocities: it is about `s²/L` for a
    /// relative speed `s` of the row's points across it and a lever `L`; these are s² (m²/s²)
    /// and L (m).
    pub curvature_speed_sq: f64,
    pub curvature_length: f64,
}

/// Inverse masses and inertias, computed once per team.
#[derive(Debug, Clone)]
pub(crate) struct InverseMass {
    pub payload_mass: f64,
    pub payload_inertia: Matrix3<f64>,
    pub robot_mass: Vec<f64>,
    pub robot_inertia: Vec<Matrix3<f64>>,
}

impl InverseMass {
    pub fn new(team: &Team) -> Result<Self> {
        let invert = |m: &Matrix3<f64>| {
            m.try_inverse()
                .ok_or_else(|| Error::InvalidInput("an inertia is not invertible".into()))
        };
        Ok(Self {
            payload_mass: 1.0 / team.payload.mass,
            payload_inertia: invert(&team.payload.inertia)?,
            robot_mass: team.robots.iter().map(|r| 1.0 / r.mass).collect(),
            robot_inertia: team
                .robots
                .iter()
                .map(|r| invert(&r.inertia))
                .collect::<Result<_>>()?,
        })
    }

    /// `J_a M⁻¹ J_bᵀ`: the change of row a's rate per unit impulse of row b.
    #[inline]
    pub fn coupling(&self, a: &Row, b: &Row) -> f64 {
        let mut v = self.payload_mass * a.payload_linear.dot(&b.payload_linear)
            + a.payload_angular.dot(&b.payload_angular_response);
        if a.robot != NO_ROBOT && a.robot == b.robot {
            v += self.robot_mass[a.robot] * a.robot_linear.dot(&b.robot_linear);
        }
        v
    }
}

/// The payload's attitude as a matrix, and its inverse inertia, shared by the rows of a step.
#[derive(Debug, Clone, Copy)]
pub(crate) struct PayloadFrame {
    pub rotation: Matrix3<f64>,
    pub inv_inertia: Matrix3<f64>,
}

impl PayloadFrame {
    pub fn new(payload: &BodyState, inv: &InverseMass) -> Self {
        Self {
            rotation: *payload.orientation.to_rotation_matrix().matrix(),
            inv_inertia: inv.payload_inertia,
        }
    }
}

/// The row of cable k: gap `l_k − ‖p_k − x_k‖`, `ġ = −ξ·(ṗ_k − ẋ_k)`.
#[inline(always)]
pub(crate) fn cable_row(
    team: &Team,
    k: usize,
    payload: &BodyState,
    frame: &PayloadFrame,
    robot: &BodyState,
) -> Row {
    let spec = &team.robots[k];
    let r_l = &frame.rotation;
    let rho = &spec.attach_point;
    let attach = payload.position + r_l * rho;
    let offset = attach - robot.position;
    let d = offset.norm();
    // ξ from robot to attach point; a cable of zero length has no direction: take −e3.
    let inv_d = if d > 1e-12 { 1.0 / d } else { 0.0 };
    let xi = if d > 1e-12 {
        offset * inv_d
    } else {
        -Vector3::z()
    };
    let omega = &payload.angular_velocity;
    let omega_rho = omega.cross(rho);
    let attach_velocity = payload.velocity + r_l * omega_rho;
    let rel = attach_velocity - robot.velocity;
    let along = xi.dot(&rel);
    let perp_sq = (rel.norm_squared() - along * along).max(0.0);
    let centripetal = r_l * omega.cross(&omega_rho);
    let payload_angular = -rho.cross(&r_l.tr_mul(&xi));
    Row {
        kind: ConstraintKind::Cable(k),
        payload_linear: -xi,
        payload_angular,
        payload_angular_response: frame.inv_inertia * payload_angular,
        robot: k,
        robot_linear: xi,
        gap: spec.cable_length - d,
        rate: -along,
        // g̈ = −d̈, d̈ = ξ·r̈ + (‖ṙ‖² − (ξ·ṙ)²)/d
        velocity_term: -(xi.dot(&centripetal) + perp_sq * inv_d),
        curvature_speed_sq: perp_sq + omega.norm_squared() * rho.norm_squared(),
        curvature_length: d.min(spec.cable_length).max(1e-3),
    }
}

/// The row of payload contact point i on the ground at height `ground`.
pub(crate) fn payload_contact_row(
    team: &Team,
    i: usize,
    payload: &BodyState,
    frame: &PayloadFrame,
    ground: f64,
) -> Row {
    let c = &team.payload.contact_points[i];
    let r_l = &frame.rotation;
    let omega = &payload.angular_velocity;
    let e3_body = Vector3::new(r_l[(2, 0)], r_l[(2, 1)], r_l[(2, 2)]);
    let payload_angular = c.cross(&e3_body);
    Row {
        kind: ConstraintKind::PayloadContact(i),
        payload_linear: Vector3::z(),
        payload_angular,
        payload_angular_response: frame.inv_inertia * payload_angular,
        robot: NO_ROBOT,
        robot_linear: Vector3::zeros(),
        gap: payload.position.z + e3_body.dot(c) - ground,
        rate: payload.velocity.z + e3_body.dot(&omega.cross(c)),
        velocity_term: e3_body.dot(&omega.cross(&omega.cross(c))),
        curvature_speed_sq: omega.norm_squared() * c.norm_squared(),
        curvature_length: c.norm().max(1e-3),
    }
}

/// The row of robot k's landing gear on the ground at height `ground`.
pub(crate) fn robot_contact_row(team: &Team, k: usize, robot: &BodyState, ground: f64) -> Row {
    Row {
        kind: ConstraintKind::RobotContact(k),
        payload_linear: Vector3::zeros(),
        payload_angular: Vector3::zeros(),
        payload_angular_response: Vector3::zeros(),
        robot: k,
        robot_linear: Vector3::z(),
        gap: robot.position.z - team.robots[k].gear_height - ground,
        rate: robot.velocity.z,
        velocity_term: 0.0,
        curvature_speed_sq: 0.0,
        curvature_length: 1.0,
    }
}

/// Accelerations of the maximal-coordinate model.
#[derive(Debug, Clone, PartialEq)]
pub struct MaximalAccelerations {
    /// ẍ_L in I, m/s².
    pub payload_acceleration: Vector3<f64>,
    /// Ω̇_L in L, rad/s².
    pub payload_angular_acceleration: Vector3<f64>,
    /// ẍ_k in I, m/s².
    pub robot_accelerations: Vec<Vector3<f64>>,
    /// Cable tensions T_k ≥ 0, N.
    pub tensions: Vec<f64>,
}

/// Accelerations of the maximal-coordinate model with every cable at its length (`|g| ≤ 1e-9`
/// m and not separating), no ground, and external forces `robot_forces[k]` on each robot
/// (thrust and anything else, in I, N; gravity added here). The tensions solve the
/// acceleration-level complementarity problem `g̈ ≥ 0 ⊥ T ≥ 0`, so a cable whose tension would be
/// negative goes slack. Robots' attitudes do not matter: cables are tied at centres of mass.
pub fn taut_accelerations_maximal(
    team: &Team,
    gravity: f64,
    payload: &BodyState,
    robots: &[RobotState],
    robot_forces: &[Vector3<f64>],
) -> Result<MaximalAccelerations> {
    let n = team.len();
    if robots.len() != n || robot_forces.len() != n {
        return Err(Error::InvalidInput(format!(
            "{} robot states and {} forces for a team of {n}",
            robots.len(),
            robot_forces.len()
        )));
    }
    let inv = InverseMass::new(team)?;
    let frame = PayloadFrame::new(payload, &inv);
    let rows: Vec<Row> = (0..n)
        .map(|k| cable_row(team, k, payload, &frame, &robots[k].body))
        .collect();
    if let Some(row) = rows
        .iter()
        .find(|r| r.gap.abs() > 1e-9 || r.rate.abs() > 1e-9)
    {
        return Err(Error::InvalidInput(format!(
            "cable {:?} is not taut: gap {:.3e} m, rate {:.3e} m/s",
            row.kind, row.gap, row.rate
        )));
    }
    // Free accelerations: gravity and the given forces; the payload's gyroscopic term.
    let g = Vector3::z() * gravity;
    let a_l = -g;
    let j_l = &team.payload.inertia;
    let w = &payload.angular_velocity;
    let alpha_l = -(inv.payload_inertia * w.cross(&(j_l * w)));
    let a_r: Vec<Vector3<f64>> = (0..n)
        .map(|k| robot_forces[k] * inv.robot_mass[k] - g)
        .collect();
    // g̈_free = J A_free + J̇ V; K = J M⁻¹ Jᵀ.
    let mut k_mat = vec![0.0; n * n];
    let mut q = vec![0.0; n];
    for (i, row) in rows.iter().enumerate() {
        q[i] = row.payload_linear.dot(&a_l)
            + row.payload_angular.dot(&alpha_l)
            + row.robot_linear.dot(&a_r[row.robot])
            + row.velocity_term;
        for (j, other) in rows.iter().enumerate() {
            k_mat[i * n + j] = inv.coupling(row, other);
        }
    }
    let mut tension = vec![0.0; n];
    let mut active = vec![true; n];
    Lcp::with_capacity(n)
        .solve(&k_mat, n, &q, &mut tension, &mut active)
        .map_err(|e| Error::InvalidInput(format!("the tension problem has no solution: {e:?}")))?;
    let mut payload_acceleration = a_l;
    let mut payload_angular_acceleration = alpha_l;
    let mut robot_accelerations = a_r;
    for (row, t) in rows.iter().zip(&tension) {
        payload_acceleration += row.payload_linear * (t * inv.payload_mass);
        payload_angular_acceleration += row.payload_angular_response * *t;
        robot_accelerations[row.robot] += row.robot_linear * (t * inv.robot_mass[row.robot]);
    }
    Ok(MaximalAccelerations {
        payload_acceleration,
        payload_angular_acceleration,
        robot_accelerations,
        tensions: tension,
    })
}

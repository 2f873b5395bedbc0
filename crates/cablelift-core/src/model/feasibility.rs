//! Whether a team can fly its plan: the thrust each robot needs along the planned references.
//!
//! Along the payload's references from the lift to the landing (what the mission asks when no
//! robot lands early), the payload controller's feed-forward gives the wrench the cables must
//! apply — `F = m_L (a + g e3)` and `M = J_L Ω̇_d + Ω_d × J_L Ω_d` with every error zero —, the
//! team's allocation (9)–(10) shares it into cable forces μ_k (within the cable cone when the
//! scenario asks for one), and robot k, moving with its attach point, needs the thrust
//! `u_k = m_k (a_k + g e3) + μ_k`, where `a_k = a + R_L (Ω̇ × ρ_k + Ω × (Ω × ρ_k))` is its attach
//! point's acceleration. The share `‖u_k‖ / (4 k_f ω_max²)` at its peak over the trajectory is
//! what a scenario's `safety.max_thrust_fraction` bounds: beyond it the rotors have no margin
//! left for control, wind or the swing of the cables over a trajectory that lasts. The lift,
//! transfer and landing are short segments that a team can ride out at the rotors' limit; only
//! a segment that needs more than the whole thrust is refused. The swing itself, drag and the
//! controller's corrections come on top, so a plan near the limit can still fail.
//!
//! The references are sampled every [`SAMPLE_PERIOD`] (and at fifty points at least over each
//! short segment), not at the control rate: they are sinusoids and minimum-snap
//! polynomials whose accelerations change over tenths of a second at least, so the peak is
//! missed by well under one per cent of the acceleration's share.

use nalgebra::{Rotation3, Vector3};

use crate::agent::{Mission, Phase};
use crate::control::{Allocation, PayloadController, PayloadPose, PayloadTarget};
use crate::error::Result;
use crate::model::Scenario;

/// The highest share of its maximum thrust, ‖u_k‖ / (4 k_f ω_max²), one robot needs along the
/// plan.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ThrustDemand {
    /// Robot index (from 0).
    pub robot: usize,
    /// Over the trajectory (the `Fly` phase).
    pub trajectory: Peak,
    /// Over the lift, transfer and landing.
    pub segments: Peak,
    /// At hover with the payload at rest, for comparison.
    pub hover: f64,
}

/// A peak share and where it comes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Peak {
    pub fraction: f64,
    /// s after the start of the lift.
    pub time: f64,
    pub phase: Phase,
}

/// The lowest the plan takes the payload's contact points above the ground during the
/// transfer and the trajectory, where it must fly clear, and where.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Clearance {
    /// m above the ground.
    pub height: f64,
    /// s after the start of the lift, and the phase.
    pub time: f64,
    pub phase: Phase,
}

/// What the plan asks of the team: each robot's thrust, and the payload's clearance.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanReport {
    pub demands: Vec<ThrustDemand>,
    /// `None` when the plan has no transfer or trajectory to examine (or no ground).
    pub clearance: Option<Clearance>,
}

/// Time between two samples of the plan, s.
pub const SAMPLE_PERIOD: f64 = 0.02;

/// Each robot's peak thrust share along the scenario's plan, and the payload's lowest
/// clearance above the ground in the transfer and the trajectory, sampled every
/// [`SAMPLE_PERIOD`] (and fifty times at least over each short segment).
pub fn examine(scenario: &Scenario) -> Result<PlanReport> {
    let team = &scenario.team;
    let g = scenario.physics.gravity;
    let rho: Vec<Vector3<f64>> = team.robots.iter().map(|r| r.attach_point).collect();
    let allocation = Allocation::new(&rho)?;
    let mut controller = PayloadController::new(
        &scenario.gains.payload,
        team.payload.mass,
        team.payload.inertia,
        g,
    );
    let n = team.len();
    let mut mu = vec![Vector3::zeros(); n];
    let mut work = vec![Vector3::zeros(); 3 * n];
    let hover = {
        let force = Vector3::z() * (team.payload.mass * g);
        allocation.distribute(
            &rho,
            &Rotation3::identity(),
            &force,
            &Vector3::zeros(),
            &mut mu,
        );
        team.robots
            .iter()
            .zip(&mu)
            .map(|(r, m)| (Vector3::z() * (r.mass * g) + m).norm() / r.max_thrust())
            .collect::<Vec<_>>()
    };
    let none = Peak {
        fraction: 0.0,
        time: 0.0,
        phase: Phase::Lift,
    };
    let mut peaks: Vec<ThrustDemand> = hover
        .iter()
        .enumerate()
        .map(|(robot, &h)| ThrustDemand {
            robot,
            trajectory: none,
            segments: none,
            hover: h,
        })
        .collect();
    let dt = SAMPLE_PERIOD;
    let ground = team.ground_height();
    let mut clearance: Option<Clearance> = None;
    let horizon = crate::agent::planned_duration(&scenario.phases, &scenario.trajectory);
    for sample in Mission::planned(&scenario.phases, &scenario.trajectory, dt, horizon) {
        let (r_l, omega, alpha) = sample.attitude;
        let reference = &sample.reference;
        let pose = PayloadPose {
            position: reference.position,
            velocity: reference.velocity,
            attitude: r_l,
            angular_velocity: omega,
        };
        let target = PayloadTarget {
            position: reference.position,
            velocity: reference.velocity,
            acceleration: reference.acceleration,
            attitude: r_l,
            angular_velocity: omega,
            angular_acceleration: alpha,
        };
        if scenario.physics.ground && matches!(sample.phase, Phase::Transfer | Phase::Fly) {
            let height = team
                .payload
                .contact_points
                .iter()
                .map(|c| (reference.position + r_l * c).z - ground)
                .fold(f64::INFINITY, f64::min);
            if clearance.is_none_or(|c| height < c.height) {
                clearance = Some(Clearance {
                    height,
                    time: sample.time,
                    phase: sample.phase,
                });
            }
        }
        controller.reset();
        let cmd = controller.update(&pose, &target, dt);
        match scenario.gains.allocation.max_cable_angle {
            Some(angle) => {
                allocation.distribute_within_angle(
                    &rho,
                    &r_l,
                    &cmd.force,
                    &cmd.moment,
                    angle,
                    &mut mu,
                    &mut work,
                );
            }
            None => allocation.distribute(&rho, &r_l, &cmd.force, &cmd.moment, &mut mu),
        }
        for (k, robot) in team.robots.iter().enumerate() {
            let arm = r_l * robot.attach_point;
            let w = r_l * omega;
            let attach_acceleration =
                reference.acceleration + (r_l * alpha).cross(&arm) + w.cross(&w.cross(&arm));
            let u = (attach_acceleration + Vector3::z() * g) * robot.mass + mu[k];
            let fraction = u.norm() / robot.max_thrust();
            let peak = if sample.phase == Phase::Fly {
                &mut peaks[k].trajectory
            } else {
                &mut peaks[k].segments
            };
            if fraction > peak.fraction {
                *peak = Peak {
                    fraction,
                    time: sample.time,
                    phase: sample.phase,
                };
            }
        }
    }
    Ok(PlanReport {
        demands: peaks,
        clearance,
    })
}

//! What a robot is told before it flies: its airframe, its cable, the team's attach geometry,
//! the payload it carries, its gains and filter tuning, and the noise it assumes of its own
//! sensors. An [`super::Agent`] is built from this alone; it never sees the world it flies in.
//!
//! A simulated flight builds each robot's configuration from its scenario
//! (`cablelift_core::model::Scenario::agent_config`): the world's parameters where the scenario says
//! nothing else, its `[belief]` section where it does.

use nalgebra::{Matrix3, Vector3};

use crate::config::{Drag, Estimation, Gains, Phases, Robot, StateSource, Trajectory};
use crate::error::{Error, Result};

/// The sensor noise a robot's filters assume, 1σ: its belief, which may differ from what its
/// sensors do.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AssumedNoise {
    /// Tag centre noise in the image, px.
    pub pixel: f64,
    /// VIO position white noise, m.
    pub vio_position: f64,
    /// VIO velocity white noise, m/s.
    pub vio_velocity: f64,
    /// VIO position drift, as the fraction of the distance travelled that its RMS reaches at
    /// `vio_drift_scale` (a random walk in distance).
    pub vio_drift_per_distance: f64,
    /// Distance at which the drift's RMS is `vio_drift_per_distance` of it, m.
    pub vio_drift_scale: f64,
    /// VIO yaw drift, random-walk density, rad/√s.
    pub vio_yaw_drift: f64,
}

impl AssumedNoise {
    /// Each 1σ by its key name, for checks: all must be finite and not negative, and
    /// `vio_drift_scale` (a distance) positive.
    #[must_use]
    pub fn entries(&self) -> [(&'static str, f64); 6] {
        [
            ("pixel", self.pixel),
            ("vio_position", self.vio_position),
            ("vio_velocity", self.vio_velocity),
            ("vio_drift_per_distance", self.vio_drift_per_distance),
            ("vio_drift_scale", self.vio_drift_scale),
            ("vio_yaw_drift", self.vio_yaw_drift),
        ]
    }
}

/// The payload as a robot is told it is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AssumedPayload {
    /// Mass m_L, kg.
    pub mass: f64,
    /// Inertia J_L about the centre of mass, in L, kg m².
    pub inertia: Matrix3<f64>,
    /// Air drag on the payload.
    pub drag: Drag,
}

/// Everything one robot's on-board stack is told.
#[derive(Debug, Clone, PartialEq)]
pub struct AgentConfig {
    /// The robot's index in the team (0-based).
    pub id: usize,
    /// Its airframe, rotors, camera, cable and attach point (ρ_k in L, from the payload's
    /// centre of mass).
    pub robot: Robot,
    /// Every robot's attach point ρ_j in L, m (the robot's own among them).
    pub attach_points: Vec<Vector3<f64>>,
    /// Every robot's cable length l_j, m.
    pub cable_lengths: Vec<f64>,
    /// Every robot's camera rate, Hz (how long a shared attach point's cable error lasts).
    pub camera_rates: Vec<f64>,
    /// The payload.
    pub payload: AssumedPayload,
    /// Gravity, m/s².
    pub gravity: f64,
    /// Rate of the IMU and VIO readings (the cable EKF's process update), Hz.
    pub imu_rate: f64,
    /// Rate of the control steps, Hz.
    pub control_rate: f64,
    /// Controller gains.
    pub gains: Gains,
    /// Filter tuning.
    pub estimation: Estimation,
    /// The noise the filters assume of the sensors.
    pub noise: AssumedNoise,
    /// Where the controllers read the state from: the robot's own estimates, or (developing
    /// controllers apart from estimation) a true state the caller hands [`super::Agent::control`].
    pub state: StateSource,
    /// The mission's phases.
    pub phases: Phases,
    /// The payload's trajectory.
    pub trajectory: Trajectory,
}

impl AgentConfig {
    /// The number of robots in the team.
    #[must_use]
    pub fn team_size(&self) -> usize {
        self.attach_points.len()
    }

    /// `Ok` when the configuration describes one robot of a team: its index inside the team,
    /// an airframe that passes [`crate::config::Robot::check`], a trajectory with a reference
    /// (two waypoints at least, a positive period), one attach point, cable length and camera
    /// rate per robot, positive rates and payload mass, non-negative noise. Otherwise the first
    /// thing wrong, naming the field.
    pub fn check(&self) -> Result<()> {
        let n = self.attach_points.len();
        let invalid = |what: String| Err(Error::InvalidInput(format!("agent config: {what}")));
        if n == 0 {
            return invalid("the team has no robot (attach_points is empty)".into());
        }
        self.robot.check().or_else(|e| invalid(e.to_string()))?;
        // The mission's reference must exist; a simulated scenario checks the rest of the plan.
        match &self.trajectory {
            Trajectory::Waypoints(w) if w.points.len() < 2 || w.times().is_none() => {
                return invalid(
                    "trajectory: waypoints need two points at least, and durations or a speed"
                        .into(),
                );
            }
            Trajectory::Circle(c) if !(c.period.is_finite() && c.period > 0.0) => {
                return invalid(format!(
                    "trajectory.period must be positive, got {}",
                    c.period
                ));
            }
            Trajectory::Lissajous(l) if !(l.period.is_finite() && l.period > 0.0) => {
                return invalid(format!(
                    "trajectory.period must be positive, got {}",
                    l.period
                ));
            }
            _ => {}
        }
        if self.id >= n {
            return invalid(format!("no robot {} in a team of {n}", self.id));
        }
        for (what, len) in [
            ("cable_lengths", self.cable_lengths.len()),
            ("camera_rates", self.camera_rates.len()),
        ] {
            if len != n {
                return invalid(format!("{what} has {len} entries for {n} robots"));
            }
        }
        let positive = [
            ("gravity", self.gravity),
            ("imu_rate", self.imu_rate),
            ("control_rate", self.control_rate),
            ("payload.mass", self.payload.mass),
        ];
        let lengths = self.cable_lengths.iter().map(|l| ("cable_lengths[*]", *l));
        let rates = self.camera_rates.iter().map(|r| ("camera_rates[*]", *r));
        for (what, v) in positive.into_iter().chain(lengths).chain(rates) {
            if !(v.is_finite() && v > 0.0) {
                return invalid(format!("{what} must be positive and finite, got {v}"));
            }
        }
        for (what, v) in self.noise.entries() {
            let ok = v.is_finite() && (v > 0.0 || (v == 0.0 && what != "vio_drift_scale"));
            if !ok {
                return invalid(format!(
                    "noise.{what} must be finite and {}, got {v}",
                    if what == "vio_drift_scale" {
                        "positive"
                    } else {
                        "not negative"
                    }
                ));
            }
        }
        if self.attach_points[self.id] != self.robot.attach_point
            || self.cable_lengths[self.id] != self.robot.cable_length
            || self.camera_rates[self.id] != self.robot.camera.frame_rate
        {
            return invalid(format!(
                "robot {}'s own attach point, cable length or camera rate differs from the \
                 team's entry",
                self.id
            ));
        }
        Ok(())
    }
}

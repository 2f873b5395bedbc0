//! The payload as one robot's stack estimates it from the whole team: its payload ESKF
//! (21)–(24), started at the lift, fed each control step with the pose (18)–(20) and the rigid
//! velocity of the attach points the robot knows, its own and those the others sent, each
//! moved on to now, with their covariances (24) and the VIO drift they carry.

use nalgebra::{Matrix3, Matrix6, UnitQuaternion, Vector3};

use super::{AssumedNoise, Message, SharedPoint};
use crate::config::{Estimation, PoseMethodSpec, Tuning};
use crate::error::{Error, Result};
use crate::estimation::{
    payload_pose, pose_covariance, rigid_velocity, PayloadEskf, PayloadState, PoseMethod,
};

/// 1σ per second of age on the velocity of a shared attach point extrapolated to now, m/s.
const MESSAGE_AGE_SPEED: f64 = 0.1;
/// Speed below which the VIO drift of a hovering robot is still counted, m/s.
const DRIFT_SPEED_FLOOR: f64 = 0.05;

/// One robot's estimate of the payload from the team's attach points.
#[derive(Debug, Clone)]
pub(super) struct CooperativeEstimate {
    /// The robot's index.
    id: usize,
    /// Every robot's attach point ρ_j, in L, m.
    rho: Vec<Vector3<f64>>,
    /// Every robot's camera period over the control period: the control steps that see one
    /// detection's cable error.
    steps_per_frame: Vec<f64>,
    estimation: Estimation,
    noise: AssumedNoise,
    control_dt: f64,
    eskf: Option<PayloadEskf>,
    /// The step's attach points and what goes with them (kept to allocate nothing per step).
    points: Vec<Vector3<f64>>,
    point_rho: Vec<Vector3<f64>>,
    point_cov: Vec<Matrix3<f64>>,
    point_velocity: Vec<Vector3<f64>>,
    velocity_cov: Vec<Matrix3<f64>>,
    /// The lasting (cable) part of each point's velocity covariance, with
    /// `velocity_correlation = "auto"`.
    lasting_cov: Vec<Matrix3<f64>>,
    drift_cov: Vec<Matrix3<f64>>,
}

impl CooperativeEstimate {
    /// For robot `id` of a team with attach points `rho` whose cameras run at `camera_rates`
    /// (Hz), controlled at `control_rate` (Hz), with the filter tuning and assumed noise the
    /// robot is told.
    pub(super) fn new(
        id: usize,
        rho: &[Vector3<f64>],
        camera_rates: &[f64],
        control_rate: f64,
        estimation: &Estimation,
        noise: AssumedNoise,
    ) -> Self {
        let n = rho.len();
        Self {
            id,
            rho: rho.to_vec(),
            steps_per_frame: camera_rates
                .iter()
                .map(|rate| (control_rate / rate).max(1.0))
                .collect(),
            estimation: estimation.clone(),
            noise,
            control_dt: 1.0 / control_rate,
            eskf: None,
            points: Vec::with_capacity(n),
            point_rho: Vec::with_capacity(n),
            point_cov: Vec::with_capacity(n),
            point_velocity: Vec::with_capacity(n),
            velocity_cov: Vec::with_capacity(n),
            lasting_cov: Vec::with_capacity(n),
            drift_cov: Vec::with_capacity(n),
        }
    }

    /// Starts (or starts again) the filter at `t` (the robot's clock, s) from the plan's start:
    /// the payload at rest at the origin, L = I.
    pub(super) fn start(&mut self, t: f64) -> Result<()> {
        let start = PayloadState {
            position: Vector3::zeros(),
            attitude: UnitQuaternion::identity(),
            velocity: Vector3::zeros(),
            angular_velocity: Vector3::zeros(),
        };
        let mut eskf = PayloadEskf::new(
            t,
            &start,
            [0.005, 0.01, 0.01, 0.02],
            &self.estimation.payload,
        )?;
        // The mean of the n robots' heading random walks (σ_ψ² per second each) turns the pose
        // and the velocities they share about the payload's start; it has drifted since the
        // robots' VIOs started (their clocks' zero).
        let growth = if self.estimation.payload.drift_states {
            self.noise.vio_yaw_drift.powi(2) / self.rho.len() as f64
        } else {
            0.0
        };
        eskf.set_heading_drift(growth, &Vector3::zeros(), growth * t.max(0.0))?;
        self.eskf = Some(eskf);
        Ok(())
    }

    /// The filter, once started.
    pub(super) fn filter(&self) -> Option<&PayloadEskf> {
        self.eskf.as_ref()
    }

    /// The estimate, once started.
    pub(super) fn state(&self) -> Option<&PayloadState> {
        self.eskf.as_ref().map(PayloadEskf::state)
    }

    /// One control step at `t` (the robot's clock, s): predict with the payload's expected
    /// acceleration `expected` (linear in I, angular in L, as the last command asked for),
    /// then fuse the pose and velocity of the attach points known now: the robot's own,
    /// `own_point`, and the fresh ones among the messages `received` (by sender). Returns the
    /// estimate after the step, `None` before [`CooperativeEstimate::start`].
    pub(super) fn step(
        &mut self,
        t: f64,
        own_point: SharedPoint,
        received: &[Option<Message>],
        expected: &(Vector3<f64>, Vector3<f64>),
    ) -> Result<Option<PayloadState>> {
        let Some(state) = self.eskf.as_ref().map(|f| *f.state()) else {
            return Ok(None);
        };
        let timeout = self.estimation.payload.message_timeout;
        self.points.clear();
        self.point_rho.clear();
        self.point_cov.clear();
        self.drift_cov.clear();
        let r_l = state.attitude.to_rotation_matrix();
        let n = &self.noise;
        let speed = state.velocity.norm().max(DRIFT_SPEED_FLOOR);
        let accel = expected.0;
        self.point_velocity.clear();
        self.velocity_cov.clear();
        self.lasting_cov.clear();
        // The frames of the robots whose points are fused, summed, for the lasting error's
        // correlation time.
        let mut frames = 0.0;
        for (j, message) in received.iter().enumerate().take(self.rho.len()) {
            let entry = if j == self.id {
                Some(own_point)
            } else {
                message.and_then(|m| {
                    let age = t - m.stamp;
                    let point = m.attach?;
                    (age <= timeout).then(|| {
                        // Moved on to now with its own velocity and the payload's commanded
                        // acceleration (the attach point's, but for the payload's turning).
                        let age = age.max(0.0);
                        let spread = MESSAGE_AGE_SPEED * age;
                        SharedPoint {
                            position: point.position
                                + point.velocity * age
                                + accel * (0.5 * age * age),
                            position_covariance: point.position_covariance
                                + Matrix3::identity() * (spread * spread),
                            velocity: point.velocity + accel * age,
                            ..point
                        }
                    })
                })
            };
            if let Some(point) = entry {
                let p = point.position;
                self.points.push(p);
                self.point_rho.push(self.rho[j]);
                let steps = self.steps_per_frame[j];
                let counted =
                    |tuning: Tuning, total: Matrix3<f64>, cable: Matrix3<f64>| match tuning {
                        Tuning::Fixed(factor) => total * factor,
                        Tuning::Auto => total + cable * (steps - 1.0),
                    };
                let e = &self.estimation.payload;
                self.point_cov.push(counted(
                    e.correlation,
                    point.position_covariance,
                    point.cable_position_covariance,
                ));
                self.point_velocity.push(point.velocity);
                // The velocity's cable part `l² P_ξ̇` holds from one of the robot's detections
                // to the next: with "auto" it is the payload filter's lasting error state (its
                // correlation time from the frame, below), and the VIO's white noise is the
                // measurement's own. A number inflates the whole covariance instead.
                match e.velocity_correlation {
                    Tuning::Fixed(factor) => {
                        self.velocity_cov.push(point.velocity_covariance * factor);
                        self.lasting_cov.push(Matrix3::zeros());
                    }
                    Tuning::Auto => {
                        self.velocity_cov
                            .push(point.velocity_covariance - point.cable_velocity_covariance);
                        self.lasting_cov.push(point.cable_velocity_covariance);
                    }
                }
                frames += steps * self.control_dt;
                // Drift per second of this robot's VIO: its random walk in distance, and its
                // yaw error turning its frame about its start.
                // The robots' mean heading error is a state of the filter's own (ψ̄), so only
                // each heading's departure from the mean, (1 − 1/n) of its variance, is left
                // to the bias.
                let reach = (p - self.rho[j]).xy().norm() + self.rho[j].xy().norm();
                let own_share = 1.0 - 1.0 / self.rho.len() as f64;
                let rate = if e.drift_states {
                    n.vio_drift_per_distance.powi(2) * n.vio_drift_scale / 3.0 * speed
                        + (n.vio_yaw_drift * reach).powi(2) * own_share
                } else {
                    0.0
                };
                self.drift_cov.push(Matrix3::identity() * rate);
            }
        }
        let growth =
            pose_covariance(&self.point_rho, &r_l, &self.drift_cov).unwrap_or_else(Matrix6::zeros);
        let eskf = self.eskf.as_mut().expect("checked above");
        eskf.predict(t, expected, &growth)?;
        let method = match self.estimation.pose {
            PoseMethodSpec::Svd => PoseMethod::Svd,
            PoseMethodSpec::Kabsch => PoseMethod::Kabsch,
        };
        // (19) names points 1 and 3: with the paper's method they must be among those known.
        let complete = match method {
            PoseMethod::Svd => self.points.len() == self.rho.len(),
            PoseMethod::Kabsch => self.points.len() >= 3,
        };
        if complete {
            if let (Ok((x, r)), Some(cov)) = (
                payload_pose(&self.points, &self.point_rho, method),
                pose_covariance(&self.point_rho, &r_l, &self.point_cov),
            ) {
                eskf.update(&x, &UnitQuaternion::from_rotation_matrix(&r), &cov)?;
            }
            if self.estimation.payload.velocity_measurement {
                let r_l = eskf.state().attitude.to_rotation_matrix();
                // An error that holds for a frame T has the zero-frequency weight of a
                // Gauss–Markov error of time constant T / 2 (the robots' mean frame here).
                let correlation_time = match self.estimation.payload.velocity_correlation {
                    Tuning::Fixed(_) => 0.0,
                    Tuning::Auto => 0.5 * frames / self.points.len() as f64,
                };
                if let (Some((v, w)), Some(cov), Some(lasting)) = (
                    rigid_velocity(&self.point_rho, &r_l, &self.point_velocity),
                    pose_covariance(&self.point_rho, &r_l, &self.velocity_cov),
                    pose_covariance(&self.point_rho, &r_l, &self.lasting_cov),
                ) {
                    eskf.update_velocity_correlated(&v, &w, &cov, &lasting, correlation_time)?;
                }
            }
        }
        let s = *eskf.state();
        let finite = [s.position, s.velocity, s.angular_velocity]
            .iter()
            .all(|v| v.iter().all(|x| x.is_finite()))
            && s.attitude.coords.iter().all(|x| x.is_finite());
        if !finite {
            return Err(Error::NonFinite {
                body: format!("payload estimate of robot {}", self.id + 1),
                quantity: "state",
                time: t,
            });
        }
        Ok(Some(s))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Rotation3;

    fn noise() -> AssumedNoise {
        AssumedNoise {
            pixel: 1.0,
            vio_position: 0.005,
            vio_velocity: 0.01,
            vio_drift_per_distance: 0.0,
            vio_drift_scale: 1.0,
            vio_yaw_drift: 0.0,
        }
    }

    fn rho() -> Vec<Vector3<f64>> {
        vec![
            Vector3::new(-0.154, 0.267, 0.011),
            Vector3::new(0.308, 0.0, 0.011),
            Vector3::new(-0.154, -0.267, 0.011),
        ]
    }

    /// Robot `j`'s attach point of the payload at rest at `x` with attitude `r`.
    fn point(j: usize, x: &Vector3<f64>, r: &Rotation3<f64>) -> SharedPoint {
        let sigma = 0.002f64;
        SharedPoint {
            position: x + r * rho()[j],
            position_covariance: Matrix3::identity() * sigma * sigma,
            velocity: Vector3::zeros(),
            velocity_covariance: Matrix3::identity() * sigma * sigma,
            cable_position_covariance: Matrix3::identity() * (0.5 * sigma * sigma),
            cable_velocity_covariance: Matrix3::identity() * (0.5 * sigma * sigma),
        }
    }

    fn estimate() -> CooperativeEstimate {
        CooperativeEstimate::new(
            0,
            &rho(),
            &[25.0; 3],
            250.0,
            &Estimation::default(),
            noise(),
        )
    }

    #[test]
    fn before_the_lift_there_is_no_estimate() {
        let mut e = estimate();
        let still = (Vector3::zeros(), Vector3::zeros());
        assert!(e.state().is_none());
        let out = e.step(
            1.0,
            point(0, &Vector3::zeros(), &Rotation3::identity()),
            &[None; 3],
            &still,
        );
        assert!(out.unwrap().is_none() && e.filter().is_none());
    }

    #[test]
    fn the_teams_points_give_the_payloads_pose() {
        // The payload a little off the plan's start, at rest: every robot's point on it.
        let x = Vector3::new(0.004, -0.003, 0.002);
        let r = Rotation3::from_euler_angles(0.0, 0.0, 0.004);
        let mut e = estimate();
        e.start(0.0).unwrap();
        let still = (Vector3::zeros(), Vector3::zeros());
        let mut last = None;
        for i in 1..=500 {
            let t = f64::from(i) * 0.004;
            let received: Vec<Option<Message>> = (0..3)
                .map(|j| {
                    (j != 0).then(|| Message {
                        robot: j,
                        stamp: t,
                        taut_since: Some(0.0),
                        attach: Some(point(j, &x, &r)),
                        sees_tag: true,
                        landing: false,
                    })
                })
                .collect();
            last = e.step(t, point(0, &x, &r), &received, &still).unwrap();
        }
        let s = last.unwrap();
        assert!((s.position - x).norm() < 2e-4, "{}", s.position - x);
        let angle = (s.attitude.to_rotation_matrix().inverse() * r).angle();
        assert!(angle < 1e-3, "{angle}");
        assert!(s.velocity.norm() < 1e-3 && s.angular_velocity.norm() < 1e-2);
    }

    #[test]
    fn stale_or_missing_points_leave_the_paper_pose_unmeasured() {
        // (18)–(20) need every robot's point: with robot 3's older than the timeout, no pose
        // is measured and the estimate stays where the (motionless) prediction puts it.
        let x = Vector3::new(0.004, 0.0, 0.0);
        let mut e = estimate();
        e.start(0.0).unwrap();
        let still = (Vector3::zeros(), Vector3::zeros());
        let timeout = Estimation::default().payload.message_timeout;
        let received = [
            None,
            Some(Message {
                robot: 1,
                stamp: 0.9,
                taut_since: Some(0.0),
                attach: Some(point(1, &x, &Rotation3::identity())),
                sees_tag: true,
                landing: false,
            }),
            Some(Message {
                robot: 2,
                stamp: 0.9 - 2.0 * timeout,
                taut_since: Some(0.0),
                attach: Some(point(2, &x, &Rotation3::identity())),
                sees_tag: true,
                landing: false,
            }),
        ];
        let s = e
            .step(1.0, point(0, &x, &Rotation3::identity()), &received, &still)
            .unwrap()
            .unwrap();
        assert_eq!(s.position, Vector3::zeros());
        assert_eq!(s.velocity, Vector3::zeros());
    }
}

//! The cable EKF of one robot, (27)–(30): state `X = [ξ; ξ̇]`, input `U = [a; u]`.
//!
//! - **Process** (29), at the IMU rate: `ξ̈ = ξ̂² (u − m a)/(m l) − ‖ξ̇‖² ξ`, where `a` is the
//!   attach point's acceleration plus `g e3` (on board: the controller's `a_k,c` of (16)) and
//!   `u` the thrust vector from the measured rotor speeds (28). White noise of density `q`
//!   drives ξ̈ in the tangent plane.
//! - **Measurement** (30): the attach point in the body frame `l Rᵀ ξ` and, optionally, its rate
//!   `l (Rᵀ ξ̇ − Ω × Rᵀ ξ)`; both are linear in X given the robot's attitude R and rate Ω. The
//!   position innovation is taken along the sphere ‖p‖ = l (the geodesic, not the chord).
//! - **S²**: after every step the state is put back on the manifold `{‖ξ‖ = 1, ξ·ξ̇ = 0}`
//!   (normalise ξ, project ξ̇) and the covariance is mapped by the Jacobian of that map, a
//!   projector onto the manifold's tangent space. The covariance therefore has rank 4, the
//!   dimension of the state, and the consistency statistic [`CableEkf::nees`] has 4 degrees of
//!   freedom.
//! - **Latency**: each process step is kept (state before it, covariance, input) for the
//!   configured history. A detection stamped at exposure time s is fused where it belongs: the
//!   filter goes back to the step that contains s, splits it at s, applies the measurement and
//!   repeats the later steps with their stored inputs.
//! - **Outliers**: the normalised innovation is gated at the χ² quantile of the configured
//!   probability. The covariance update is in Joseph form.
//! - **Bad numbers**: the constructor and [`CableEkf::reset`] refuse tunings outside the
//!   filter's domain, every call refuses non-finite inputs, and a step whose result is not
//!   finite, or whose cable rate or rate uncertainty passes [`MAX_CABLE_RATE`], is undone and
//!   reported as [`Error::Diverged`].

use std::collections::VecDeque;

use nalgebra::{Matrix3, Matrix6, Rotation3, SMatrix, SVector, Vector3, Vector6};

use super::checks;
use super::kalman::{chi_square_quantile, kalman_update, Update};
use crate::error::{Error, Result};
use crate::math::{hat, pseudo_inverse3, pseudo_inverse6};
use crate::model::CableFilter;

/// The fastest cable rate ‖ξ̇‖ the filter holds, 1/s: the attach point turning about its robot
/// at 1000 rad/s (100 m/s on a 0.1 m cable) is no flight. A state or a 1σ rate uncertainty
/// beyond it means the filter has diverged; initial rate uncertainties and process noise
/// densities (1/s² per √Hz, the rate's 1σ after one second without a detection) above it are
/// refused.
pub const MAX_CABLE_RATE: f64 = 1.0e3;

/// The most process steps a filter keeps for latent detections (`history / imu_dt`); each
/// holds a state, a covariance and an input.
pub const MAX_HISTORY_STEPS: f64 = 100_000.0;

const NAME: &str = "cable EKF";

/// What drives the cable between two IMU readings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CableInput {
    /// Thrust vector `u` (28), N in I.
    pub thrust: Vector3<f64>,
    /// Acceleration of the attach point plus `g e3`, m/s² in I.
    pub acceleration: Vector3<f64>,
    /// The robot's attitude, body to I.
    pub attitude: Rotation3<f64>,
    /// The robot's body rate, rad/s.
    pub rate: Vector3<f64>,
}

/// A measurement of the attach point in the robot's body frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AttachMeasurement {
    /// Exposure time, s (the filter's clock).
    pub stamp: f64,
    /// `p^B`, m.
    pub position: Vector3<f64>,
    /// Its covariance, m².
    pub position_covariance: Matrix3<f64>,
    /// `ṗ^B` (m/s) with its covariance and its cross-covariance with the position (rows: the
    /// position), when the rate is measured too.
    pub rate: Option<(Vector3<f64>, Matrix3<f64>, Matrix3<f64>)>,
}

#[derive(Debug, Clone, Copy)]
struct Step {
    start: f64,
    end: f64,
    x: Vector6<f64>,
    p: Matrix6<f64>,
    input: CableInput,
}

/// The cable EKF of the module documentation.
#[derive(Debug)]
pub struct CableEkf {
    mass: f64,
    length: f64,
    /// Process noise density on ξ̈, 1/s² per √Hz.
    q: f64,
    gate3: f64,
    gate6: f64,
    time: f64,
    x: Vector6<f64>,
    p: Matrix6<f64>,
    history: VecDeque<Step>,
    capacity: usize,
    last_input: Option<CableInput>,
    /// The history's states before an update rewrites them, to undo an update that diverges.
    undo: Vec<(Vector6<f64>, Matrix6<f64>)>,
}

impl Clone for CableEkf {
    /// A copy whose buffers keep their capacity (a derived clone would give the empty undo
    /// buffer none, and the copy's first latent update would allocate).
    fn clone(&self) -> Self {
        let mut history = VecDeque::with_capacity(self.capacity);
        history.extend(self.history.iter().copied());
        Self {
            mass: self.mass,
            length: self.length,
            q: self.q,
            gate3: self.gate3,
            gate6: self.gate6,
            time: self.time,
            x: self.x,
            p: self.p,
            history,
            capacity: self.capacity,
            last_input: self.last_input,
            undo: Vec::with_capacity(self.capacity),
        }
    }
}

/// Puts `x` back on `{‖ξ‖ = 1, ξ·ξ̇ = 0}` and returns the Jacobian of that map at the result
/// (a projector onto the tangent space).
fn retract(x: &mut Vector6<f64>) -> Matrix6<f64> {
    let xi = x.fixed_rows::<3>(0).normalize();
    let v = x.fixed_rows::<3>(3).into_owned();
    let v = v - xi * xi.dot(&v);
    x.fixed_rows_mut::<3>(0).copy_from(&xi);
    x.fixed_rows_mut::<3>(3).copy_from(&v);
    tangent_projector(x)
}

/// `J = [[Π, 0], [−ξ ξ̇ᵀ, Π]]` with `Π = I − ξξᵀ`: the Jacobian of [`retract`] on the manifold.
fn tangent_projector(x: &Vector6<f64>) -> Matrix6<f64> {
    let xi = x.fixed_rows::<3>(0);
    let v = x.fixed_rows::<3>(3);
    let pi = Matrix3::identity() - xi * xi.transpose();
    let mut j = Matrix6::zeros();
    j.fixed_view_mut::<3, 3>(0, 0).copy_from(&pi);
    j.fixed_view_mut::<3, 3>(3, 3).copy_from(&pi);
    j.fixed_view_mut::<3, 3>(3, 0)
        .copy_from(&(-(xi * v.transpose())));
    j
}

impl CableEkf {
    /// The filter of a robot of mass `mass` (kg) on a cable of `length` (m), tuned by
    /// `filter`, for process steps of `imu_dt` s. It starts with the cable hanging straight
    /// down, at rest, with the configured initial uncertainty. Refused (`InvalidInput`, naming
    /// the value) when a mass, length or step is not positive and finite, a noise or initial
    /// uncertainty is outside its domain (see [`MAX_CABLE_RATE`]), the gate is not a
    /// probability, or the history would keep more than [`MAX_HISTORY_STEPS`] steps.
    pub fn new(mass: f64, length: f64, filter: &CableFilter, imu_dt: f64) -> Result<Self> {
        checks::positive("mass", mass)?;
        checks::positive("cable_length", length)?;
        checks::positive("imu_dt", imu_dt)?;
        checks::sigma(
            "process_noise",
            filter.process_noise,
            MAX_CABLE_RATE,
            "1/s² per √Hz",
        )?;
        checks::probability("gate", filter.gate)?;
        checks::positive("history", filter.history)?;
        let steps = filter.history / imu_dt;
        if steps > MAX_HISTORY_STEPS {
            return Err(Error::InvalidInput(format!(
                "history / imu_dt = {steps} process steps to keep, at most {MAX_HISTORY_STEPS} \
                 are allowed"
            )));
        }
        let capacity = steps.ceil() as usize + 2;
        let mut ekf = Self {
            mass,
            length,
            q: filter.process_noise,
            gate3: chi_square_quantile(3, filter.gate),
            gate6: chi_square_quantile(6, filter.gate),
            time: 0.0,
            x: Vector6::zeros(),
            p: Matrix6::zeros(),
            history: VecDeque::with_capacity(capacity),
            capacity,
            last_input: None,
            undo: Vec::with_capacity(capacity),
        };
        let direction = checks::sigma(
            "initial_direction",
            filter.initial_direction,
            std::f64::consts::PI,
            "rad",
        )?;
        let rate = checks::sigma("initial_rate", filter.initial_rate, MAX_CABLE_RATE, "1/s")?;
        ekf.reset(0.0, &-Vector3::z(), &Vector3::zeros(), direction, rate)?;
        Ok(ekf)
    }

    /// Restarts at time `t` from direction `xi` and rate `xi_dot` with 1σ `sigma_direction`
    /// (rad, at most π: beyond it nothing is known of the direction) and `sigma_rate` (1/s, at
    /// most [`MAX_CABLE_RATE`]) on each tangent axis. The history is cleared. Refused, leaving
    /// the filter as it was, when a value is not finite or outside those bounds, `xi` is zero
    /// or `xi_dot` is faster than [`MAX_CABLE_RATE`].
    pub fn reset(
        &mut self,
        t: f64,
        xi: &Vector3<f64>,
        xi_dot: &Vector3<f64>,
        sigma_direction: f64,
        sigma_rate: f64,
    ) -> Result<()> {
        checks::time("t", t)?;
        checks::vector("xi", xi)?;
        checks::vector("xi_dot", xi_dot)?;
        if xi.norm() < 1e-12 || !xi.norm().is_finite() {
            return Err(Error::InvalidInput(format!(
                "xi must be a non-zero direction, got [{}, {}, {}]",
                xi.x, xi.y, xi.z
            )));
        }
        if xi_dot.norm() > MAX_CABLE_RATE {
            return Err(Error::InvalidInput(format!(
                "xi_dot is {} 1/s, faster than any cable turns (at most {MAX_CABLE_RATE:e} 1/s)",
                xi_dot.norm()
            )));
        }
        checks::sigma(
            "sigma_direction",
            sigma_direction,
            std::f64::consts::PI,
            "rad",
        )?;
        checks::sigma("sigma_rate", sigma_rate, MAX_CABLE_RATE, "1/s")?;
        self.time = t;
        self.x.fixed_rows_mut::<3>(0).copy_from(xi);
        self.x.fixed_rows_mut::<3>(3).copy_from(xi_dot);
        let j = retract(&mut self.x);
        let d = Vector6::new(
            sigma_direction,
            sigma_direction,
            sigma_direction,
            sigma_rate,
            sigma_rate,
            sigma_rate,
        );
        let p = Matrix6::from_diagonal(&d.component_mul(&d));
        self.p = j * p * j.transpose();
        self.history.clear();
        self.last_input = None;
        Ok(())
    }

    /// `Ok` when `(x, p)` is a state the filter can hold at time `t`: finite, its rate and the
    /// rate's 1σ within [`MAX_CABLE_RATE`]; else what went wrong, as [`Error::Diverged`].
    fn check_step(x: &Vector6<f64>, p: &Matrix6<f64>, t: f64, step: &str) -> Result<()> {
        let reason = if !(checks::all_finite(x) && checks::all_finite(p)) {
            Some("its state or covariance is not finite".to_owned())
        } else {
            let rate = x.fixed_rows::<3>(3).norm();
            // Per axis of the tangent plane (the rate block has rank 2).
            let rate_sigma = ((p[(3, 3)] + p[(4, 4)] + p[(5, 5)]) / 2.0).max(0.0).sqrt();
            if rate > MAX_CABLE_RATE {
                Some(format!(
                    "its cable rate reached {rate:.3e} 1/s (at most {MAX_CABLE_RATE:e})"
                ))
            } else if rate_sigma > MAX_CABLE_RATE {
                Some(format!(
                    "the 1σ of its cable rate reached {rate_sigma:.3e} 1/s (at most \
                     {MAX_CABLE_RATE:e})"
                ))
            } else {
                None
            }
        };
        reason.map_or(Ok(()), |r| {
            Err(Error::Diverged {
                filter: NAME,
                reason: format!("after the {step}, {r}; the step was undone"),
                time: t,
            })
        })
    }

    /// The filter's time, s.
    #[must_use]
    pub fn time(&self) -> f64 {
        self.time
    }

    /// ξ, unit, in I.
    #[must_use]
    pub fn direction(&self) -> Vector3<f64> {
        self.x.fixed_rows::<3>(0).into_owned()
    }

    /// ξ̇, 1/s in I.
    #[must_use]
    pub fn direction_rate(&self) -> Vector3<f64> {
        self.x.fixed_rows::<3>(3).into_owned()
    }

    /// `ω = ξ × ξ̇`, rad/s in I.
    #[must_use]
    pub fn angular_rate(&self) -> Vector3<f64> {
        self.direction().cross(&self.direction_rate())
    }

    /// Covariance of `[ξ; ξ̇]` (rank 4: its range is the manifold's tangent space).
    #[must_use]
    pub fn covariance(&self) -> Matrix6<f64> {
        self.p
    }

    /// 1σ of the direction (rad) and of the rate (1/s) per axis of the tangent plane: the
    /// root of the mean of each block's two non-zero variances.
    #[must_use]
    pub fn sigmas(&self) -> (f64, f64) {
        let p = &self.p;
        let block = |i: usize| {
            ((p[(i, i)] + p[(i + 1, i + 1)] + p[(i + 2, i + 2)]) / 2.0)
                .max(0.0)
                .sqrt()
        };
        (block(0), block(3))
    }

    /// The state as `[ξ; ξ̇]`.
    #[must_use]
    pub fn state(&self) -> Vector6<f64> {
        self.x
    }

    /// The normalised estimation error squared against a true `xi`, `xi_dot`: the error is
    /// taken in the tangent space (4 degrees of freedom) and weighed by the covariance's
    /// pseudo-inverse. For analysis; the filter never sees the truth.
    #[must_use]
    pub fn nees(&self, xi: &Vector3<f64>, xi_dot: &Vector3<f64>) -> f64 {
        // (A non-finite covariance gives NaN: `pseudo_inverse6` refuses it.)
        let mut truth = Vector6::zeros();
        truth.fixed_rows_mut::<3>(0).copy_from(xi);
        truth.fixed_rows_mut::<3>(3).copy_from(xi_dot);
        let e = tangent_projector(&self.x) * (truth - self.x);
        let scale = self.p.norm().max(f64::MIN_POSITIVE);
        pseudo_inverse6(&self.p, 1e-9 * scale).map_or(f64::NAN, |inv| e.dot(&(inv * e)))
    }

    /// The input that held at time `t` (s), from the history: the robot's attitude and rate
    /// when an image was exposed, for example. `None` before the history.
    #[must_use]
    pub fn input_at(&self, t: f64) -> Option<CableInput> {
        if t >= self.time {
            return self.last_input;
        }
        self.history
            .iter()
            .rev()
            .find(|s| s.start <= t)
            .map(|s| s.input)
    }

    /// The NEES of the direction and of the rate alone (2 degrees of freedom each, their
    /// marginal covariances), for telling which half of the state a mismatch is in.
    #[must_use]
    pub fn nees_parts(&self, xi: &Vector3<f64>, xi_dot: &Vector3<f64>) -> (f64, f64) {
        let mut truth = Vector6::zeros();
        truth.fixed_rows_mut::<3>(0).copy_from(xi);
        truth.fixed_rows_mut::<3>(3).copy_from(xi_dot);
        let e = tangent_projector(&self.x) * (truth - self.x);
        let part = |i: usize| {
            let p = self.p.fixed_view::<3, 3>(i, i).into_owned();
            let v = e.fixed_rows::<3>(i).into_owned();
            let scale = p.norm().max(f64::MIN_POSITIVE);
            pseudo_inverse3(&p, 1e-9 * scale).map_or(f64::NAN, |inv| v.dot(&(inv * v)))
        };
        (part(0), part(3))
    }

    /// The state's derivative (29) without noise.
    fn derivative(&self, x: &Vector6<f64>, input: &CableInput) -> Vector6<f64> {
        let xi = x.fixed_rows::<3>(0);
        let v = x.fixed_rows::<3>(3);
        let f = (input.thrust - input.acceleration * self.mass) / (self.mass * self.length);
        let accel = xi.cross(&xi.cross(&f)) - xi * v.norm_squared();
        let mut d = Vector6::zeros();
        d.fixed_rows_mut::<3>(0).copy_from(&v);
        d.fixed_rows_mut::<3>(3).copy_from(&accel);
        d
    }

    /// One process step of `dt` from `(x, p)` with `input` held.
    fn propagate(&self, x: &mut Vector6<f64>, p: &mut Matrix6<f64>, input: &CableInput, dt: f64) {
        if dt <= 0.0 {
            return;
        }
        // Jacobian of (29) at the start of the step (with ‖ξ‖ = 1).
        let xi = x.fixed_rows::<3>(0).into_owned();
        let v = x.fixed_rows::<3>(3).into_owned();
        let f = (input.thrust - input.acceleration * self.mass) / (self.mass * self.length);
        let mut a = Matrix6::zeros();
        a.fixed_view_mut::<3, 3>(0, 3)
            .copy_from(&Matrix3::identity());
        a.fixed_view_mut::<3, 3>(3, 0).copy_from(
            &(Matrix3::identity() * (xi.dot(&f) - v.norm_squared()) + xi * f.transpose()),
        );
        a.fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&(xi * v.transpose() * -2.0));
        let ad = a * dt;
        let phi = Matrix6::identity() + ad + ad * ad * 0.5;
        // Midpoint (second-order Runge–Kutta) step of the nominal state, then back on S².
        let k1 = self.derivative(x, input);
        let mid = *x + k1 * (0.5 * dt);
        let k2 = self.derivative(&mid, input);
        *x += k2 * dt;
        // White ξ̈ noise in the tangent plane, integrated over the step.
        let pi = Matrix3::identity() - xi * xi.transpose();
        let q2 = self.q * self.q;
        let mut qd = Matrix6::zeros();
        qd.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&(pi * (q2 * dt.powi(3) / 3.0)));
        qd.fixed_view_mut::<3, 3>(0, 3)
            .copy_from(&(pi * (q2 * dt * dt / 2.0)));
        qd.fixed_view_mut::<3, 3>(3, 0)
            .copy_from(&(pi * (q2 * dt * dt / 2.0)));
        qd.fixed_view_mut::<3, 3>(3, 3).copy_from(&(pi * (q2 * dt)));
        let j = retract(x);
        let next = phi * *p * phi.transpose() + qd;
        *p = j * next * j.transpose();
        *p = (*p + p.transpose()) * 0.5;
    }

    /// The process update from the filter's time to `t` with `input`, which holds until the
    /// next call. The step is kept for latent measurements. A non-finite `t` or input is
    /// refused (`InvalidInput`); a step whose result the filter cannot hold is undone and
    /// reported (`Diverged`). Either way the filter is left as it was.
    pub fn predict(&mut self, t: f64, input: &CableInput) -> Result<()> {
        checks::time("t", t)?;
        checks::vector("thrust", &input.thrust)?;
        checks::vector("acceleration", &input.acceleration)?;
        checks::matrix("attitude", input.attitude.matrix())?;
        checks::vector("rate", &input.rate)?;
        let dt = t - self.time;
        if dt <= 0.0 {
            self.last_input = Some(*input);
            return Ok(());
        }
        let held = self.last_input.unwrap_or(*input);
        let (mut x, mut p) = (self.x, self.p);
        self.propagate(&mut x, &mut p, &held, dt);
        Self::check_step(&x, &p, t, "process update")?;
        if self.history.len() == self.capacity {
            self.history.pop_front();
        }
        self.history.push_back(Step {
            start: self.time,
            end: t,
            x: self.x,
            p: self.p,
            input: held,
        });
        self.x = x;
        self.p = p;
        self.time = t;
        self.last_input = Some(*input);
        Ok(())
    }

    /// Fuses a detection at its exposure time: a measurement older than the newest state is
    /// applied in the past and the later process steps are repeated with their inputs. A
    /// measurement with non-finite numbers or a zero position is refused (`InvalidInput`); an
    /// update whose result the filter cannot hold is undone (`Diverged`).
    pub fn update(&mut self, m: &AttachMeasurement) -> Result<Update> {
        checks::time("stamp", m.stamp)?;
        checks::vector("position", &m.position)?;
        if m.position.norm() < 1e-12 {
            return Err(Error::InvalidInput(
                "the measured attach point is at the camera's centre (zero)".into(),
            ));
        }
        checks::matrix("position_covariance", &m.position_covariance)?;
        if let Some((rate, rate_cov, cross)) = &m.rate {
            checks::vector("rate", rate)?;
            checks::matrix("rate_covariance", rate_cov)?;
            checks::matrix("cross_covariance", cross)?;
        }
        // The step that contains the stamp, or the present.
        let index = self
            .history
            .iter()
            .rposition(|s| s.start <= m.stamp && m.stamp < s.end);
        let (mut x, mut p, input, start_of_replay) = match index {
            None if m.stamp >= self.time => match self.last_input {
                Some(input) => (self.x, self.p, input, None),
                None => return Ok(Update::TooOld),
            },
            None => return Ok(Update::TooOld),
            Some(i) => {
                let s = self.history[i];
                let (mut x, mut p) = (s.x, s.p);
                self.propagate(&mut x, &mut p, &s.input, m.stamp - s.start);
                (x, p, s.input, Some(i))
            }
        };
        let outcome = self.measure(&mut x, &mut p, m, &input);
        if !outcome.applied() {
            return Ok(outcome);
        }
        if let Some(i) = start_of_replay {
            // Finish the step that contained the stamp, then repeat the later ones, keeping
            // what they held to undo them if the result cannot be held.
            let end = self.history[i].end;
            self.propagate(&mut x, &mut p, &input, end - m.stamp);
            self.undo.clear();
            for j in i + 1..self.history.len() {
                let s = self.history[j];
                self.undo.push((s.x, s.p));
                self.history[j].x = x;
                self.history[j].p = p;
                self.propagate(&mut x, &mut p, &s.input, s.end - s.start);
            }
            if let Err(e) = Self::check_step(&x, &p, self.time, "measurement update") {
                for (j, (x, p)) in (i + 1..).zip(self.undo.drain(..)) {
                    self.history[j].x = x;
                    self.history[j].p = p;
                }
                return Err(e);
            }
        } else {
            Self::check_step(&x, &p, self.time, "measurement update")?;
        }
        self.x = x;
        self.p = p;
        Ok(outcome)
    }

    /// (30) at `(x, p)` with the attitude and rate of `input`.
    fn measure(
        &self,
        x: &mut Vector6<f64>,
        p: &mut Matrix6<f64>,
        m: &AttachMeasurement,
        input: &CableInput,
    ) -> Update {
        let l = self.length;
        let rt = input.attitude.inverse().into_inner();
        let xi = x.fixed_rows::<3>(0).into_owned();
        let v = x.fixed_rows::<3>(3).into_owned();
        let hp = rt * xi * l;
        // The position innovation along the sphere |p| = l on which both the detection (26)
        // and the prediction lie: the geodesic from the prediction to the detection, as a
        // tangent vector at the prediction. The chord would have a radial part, of second
        // order in the error, that no state could explain.
        let nu_p = {
            let from = hp / l;
            let to = m.position.normalize();
            let axis = from.cross(&to);
            let angle = axis.norm().atan2(from.dot(&to));
            match axis.try_normalize(1e-15) {
                Some(axis) => axis.cross(&from) * (angle * l),
                None => Vector3::zeros(),
            }
        };
        let (outcome, delta) = match m.rate {
            None => {
                let mut h = SMatrix::<f64, 3, 6>::zeros();
                h.fixed_view_mut::<3, 3>(0, 0).copy_from(&(rt * l));
                kalman_update(p, &nu_p, &h, &m.position_covariance, self.gate3)
            }
            Some((rate, rate_cov, cross)) => {
                let omega = hat(&input.rate);
                let hv = (rt * v - omega * rt * xi) * l;
                let mut h = SMatrix::<f64, 6, 6>::zeros();
                h.fixed_view_mut::<3, 3>(0, 0).copy_from(&(rt * l));
                h.fixed_view_mut::<3, 3>(3, 0)
                    .copy_from(&(-(omega * rt) * l));
                h.fixed_view_mut::<3, 3>(3, 3).copy_from(&(rt * l));
                let mut nu = SVector::<f64, 6>::zeros();
                nu.fixed_rows_mut::<3>(0).copy_from(&nu_p);
                nu.fixed_rows_mut::<3>(3).copy_from(&(rate - hv));
                let mut r = SMatrix::<f64, 6, 6>::zeros();
                r.fixed_view_mut::<3, 3>(0, 0)
                    .copy_from(&m.position_covariance);
                r.fixed_view_mut::<3, 3>(3, 3).copy_from(&rate_cov);
                r.fixed_view_mut::<3, 3>(0, 3).copy_from(&cross);
                r.fixed_view_mut::<3, 3>(3, 0).copy_from(&cross.transpose());
                kalman_update(p, &nu, &h, &r, self.gate6)
            }
        };
        if outcome.applied() {
            *x += delta;
            let j = retract(x);
            *p = j * *p * j.transpose();
        }
        outcome
    }
}

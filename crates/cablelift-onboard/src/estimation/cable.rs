//! The cable EKF of one robot, (27)–(30): state `X = [ξ; ξ̇]`, input `U = [a; u]`.
//!
//! - **Process** (29), at the IMU rate: `ξ̈ = ξ̂² (u − m a)/(m l) − ‖ξ̇‖² ξ`, where `a` is the
//!   attach point's acceleration plus `g e3` (on board: the controller's `a_k,c` of (16) plus
//!   the payload's unrealized acceleration, [`super::unrealized`]) and
//!   `u` the thrust vector from the measured rotor speeds (28). White noise of density `q`
//!   drives ξ̈ in the tangent plane: a fixed tuning, or (`process_noise = "auto"`) a density
//!   that starts at [`NOMINAL_ATTACH_ACCELERATION`]` / l` and adapts to the innovations, with
//!   a gain of its own that follows the payload's fastest pendulum mode (see `adapt`,
//!   [`payload_mode_frequency`] and [`BANDWIDTH_FACTOR`]); the innovations it adapts to are
//!   those of a twin filter whose gain is the adapted density's own.
//! - **Measurement** (30): the attach point in the body frame `l Rᵀ ξ` and, optionally, its rate
//!   `l (Rᵀ ξ̇ − Ω × Rᵀ ξ)`; both are linear in X given the robot's attitude R and angular
//!   velocity Ω. The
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
//! - **Recovery** (`recover = true`): a gate trusts the covariance. When the model's input is
//!   wrong for longer than the covariance allows (a wind taking the payload as it leaves the
//!   ground, which no commanded acceleration foresees), the prediction leaves the gate and
//!   every later detection is refused while the prediction runs further off. After
//!   [`RECOVERY_FRAMES`] detections refused in a row, each within the turn a cable can make
//!   from the one before, the filter takes its covariance to be what is wrong: it inflates it
//!   until the last detection lies at 1/[`RECOVERY_MARGIN`] of the gate, and fuses it.
//!   Random false detections do not agree with each other; one that stands still (a second
//!   tag) is taken only where it is all the camera sees for five frames (a camera blind to its
//!   own tag that sees another), as a gate alone would not. The twin that drives the
//!   adaptation does not recover: its refusals raise the density until its own gate takes the
//!   cable again.
//! - **Bad numbers**: the constructor and [`CableEkf::reset`] refuse tunings outside the
//!   filter's domain, every call refuses non-finite inputs, and a step whose result is not
//!   finite, or whose cable rate or rate uncertainty passes [`MAX_CABLE_RATE`], is undone and
//!   reported as [`Error::Diverged`].

use std::collections::VecDeque;

use nalgebra::{Matrix3, Matrix6, Rotation3, SMatrix, SVector, Vector3, Vector6};

use super::checks;
use super::kalman::{chi_square_quantile, kalman_update, kalman_update_with_gain, Update};
use crate::config::{CableFilter, Tuning};
use crate::error::{Error, Result};
use crate::math::{hat, pseudo_inverse3, symmetric_eigen6};

/// The fastest cable rate ‖ξ̇‖ the filter holds, 1/s: the attach point turning about its robot
/// at 1000 rad/s (100 m/s on a 0.1 m cable) is no flight. A state or a 1σ rate uncertainty
/// beyond it means the filter has diverged; initial rate uncertainties and process noise
/// densities (1/s² per √Hz, the rate's 1σ after one second without a detection) above it are
/// refused.
pub const MAX_CABLE_RATE: f64 = 1.0e3;

/// The largest initial rate uncertainty (1/s) and fixed process noise density (1/s² per √Hz)
/// a filter is built with: a tenth of [`MAX_CABLE_RATE`], so that a tuning leaves the filter
/// room before the bound at which it is declared diverged (at the bound itself the first
/// process step would pass it).
pub const MAX_TUNING_RATE: f64 = MAX_CABLE_RATE / 10.0;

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
    /// The robot's angular velocity, rad/s in its body frame.
    pub angular_velocity: Vector3<f64>,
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
    p_gain: Matrix6<f64>,
    input: CableInput,
}

/// Detections refused by the gate in a row, each agreeing with the one before, after which
/// the filter inflates its covariance and fuses the last (see the module documentation):
/// 0.2 s at a 25 Hz camera, a fifth of the time without a detection after which a robot gives
/// its tag up. False detections in one frame of ten fall five in a row once in 10⁵ frames.
pub const RECOVERY_FRAMES: usize = 5;

/// How far inside the gate the inflated covariance takes the refused detection: to half the
/// gate (at least), so that the next detection, if the cable moves as the last ones say, is
/// inside it too.
pub const RECOVERY_MARGIN: f64 = 2.0;

/// The most inflations tried on one detection (each by what is still missing; two suffice
/// unless the detection's own noise is most of its innovation's covariance).
const RECOVERY_TRIES: usize = 8;

/// The swing, rad, whose rate at the payload's fastest pendulum mode (or at the cable's own
/// pendulum rate before the mode is known) bounds how far two agreeing detections may be
/// apart per second: half a radian, past any cable cone a flight keeps.
pub const RECOVERY_SWING: f64 = 0.5;

/// Standard gravity, m/s²: the pendulum rate of a filter not yet told its payload's mode.
const STANDARD_GRAVITY: f64 = 9.806_65;

/// The attach point's unmodelled acceleration the filter starts from with
/// `process_noise = "auto"`, m/s² per √Hz; divided by the cable's length it is the density of
/// white ξ̈ noise, `q₀ = σ_a / l` (a ξ̈ error is an attach-point acceleration error over l, (29)).
/// This is the density of the paper's team (0.035 1/s² per √Hz on 0.5 m cables, at which its
/// filters are consistent); other teams start from it and adapt.
pub const NOMINAL_ATTACH_ACCELERATION: f64 = 0.0175;

/// Time over which the adaptation averages the normalised innovations, s: 25 detections at
/// 25 Hz, so that the mean of a consistent filter's NIS/dof (χ² of 4 dof) has a spread of
/// ±14 %, while a mode of the payload of about 1 Hz is still seen within its own period.
pub const NIS_WINDOW: f64 = 0.5;
/// Time constant of the noise scale's adaptation to that mean, s: slower than the window,
/// so the scale does not chase the window's spread, and fast enough to follow a team's
/// oscillation building up (several periods of a 1 Hz mode).
pub const ADAPTATION_TIME: f64 = 1.0;
/// Memory of the gain's noise, s: the gain keeps the largest error density of the last
/// half-minute (decaying with this time constant). A payload mode that the filter once had
/// to follow stays followed, rather than being let back in as the error density falls.
pub const GAIN_MEMORY: f64 = 30.0;
/// Bounds of the adapted density, as factors on the nominal one: from a quarter (a team
/// much calmer than the paper's) to fifty times (cables of a team swinging at several 1/s²).
pub const ADAPTED_RANGE: (f64, f64) = (0.25, 50.0);
/// The most one detection's NIS/dof counts in the mean: one outlier (or one gated
/// detection) moves it by at most this over the window's count.
const NIS_RATIO_CAP: f64 = 10.0;
/// The longest gap between detections that counts as adaptation time, s.
const MAX_ADAPTATION_GAP: f64 = 0.2;

/// How much faster than the payload's fastest pendulum mode an adaptive filter's gain follows
/// the cable: its steady-state bandwidth ω_f is at least this times the mode's frequency. The
/// filter's position response to what its model misses is that of a second-order loop
/// `(2ζω_f s + ω_f²)/(s² + 2ζω_f s + ω_f²)`, ζ = 1/√2; at a third of ω_f it lags the mode by
/// about 3° and overshoots it by 10 %, at a half by 8° and 30 %: a cable controller acting on
/// such estimates feeds the mode instead of damping it.
pub const BANDWIDTH_FACTOR: f64 = 3.0;

/// The white ξ̈ density (1/s² per √Hz) for which the steady-state filter of one tangent axis
/// (a double integrator, white ξ̈ of density q, its direction measured with 1σ
/// `sigma_direction` rad every `frame` s) has bandwidth `omega` (rad/s):
/// `ω_f⁴ = q² / (σ² Δ)`, so `q = ω_f² σ √Δ`.
#[must_use]
pub fn noise_for_bandwidth(omega: f64, sigma_direction: f64, frame: f64) -> f64 {
    omega * omega * sigma_direction * frame.sqrt()
}

/// The fastest pendulum mode of a payload hanging on taut cables from robots that hold still,
/// rad/s: the larger of its swing, `√(g / l_min)`, and its yaw about its vertical axis,
/// `ω² = (m_L g / n) Σ_k r_k² / l_k / J_zz`, with r_k the horizontal distance of attach point
/// k from the centre of mass (each cable carries m_L g / n; turned by ψ, attach point k moves
/// by r_k ψ, its cable leans by r_k ψ / l_k and pulls it back with (m_L g / n) r_k ψ / l_k).
/// These are the motions of the payload that no controller's a_k,c contains and every cable
/// EKF must follow from its detections.
#[must_use]
pub fn payload_mode_frequency(
    payload_mass: f64,
    yaw_inertia: f64,
    attach_points: &[Vector3<f64>],
    cable_lengths: &[f64],
    gravity: f64,
) -> f64 {
    let n = attach_points.len().max(1) as f64;
    let shortest = cable_lengths.iter().copied().fold(f64::INFINITY, f64::min);
    let swing = (gravity / shortest).sqrt();
    let stiffness: f64 = attach_points
        .iter()
        .zip(cable_lengths)
        .map(|(r, l)| r.xy().norm_squared() / l)
        .sum::<f64>()
        * payload_mass
        * gravity
        / n;
    let yaw = (stiffness / yaw_inertia).sqrt();
    swing.max(yaw)
}

/// The refused detections in a row of [`RECOVERY_FRAMES`].
#[derive(Debug, Clone, Copy)]
struct Recovery {
    /// How fast a cable turns at most, rad/s (see [`RECOVERY_SWING`]).
    swing_rate: f64,
    /// Refused detections in a row, each agreeing with the one before.
    refused: usize,
    /// The last of them: exposure, direction in I, its 1σ (rad).
    last: Option<(f64, Vector3<f64>, f64)>,
    /// Times the covariance was inflated.
    count: usize,
}

/// The state of `process_noise = "auto"`.
#[derive(Debug, Clone, Copy)]
struct Adaptation {
    /// q₀, 1/s² per √Hz.
    nominal: f64,
    /// (q / q₀)² of the error model.
    scale: f64,
    /// Running mean of the tangent-plane NIS over its degrees of freedom.
    nis_ratio: f64,
    /// Exposure of the last detection counted.
    last: Option<f64>,
    /// Whether innovations move the noise (while the cable is taut and the model holds).
    active: bool,
}

/// The cable EKF of the module documentation.
#[derive(Debug)]
pub struct CableEkf {
    mass: f64,
    length: f64,
    /// Process noise density on ξ̈, 1/s² per √Hz: the error model, whose covariance `p` is.
    q: f64,
    /// The density the gain is computed with (≥ q; equal to it with a fixed tuning).
    q_gain: f64,
    /// The covariance the gain is computed with (`p` itself with a fixed tuning).
    p_gain: Matrix6<f64>,
    adaptation: Option<Adaptation>,
    /// The least density of the gain (adaptive filters): that of [`BANDWIDTH_FACTOR`] times the
    /// payload's fastest mode (see [`Self::follow_mode`]).
    gain_floor: f64,
    /// With `recover = true`: the refused detections in a row.
    recovery: Option<Recovery>,
    /// Sums of the detections' tangent-plane NIS/dof (position part, whole) and their count.
    innovations: (f64, f64, usize),
    gate3: f64,
    gate6: f64,
    time: f64,
    x: Vector6<f64>,
    p: Matrix6<f64>,
    history: VecDeque<Step>,
    capacity: usize,
    last_input: Option<CableInput>,
    /// The history's states before an update rewrites them, to undo an update that diverges.
    undo: Vec<(Vector6<f64>, Matrix6<f64>, Matrix6<f64>)>,
    /// An adaptive filter's twin whose gain is that of the error model's own density: the
    /// innovations whose NIS moves the density (see [`Self::adapt`]).
    twin: Option<Box<CableEkf>>,
    /// The last detection's NIS over its degrees of freedom (whole, position), as measured.
    last_ratio: Option<(f64, f64)>,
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
            q_gain: self.q_gain,
            p_gain: self.p_gain,
            adaptation: self.adaptation,
            innovations: self.innovations,
            gain_floor: self.gain_floor,
            recovery: self.recovery,
            gate3: self.gate3,
            gate6: self.gate6,
            time: self.time,
            x: self.x,
            p: self.p,
            history,
            capacity: self.capacity,
            last_input: self.last_input,
            undo: Vec::with_capacity(self.capacity),
            twin: self.twin.clone(),
            last_ratio: self.last_ratio,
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
        let (q, adaptation) = match filter.process_noise {
            Tuning::Fixed(q) => (
                checks::sigma("process_noise", q, MAX_TUNING_RATE, "1/s² per √Hz")?,
                None,
            ),
            Tuning::Auto => {
                let q = NOMINAL_ATTACH_ACCELERATION / length;
                let adaptation = Adaptation {
                    nominal: q,
                    scale: 1.0,
                    nis_ratio: 1.0,
                    last: None,
                    active: false,
                };
                (q, Some(adaptation))
            }
        };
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
            q,
            q_gain: q,
            p_gain: Matrix6::zeros(),
            adaptation,
            innovations: (0.0, 0.0, 0),
            gain_floor: 0.0,
            recovery: filter.recover.then_some(Recovery {
                // Until the payload's mode is known: a pendulum on this cable under 1 g.
                swing_rate: RECOVERY_SWING * (STANDARD_GRAVITY / length).sqrt(),
                refused: 0,
                last: None,
                count: 0,
            }),
            gate3: chi_square_quantile(3, filter.gate),
            gate6: chi_square_quantile(6, filter.gate),
            time: 0.0,
            x: Vector6::zeros(),
            p: Matrix6::zeros(),
            history: VecDeque::with_capacity(capacity),
            capacity,
            last_input: None,
            undo: Vec::with_capacity(capacity),
            twin: None,
            last_ratio: None,
        };
        let direction = checks::sigma(
            "initial_direction",
            filter.initial_direction,
            std::f64::consts::PI,
            "rad",
        )?;
        let rate = checks::sigma("initial_rate", filter.initial_rate, MAX_TUNING_RATE, "1/s")?;
        if ekf.adaptation.is_some() {
            // The twin does not recover: the detections its gate refuses are what tells the
            // adaptation that the model misses more than its density says (they count in the
            // NIS mean, capped), and the density must rise rather than the twin be put right.
            let fixed = CableFilter {
                process_noise: Tuning::Fixed(q),
                recover: false,
                ..filter.clone()
            };
            ekf.twin = Some(Box::new(Self::new(mass, length, &fixed, imu_dt)?));
        }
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
        if let Some(twin) = self.twin.as_mut() {
            twin.reset(t, xi, xi_dot, sigma_direction, sigma_rate)?;
        }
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
        self.p_gain = self.p;
        self.history.clear();
        self.last_input = None;
        if let Some(r) = self.recovery.as_mut() {
            r.refused = 0;
            r.last = None;
        }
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
    pub fn angular_velocity(&self) -> Vector3<f64> {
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

    /// The process noise densities in use, 1/s² per √Hz: the error model's (that of
    /// [`Self::covariance`]) and the gain's (the same with a fixed tuning).
    #[must_use]
    pub fn process_noise(&self) -> (f64, f64) {
        (self.q, self.q_gain)
    }

    /// Of the detections measured so far (fused or gated): the mean NIS over its degrees of
    /// freedom in the tangent plane of the position alone and of the whole measurement, and
    /// their number. For analysis.
    #[must_use]
    pub fn innovation_statistics(&self) -> (f64, f64, usize) {
        let (p, a, n) = self.innovations;
        let k = n.max(1) as f64;
        (p / k, a / k, n)
    }

    /// An adaptive filter's gain follows a payload mode of `omega` (rad/s), with its direction
    /// detected with 1σ `sigma_direction` (rad) every `frame` (s): its density is at least
    /// [`noise_for_bandwidth`] of [`BANDWIDTH_FACTOR`] × `omega`. Nothing for a fixed tuning.
    /// Non-finite or negative numbers are refused.
    pub fn follow_mode(&mut self, omega: f64, sigma_direction: f64, frame: f64) -> Result<()> {
        for (what, v) in [
            ("omega", omega),
            ("sigma_direction", sigma_direction),
            ("frame", frame),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::InvalidInput(format!(
                    "{what} must be finite and not negative, got {v}"
                )));
            }
        }
        if let Some(r) = self.recovery.as_mut() {
            r.swing_rate = RECOVERY_SWING * omega;
        }
        if self.adaptation.is_some() {
            let floor = noise_for_bandwidth(BANDWIDTH_FACTOR * omega, sigma_direction, frame);
            self.gain_floor = floor.min(MAX_CABLE_RATE);
            self.q_gain = self.q_gain.max(self.gain_floor);
        }
        Ok(())
    }

    /// Whether the process noise adapts to the innovations (`process_noise = "auto"`).
    #[must_use]
    pub fn adaptive(&self) -> bool {
        self.adaptation.is_some()
    }

    /// Lets the innovations move the process noise (`true`) or holds it (`false`), for an
    /// adaptive filter; nothing otherwise. The caller holds it while (29) does not describe
    /// its cable: slack, before take-off and after landing.
    pub fn set_adapting(&mut self, on: bool) {
        if let Some(a) = self.adaptation.as_mut() {
            a.active = on;
        }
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
        let mut truth = Vector6::zeros();
        truth.fixed_rows_mut::<3>(0).copy_from(xi);
        truth.fixed_rows_mut::<3>(3).copy_from(xi_dot);
        let e = tangent_projector(&self.x) * (truth - self.x);
        // Every covariance the filter keeps is `J M Jᵀ` with J the projector at its own state
        // (reset, process and measurement steps all end so), and e = J(·) too: both live in
        // range(J) = {[u; w] : u ⊥ ξ, ξ·w = −ξ̇·u}. With t₁, t₂ an orthonormal basis of ξ⊥ and
        // T = diag([t₁ t₂], [t₁ t₂]) (6 × 4, orthonormal), Tᵀ is a left inverse of a basis B of
        // that range (Tᵀ B = I), so P = B S Bᵀ with S = Tᵀ P T, and with e = B c, c = Tᵀ e,
        // eᵀ P⁺ e = cᵀ S⁻¹ c exactly: a 4 × 4 Cholesky in place of the 6 × 6
        // eigen-decomposition (the form the fallback keeps for an S that is not numerically
        // positive definite).
        let mut basis = [Vector3::zeros(); 2];
        let mut k = 0;
        Vector3::orthonormal_subspace_basis(&[self.x.fixed_rows::<3>(0).into_owned()], |t| {
            basis[k] = *t;
            k += 1;
            k < 2
        });
        if k == 2 {
            let mut t = SMatrix::<f64, 6, 4>::zeros();
            for (i, b) in basis.iter().enumerate() {
                t.fixed_view_mut::<3, 1>(0, i).copy_from(b);
                t.fixed_view_mut::<3, 1>(3, i + 2).copy_from(b);
            }
            let s = t.transpose() * self.p * t;
            if let Some(chol) = s.cholesky() {
                let c = t.transpose() * e;
                let value = c.dot(&chol.solve(&c));
                if value.is_finite() {
                    return value;
                }
            }
        }
        self.nees_by_eigen(&e)
    }

    /// eᵀ P⁺ e over P's eigen-decomposition (P is symmetric, so its pseudo-inverse is that of
    /// its eigenvalues above the tolerance: Σ (vᵢᵀe)²/λᵢ). A non-finite covariance gives NaN:
    /// `symmetric_eigen6` refuses it.
    fn nees_by_eigen(&self, e: &Vector6<f64>) -> f64 {
        let scale = self.p.norm().max(f64::MIN_POSITIVE);
        let tolerance = 1e-9 * scale;
        symmetric_eigen6(&self.p).map_or(f64::NAN, |eigen| {
            eigen
                .eigenvalues
                .iter()
                .zip(eigen.eigenvectors.column_iter())
                .filter(|(lambda, _)| **lambda > tolerance)
                .map(|(lambda, v)| v.dot(e).powi(2) / lambda)
                .sum()
        })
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

    /// Whether the gain has a covariance of its own (an adaptive filter).
    fn dual(&self) -> bool {
        self.adaptation.is_some()
    }

    /// One process step of `dt` from `(x, p)` with `input` held; the gain's covariance `pg`
    /// too when it has its own.
    fn propagate(
        &self,
        x: &mut Vector6<f64>,
        p: &mut Matrix6<f64>,
        pg: &mut Matrix6<f64>,
        input: &CableInput,
        dt: f64,
    ) {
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
        let j = retract(x);
        let next = phi * *p * phi.transpose() + white_noise(&pi, self.q, dt);
        *p = j * next * j.transpose();
        *p = (*p + p.transpose()) * 0.5;
        if self.dual() {
            let next = phi * *pg * phi.transpose() + white_noise(&pi, self.q_gain, dt);
            *pg = j * next * j.transpose();
            *pg = (*pg + pg.transpose()) * 0.5;
        }
    }

    /// `process_noise = "auto"`: one detection's normalised innovation (`ratio`, NIS over its
    /// degrees of freedom, in the tangent plane) moves the noise.
    ///
    /// Covariance matching: the error model's density q is scaled so that the running mean
    /// of NIS/dof over [`NIS_WINDOW`] is one, by `(q/q₀)² ← (q/q₀)² · mean^(Δt/τ)` with
    /// τ = [`ADAPTATION_TIME`], within [`ADAPTED_RANGE`]. A filter whose model misses more
    /// of ξ̈ than q says sees larger innovations and raises q; one that overstates it lowers
    /// it. Detections outside the gate count too (capped): a filter that has lost its cable
    /// must widen, not ignore what it sees.
    ///
    /// The NIS that moves q is not this filter's own but its twin's: a copy on the same inputs
    /// and detections whose gain is that of q itself. Covariance matching holds for a filter
    /// whose gain is that of its model; under a gain of a much larger density (below) the
    /// filter follows its detections so closely that its innovations are mostly their noise,
    /// and q barely moves them: matched on them, q sinks (to half the truth's on a cable
    /// whose gain follows a 7 rad/s mode, `tests/filters.rs`), and with it the covariance
    /// reported for the cable's rate. The twin's innovations carry q at full weight.
    ///
    /// The gain is computed with its own density, the largest error density of the last
    /// [`GAIN_MEMORY`] seconds. Why two: the error that (29) misses on a team whose payload
    /// has a fast yaw (or swing) mode is the attach point's acceleration in that mode, which
    /// the controller's a_k,c does not contain. A filter with the error density of a calm,
    /// well-damped flight follows the mode with a lag, the cable controllers act late, and
    /// the mode is fed, not damped, until it oscillates and the error is large (the density
    /// that is consistent then is 10–20 times the calm one). With the gain of that larger
    /// density the cable estimates follow the mode and the flight is calm again; the error
    /// density falls back, and with it the covariance the filter reports, which is the error
    /// covariance of the filter with that (now suboptimal) gain: both covariances are updated
    /// with the same gain in Joseph form, which is exact for any gain.
    fn adapt(&mut self, stamp: f64, ratios: Option<(f64, f64)>, adapting: Option<(f64, f64)>) {
        if let Some((ratio, position_ratio)) = ratios {
            if ratio.is_finite() && position_ratio.is_finite() {
                self.innovations.0 += position_ratio.min(NIS_RATIO_CAP);
                self.innovations.1 += ratio.min(NIS_RATIO_CAP);
                self.innovations.2 += 1;
            }
        }
        let Some((_, position_ratio)) = adapting else {
            return;
        };
        let Some(a) = self.adaptation.as_mut() else {
            return;
        };
        let dt = a
            .last
            .map_or(0.0, |last| (stamp - last).clamp(0.0, MAX_ADAPTATION_GAP));
        a.last = Some(stamp);
        if !a.active || !position_ratio.is_finite() {
            return;
        }
        a.nis_ratio +=
            (position_ratio.min(NIS_RATIO_CAP) - a.nis_ratio) * (dt / NIS_WINDOW).min(1.0);
        let (low, high) = ADAPTED_RANGE;
        a.scale = (a.scale * a.nis_ratio.powf(dt / ADAPTATION_TIME)).clamp(low * low, high * high);
        self.q = a.nominal * a.scale.sqrt();
        self.q_gain = self
            .q
            .max(self.q_gain * (-dt / GAIN_MEMORY).exp())
            .max(self.gain_floor);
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
        checks::vector("angular_velocity", &input.angular_velocity)?;
        let twin_failed = self.twin.as_mut().is_some_and(|twin| {
            twin.q = self.q;
            twin.q_gain = self.q;
            twin.predict(t, input).is_err()
        });
        let dt = t - self.time;
        if dt <= 0.0 {
            self.last_input = Some(*input);
            if twin_failed {
                self.restart_twin();
            }
            return Ok(());
        }
        let held = self.last_input.unwrap_or(*input);
        let (mut x, mut p, mut pg) = (self.x, self.p, self.p_gain);
        self.propagate(&mut x, &mut p, &mut pg, &held, dt);
        Self::check_step(&x, &p, t, "process update")?;
        Self::check_step(&x, &pg, t, "process update")?;
        if self.history.len() == self.capacity {
            self.history.pop_front();
        }
        self.history.push_back(Step {
            start: self.time,
            end: t,
            x: self.x,
            p: self.p,
            p_gain: self.p_gain,
            input: held,
        });
        self.x = x;
        self.p = p;
        self.p_gain = pg;
        self.time = t;
        self.last_input = Some(*input);
        if twin_failed {
            self.restart_twin();
        }
        Ok(())
    }

    /// Starts the twin again from this filter's state, covariance and history (the error
    /// model's covariance standing for the twin's own), after a step of the twin could not be
    /// held. The twin only measures innovations for the adaptation: its failure costs the
    /// adaptation a detection, never the filter its estimate.
    fn restart_twin(&mut self) {
        let Some(twin) = self.twin.as_mut() else {
            return;
        };
        twin.time = self.time;
        twin.x = self.x;
        twin.p = self.p;
        twin.p_gain = self.p;
        twin.last_input = self.last_input;
        twin.history.clear();
        twin.history
            .extend(self.history.iter().map(|s| Step { p_gain: s.p, ..*s }));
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
        // The twin's innovation is the one the adaptation reads (none when the twin could
        // not take the detection: it is started again below).
        let (twin_ratio, twin_failed) = match self.twin.as_mut() {
            Some(twin) => {
                twin.q = self.q;
                twin.q_gain = self.q;
                twin.last_ratio = None;
                let failed = twin.update(m).is_err();
                (Some(twin.last_ratio.filter(|_| !failed)), failed)
            }
            None => (None, false),
        };
        // The step that contains the stamp, or the present.
        let index = self
            .history
            .iter()
            .rposition(|s| s.start <= m.stamp && m.stamp < s.end);
        let (mut x, mut p, mut pg, input, start_of_replay) = match index {
            None if m.stamp >= self.time => match self.last_input {
                Some(input) => (self.x, self.p, self.p_gain, input, None),
                None => return Ok(Update::TooOld),
            },
            None => return Ok(Update::TooOld),
            Some(i) => {
                let s = self.history[i];
                let (mut x, mut p, mut pg) = (s.x, s.p, s.p_gain);
                self.propagate(&mut x, &mut p, &mut pg, &s.input, m.stamp - s.start);
                (x, p, pg, s.input, Some(i))
            }
        };
        let (mut outcome, mut ratio) = self.measure(&mut x, &mut p, &mut pg, m, &input);
        if self.recovery_due(m, &input, outcome) {
            // The inflation that takes the detection to 1/RECOVERY_MARGIN of the gate: S =
            // f H P Hᵀ + R, so one factor f = margin · NIS / gate may fall short where R is a
            // sizeable part of S; each retry multiplies it by what is still missing (the NIS
            // falls towards 0 as f grows, H having full rank on the tangent plane).
            let gate = if m.rate.is_some() {
                self.gate6
            } else {
                self.gate3
            };
            let (p0, pg0) = (p, pg);
            let mut factor = 1.0;
            for _ in 0..RECOVERY_TRIES {
                let Update::Rejected { nis } = outcome else {
                    break;
                };
                factor *= (RECOVERY_MARGIN * nis / gate).max(RECOVERY_MARGIN);
                p = p0 * factor;
                pg = pg0 * factor;
                (outcome, ratio) = self.measure(&mut x, &mut p, &mut pg, m, &input);
            }
            if let Some(r) = self.recovery.as_mut() {
                if outcome.applied() {
                    r.count += 1;
                    r.refused = 0;
                    r.last = None;
                } else {
                    // Still refused (and the filter left as it was): the next agreeing
                    // detection tries again.
                    r.refused = RECOVERY_FRAMES - 1;
                }
            }
        }
        self.last_ratio = ratio;
        let adapting = twin_ratio.unwrap_or(ratio);
        if !outcome.applied() {
            self.adapt(m.stamp, ratio, adapting);
            if twin_failed {
                self.restart_twin();
            }
            return Ok(outcome);
        }
        if let Some(i) = start_of_replay {
            // Finish the step that contained the stamp, then repeat the later ones, keeping
            // what they held to undo them if the result cannot be held.
            let end = self.history[i].end;
            self.propagate(&mut x, &mut p, &mut pg, &input, end - m.stamp);
            self.undo.clear();
            for j in i + 1..self.history.len() {
                let s = self.history[j];
                self.undo.push((s.x, s.p, s.p_gain));
                self.history[j].x = x;
                self.history[j].p = p;
                self.history[j].p_gain = pg;
                self.propagate(&mut x, &mut p, &mut pg, &s.input, s.end - s.start);
            }
            let checked = Self::check_step(&x, &p, self.time, "measurement update")
                .and_then(|()| Self::check_step(&x, &pg, self.time, "measurement update"));
            if let Err(e) = checked {
                for (j, (x, p, pg)) in (i + 1..).zip(self.undo.drain(..)) {
                    self.history[j].x = x;
                    self.history[j].p = p;
                    self.history[j].p_gain = pg;
                }
                return Err(e);
            }
        } else {
            Self::check_step(&x, &p, self.time, "measurement update")?;
            Self::check_step(&x, &pg, self.time, "measurement update")?;
        }
        self.x = x;
        self.p = p;
        self.p_gain = pg;
        self.adapt(m.stamp, ratio, adapting);
        if twin_failed {
            self.restart_twin();
        }
        Ok(outcome)
    }

    /// Keeps the run of refused detections (see [`RECOVERY_FRAMES`]); true when this one ends
    /// a run long enough for the filter to inflate its covariance and fuse it.
    fn recovery_due(&mut self, m: &AttachMeasurement, input: &CableInput, outcome: Update) -> bool {
        let Some(r) = self.recovery.as_mut() else {
            return false;
        };
        match outcome {
            Update::Rejected { nis } if nis.is_finite() => {}
            Update::Applied { .. } => {
                r.refused = 0;
                r.last = None;
                return false;
            }
            _ => return false,
        }
        let direction = (input.attitude * m.position).normalize();
        let sigma = m
            .position_covariance
            .symmetric_eigenvalues()
            .max()
            .max(0.0)
            .sqrt()
            / self.length;
        let agrees = r.last.is_some_and(|(stamp, last, last_sigma)| {
            let turn = direction.angle(&last);
            turn <= r.swing_rate * (m.stamp - stamp).abs() + 3.0 * sigma.hypot(last_sigma)
        });
        r.refused = if agrees { r.refused + 1 } else { 1 };
        r.last = Some((m.stamp, direction, sigma));
        r.refused >= RECOVERY_FRAMES
    }

    /// Times the covariance was inflated to take a run of refused detections (see
    /// [`RECOVERY_FRAMES`]).
    #[must_use]
    pub fn recoveries(&self) -> usize {
        self.recovery.map_or(0, |r| r.count)
    }

    /// (30) at `(x, p)` with the attitude and rate of `input`; with an adaptive filter also the
    /// detection's NIS over its degrees of freedom in the tangent plane (see [`Self::adapt`]).
    fn measure(
        &self,
        x: &mut Vector6<f64>,
        p: &mut Matrix6<f64>,
        pg: &mut Matrix6<f64>,
        m: &AttachMeasurement,
        input: &CableInput,
    ) -> (Update, Option<(f64, f64)>) {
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
        // The tangent plane of the sphere at the prediction, in B: both the position
        // innovation and the attach point's rate lie in it, the radial axis carries no error.
        let tangent = tangent_basis(&(hp / l));
        let position_ratio;
        let (outcome, delta, ratio) = match m.rate {
            None => {
                let mut h = SMatrix::<f64, 3, 6>::zeros();
                h.fixed_view_mut::<3, 3>(0, 0).copy_from(&(rt * l));
                let r = &m.position_covariance;
                let ratio = tangent_nis(&nu_p, &(h * *p * h.transpose() + r), &tangent);
                position_ratio = ratio;
                if self.dual() {
                    let (o, d) = kalman_update_with_gain(p, pg, &nu_p, &h, r, self.gate3);
                    (o, d, Some(ratio))
                } else {
                    let (o, d) = kalman_update(p, &nu_p, &h, r, self.gate3);
                    (o, d, Some(ratio))
                }
            }
            Some((rate, rate_cov, cross)) => {
                let omega = hat(&input.angular_velocity);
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
                let mut t = SMatrix::<f64, 4, 6>::zeros();
                t.fixed_view_mut::<2, 3>(0, 0).copy_from(&tangent);
                t.fixed_view_mut::<2, 3>(2, 3).copy_from(&tangent);
                let s_e = h * *p * h.transpose() + r;
                let ratio = tangent_nis(&nu, &s_e, &t);
                position_ratio =
                    tangent_nis(&nu_p, &s_e.fixed_view::<3, 3>(0, 0).into_owned(), &tangent);
                if self.dual() {
                    let (o, d) = kalman_update_with_gain(p, pg, &nu, &h, &r, self.gate6);
                    (o, d, Some(ratio))
                } else {
                    let (o, d) = kalman_update(p, &nu, &h, &r, self.gate6);
                    (o, d, Some(ratio))
                }
            }
        };
        if outcome.applied() {
            *x += delta;
            let j = retract(x);
            *p = j * *p * j.transpose();
            if self.dual() {
                *pg = j * *pg * j.transpose();
            }
        }
        (outcome, ratio.map(|r| (r, position_ratio)))
    }
}

/// The covariance that white ξ̈ noise of density `q` in the tangent plane (projector `pi`)
/// adds over `dt`: `q² [[Π dt³/3, Π dt²/2], [Π dt²/2, Π dt]]`.
fn white_noise(pi: &Matrix3<f64>, q: f64, dt: f64) -> Matrix6<f64> {
    let q2 = q * q;
    let mut qd = Matrix6::zeros();
    qd.fixed_view_mut::<3, 3>(0, 0)
        .copy_from(&(pi * (q2 * dt.powi(3) / 3.0)));
    qd.fixed_view_mut::<3, 3>(0, 3)
        .copy_from(&(pi * (q2 * dt * dt / 2.0)));
    qd.fixed_view_mut::<3, 3>(3, 0)
        .copy_from(&(pi * (q2 * dt * dt / 2.0)));
    qd.fixed_view_mut::<3, 3>(3, 3).copy_from(&(pi * (q2 * dt)));
    qd
}

/// Two orthonormal rows spanning the plane orthogonal to the unit vector `n`.
fn tangent_basis(n: &Vector3<f64>) -> SMatrix<f64, 2, 3> {
    let axis = if n.x.abs() <= n.y.abs() && n.x.abs() <= n.z.abs() {
        Vector3::x()
    } else if n.y.abs() <= n.z.abs() {
        Vector3::y()
    } else {
        Vector3::z()
    };
    let b1 = n.cross(&axis).normalize();
    let b2 = n.cross(&b1);
    let mut t = SMatrix::<f64, 2, 3>::zeros();
    t.row_mut(0).copy_from(&b1.transpose());
    t.row_mut(1).copy_from(&b2.transpose());
    t
}

/// `(Tν)ᵀ (T S Tᵀ)⁻¹ (Tν) / D`: the NIS of the innovation `nu` (covariance `s`) in the subspace
/// of the rows of `t`, over its dimension D; NaN when that covariance is singular.
fn tangent_nis<const M: usize, const D: usize>(
    nu: &SVector<f64, M>,
    s: &SMatrix<f64, M, M>,
    t: &SMatrix<f64, D, M>,
) -> f64 {
    let v = t * nu;
    (t * s * t.transpose())
        .cholesky()
        .map_or(f64::NAN, |c| v.dot(&c.solve(&v)) / D as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hanging_input(mass: f64) -> CableInput {
        CableInput {
            thrust: Vector3::z() * (mass * 9.81),
            acceleration: Vector3::z() * 9.81,
            attitude: Rotation3::identity(),
            angular_velocity: Vector3::zeros(),
        }
    }

    #[test]
    fn a_twin_that_fails_is_started_again_and_the_filter_goes_on() {
        let (mass, length, dt) = (0.25, 0.5, 0.004);
        let mut ekf = CableEkf::new(mass, length, &CableFilter::default(), dt).unwrap();
        // A gain of its own, so that the twin's covariance is not the filter's.
        ekf.follow_mode(7.0, 0.002, 0.04).unwrap();
        ekf.set_adapting(true);
        let input = hanging_input(mass);
        let detection = |stamp: f64, x: f64| AttachMeasurement {
            stamp,
            position: Vector3::new(x, 0.0, -length),
            position_covariance: Matrix3::identity() * 1e-6,
            rate: None,
        };
        for i in 1..=40 {
            ekf.predict(f64::from(i) * dt, &input).unwrap();
        }
        ekf.update(&detection(19.5 * dt, 0.0)).unwrap();
        let mut sound = ekf.clone();
        // A twin whose cable turns faster than any cable: its next step cannot be held.
        ekf.twin.as_mut().unwrap().x[3] = 2.0 * MAX_CABLE_RATE;
        ekf.predict(41.0 * dt, &input).unwrap();
        sound.predict(41.0 * dt, &input).unwrap();
        let twin = ekf.twin.as_ref().unwrap();
        assert!(twin.x == ekf.x && twin.p == ekf.p && twin.time == ekf.time);
        assert_eq!(twin.history.len(), ekf.history.len());
        assert_ne!(
            sound.twin.as_ref().unwrap().p,
            sound.p,
            "a sound twin runs on its own gain"
        );
        // The filter itself went on as if its twin had not failed.
        assert_eq!((ekf.x, ekf.p), (sound.x, sound.p));
        assert!(ekf.update(&detection(39.5 * dt, 0.003)).unwrap().applied());
    }

    proptest::proptest! {
        /// The tangent-space Cholesky form of the NEES equals the 6 × 6 pseudo-inverse form on
        /// the covariances a filter reaches: from a random reset, through process steps under a
        /// random swinging input and detections off the cable, against a random true state.
        #[test]
        fn the_nees_in_the_tangent_basis_equals_the_pseudo_inverse_form(
            tilt in proptest::array::uniform3(-0.6f64..0.6),
            rate in proptest::array::uniform3(-2.0f64..2.0),
            truth_xi in proptest::array::uniform3(-0.3f64..0.3),
            truth_rate in proptest::array::uniform3(-1.0f64..1.0),
            push in proptest::array::uniform3(-3.0f64..3.0),
            sigmas in (1e-4f64..0.5, 1e-3f64..3.0),
            steps in 0usize..60,
        ) {
            let (mass, length, dt) = (0.25, 0.5, 0.004);
            let mut ekf = CableEkf::new(mass, length, &CableFilter::default(), dt).unwrap();
            let xi = (Vector3::new(tilt[0], tilt[1], -1.0 + tilt[2] * 0.1)).normalize();
            let xi_dot = Vector3::from(rate);
            ekf.reset(0.0, &xi, &xi_dot, sigmas.0, sigmas.1).unwrap();
            let mut input = hanging_input(mass);
            input.thrust += Vector3::from(push);
            for i in 1..=steps {
                let t = i as f64 * dt;
                ekf.predict(t, &input).unwrap();
                if i % 8 == 0 {
                    let seen = ekf.state().fixed_rows::<3>(0) * length + Vector3::from(truth_xi) * 0.05;
                    let _ = ekf.update(&AttachMeasurement {
                        stamp: t,
                        position: seen,
                        position_covariance: Matrix3::identity() * 1e-5,
                        rate: None,
                    });
                }
            }
            let true_xi = (ekf.state().fixed_rows::<3>(0) + Vector3::from(truth_xi)).normalize();
            let true_rate = Vector3::from(truth_rate);
            let mut truth = Vector6::zeros();
            truth.fixed_rows_mut::<3>(0).copy_from(&true_xi);
            truth.fixed_rows_mut::<3>(3).copy_from(&true_rate);
            let e = tangent_projector(&ekf.x) * (truth - ekf.x);
            let fast = ekf.nees(&true_xi, &true_rate);
            let reference = ekf.nees_by_eigen(&e);
            proptest::prop_assert!(fast.is_finite() && reference.is_finite());
            proptest::prop_assert!(
                (fast - reference).abs() <= 1e-6 * reference.abs().max(1.0),
                "Cholesky form {fast}, pseudo-inverse form {reference}"
            );
        }
    }
}

//! The payload's error-state Kalman filter, (21)–(24).
//!
//! Nominal state `X = [x_L, q_L, ẋ_L, Ω_L]` with the constant-velocity model (22); error state
//! `[δx, δΘ, δv, δΩ]` with `q = q̂ ⊗ exp(δΘ)` (local, body-frame attitude error, as in Solà's
//! "Quaternion kinematics for the error-state Kalman filter"). The measurement (24) is the pose
//! computed from the attach points the robots share, (18)–(20) or the Procrustes fit.
//!
//! Beyond the paper, the error state carries six more entries: the bias `[β_x, β_Θ]` that the
//! robots' VIO drift puts into that pose measurement. Each robot's VIO drifts slowly, so the
//! pose computed from their attach points is off by an error that lasts for minutes; treated as
//! white noise it would make the filter ever more confident of a pose that is off by the drift.
//! With the bias as a random walk whose growth the caller gives (from the robots' drift
//! specification and how fast they travel), the covariance of `x_L` and `q_L` keeps the drift's
//! uncertainty. The bias is not observable on its own: the filter tracks `pose + bias` and
//! knows how little it knows of each part.
//!
//! One more error state, the robots' mean VIO heading error ψ̄ (see
//! [`PayloadEskf::set_heading_drift`]), carries what that drift does to both measurements at
//! once: a VIO frame turned by ψ turns the displacements and the velocities it reports alike,
//! so the velocity measurement is not free of the drift, and integrating it does not pin the
//! position.
//!
//! Six more, `[γ_v, γ_Ω]`, carry the part of the velocity measurement's error that lasts
//! (see [`PayloadEskf::update_velocity_correlated`]): each robot's cable rate `l ξ̇` changes
//! its error only when that robot's camera sees its tag, so the rigid velocity fitted from
//! the attach points is off by an error that holds for about a camera frame, many control
//! steps. Fused as white noise it would be counted once per step; inflated by the steps of a
//! frame (the older remedy) it makes the filter claim a velocity error that large at every
//! instant, when the error of one instant is only the frame's. As a first-order Gauss–Markov
//! state of its own, with the cables' covariance as its stationary covariance and half a
//! frame as its correlation time, the velocity's covariance is the instant's and the
//! position, which integrates the velocity, keeps the frame-long memory of its error.
//!
//! Every call refuses non-finite inputs, and a step whose result is not finite or leaves the
//! domain of [`PayloadBounds`] is undone and reported as [`Error::Diverged`].
//!
//! The covariance propagation uses the sparsity of the transition (identity plus a few 3 × 3
//! blocks); the updates go through the shared Joseph-form update of `kalman.rs`, on
//! fixed-size matrices (no heap).

use nalgebra::{Cholesky, Matrix3, Matrix6, SMatrix, UnitQuaternion, Vector3, Vector6};

use super::checks;
use super::kalman::{chi_square_quantile, kalman_update_on_states, times_sparse_transpose, Update};
use crate::config::PayloadFilter;
use crate::error::{Error, Result};
use crate::math::hat;

/// The domain of the payload filter's numbers: a state or a 1σ beyond these is not a payload
/// carried by quadrotors on cables, and means the filter has diverged. Initial uncertainties
/// and process noise densities above them are refused.
pub struct PayloadBounds;

impl PayloadBounds {
    /// Distance of the payload from the origin of the plan, m (1000 km).
    pub const DISTANCE: f64 = 1.0e6;
    /// Speed, m/s, and 1σ of a velocity; also the largest process noise on ẍ_L (m/s² per √Hz,
    /// the velocity's 1σ after one second without a measurement).
    pub const SPEED: f64 = 1.0e3;
    /// Angular speed, rad/s, and the largest process noise on Ω̇_L (rad/s² per √Hz).
    pub const ANGULAR_SPEED: f64 = 1.0e3;
    /// 1σ of the attitude, rad: beyond π nothing is known of it.
    pub const ATTITUDE_SIGMA: f64 = std::f64::consts::PI;
}

const NAME: &str = "payload ESKF";

/// Size of the error state.
pub const ERROR_DIM: usize = 25;
const X: usize = 0;
const TH: usize = 3;
const V: usize = 6;
const W: usize = 9;
const BX: usize = 12;
const BT: usize = 15;
/// The robots' mean VIO heading error ψ̄ (rad, about e3).
const PSI: usize = 18;
/// The lasting (cable) part of the velocity measurement's error, `[γ_v (m/s, I), γ_Ω (rad/s,
/// L)]`.
const GV: usize = 19;
const GW: usize = 22;

type Cov = SMatrix<f64, ERROR_DIM, ERROR_DIM>;

/// The payload's pose, velocity and angular velocity as the filter holds them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PayloadState {
    /// x_L, m in I.
    pub position: Vector3<f64>,
    /// q_L, L to I.
    pub attitude: UnitQuaternion<f64>,
    /// ẋ_L, m/s in I.
    pub velocity: Vector3<f64>,
    /// Ω_L, rad/s in L.
    pub angular_velocity: Vector3<f64>,
}

/// The payload ESKF of the module documentation.
#[derive(Debug, Clone)]
pub struct PayloadEskf {
    time: f64,
    state: PayloadState,
    bias_position: Vector3<f64>,
    bias_attitude: Vector3<f64>,
    heading: f64,
    /// Variance ψ̄ gains per second, rad²/s, and the point about which the VIOs' headings turn
    /// their reports (the payload's position when they started), m in I.
    heading_growth: f64,
    heading_origin: Vector3<f64>,
    /// The lasting part of the velocity measurement's error `[γ_v, γ_Ω]`, its stationary
    /// covariance and its correlation time, s (zero: no such part).
    velocity_error: Vector6<f64>,
    velocity_error_cov: Matrix6<f64>,
    velocity_error_time: f64,
    p: Cov,
    sigma_a: f64,
    sigma_alpha: f64,
    gate: f64,
}

/// Refuses a state with a non-finite number.
fn check_state(state: &PayloadState) -> Result<()> {
    checks::vector("position", &state.position)?;
    checks::matrix("attitude", &state.attitude.coords)?;
    checks::vector("velocity", &state.velocity)?;
    checks::vector("angular_velocity", &state.angular_velocity)
}

/// Applies the error transition `Φ` (identity but for `δx += dt δv`,
/// `δΘ ← E δΘ + dt δΩ` and `γ ← φ γ`) to the rows of `m`, in the columns `columns` (the
/// others are zero, and stay so). Each entry is the one the dense block products give, bit for
/// bit: `E δΘ` summed over E's columns in order, as nalgebra's product sums them.
fn transition_rows(m: &mut Cov, e: &Matrix3<f64>, dt: f64, phi: f64, columns: &[usize]) {
    for &j in columns {
        for i in 0..6 {
            m[(GV + i, j)] *= phi;
        }
        let th = [m[(TH, j)], m[(TH + 1, j)], m[(TH + 2, j)]];
        for i in 0..3 {
            m[(X + i, j)] += m[(V + i, j)] * dt;
            let turned = e[(i, 2)] * th[2] + (e[(i, 1)] * th[1] + e[(i, 0)] * th[0]);
            m[(TH + i, j)] = turned + m[(W + i, j)] * dt;
        }
    }
}

/// The error states whose row and column of `p` are not all zero, in order, and how many there
/// are: the others nothing has made uncertain yet (the drift states a profile leaves off), and
/// the transition and the updates leave them zero. A state is uncertain once its variance is
/// not zero; one whose variance is zero is checked entry by entry (its row and column), so that
/// no non-zero entry is ever left out.
fn uncertain_states(p: &Cov) -> ([usize; ERROR_DIM], usize) {
    let mut uncertain = [false; ERROR_DIM];
    for (i, u) in uncertain.iter_mut().enumerate() {
        *u = p[(i, i)] != 0.0 || (0..ERROR_DIM).any(|j| p[(i, j)] != 0.0 || p[(j, i)] != 0.0);
    }
    // Closed under the transition: Φ carries δv into δx and δΩ into δΘ, so a position or
    // attitude left certain while its rate is not becomes uncertain in the step.
    for (to, from) in [(X, V), (TH, W)] {
        if (from..from + 3).any(|i| uncertain[i]) {
            uncertain[to..to + 3].fill(true);
        }
    }
    let mut states = [0usize; ERROR_DIM];
    let mut count = 0;
    for (i, u) in uncertain.iter().enumerate() {
        if *u {
            states[count] = i;
            count += 1;
        }
    }
    (states, count)
}

impl PayloadEskf {
    /// The filter at time `t` at `state`, with 1σ `sigmas` on each axis of
    /// `[δx, δΘ, δv, δΩ]` (m, rad, m/s, rad/s) and no bias yet. Refused (`InvalidInput`,
    /// naming the value) when a number is not finite or beyond [`PayloadBounds`], or the gate
    /// is not a probability.
    pub fn new(
        t: f64,
        state: &PayloadState,
        sigmas: [f64; 4],
        filter: &PayloadFilter,
    ) -> Result<Self> {
        checks::time("t", t)?;
        check_state(state)?;
        let limits = [
            ("position", PayloadBounds::DISTANCE, "m"),
            ("attitude", PayloadBounds::ATTITUDE_SIGMA, "rad"),
            ("velocity", PayloadBounds::SPEED, "m/s"),
            ("angular velocity", PayloadBounds::ANGULAR_SPEED, "rad/s"),
        ];
        for (i, (sigma, (what, max, unit))) in sigmas.iter().zip(limits).enumerate() {
            checks::sigma(
                &format!("sigmas[{i}] (the 1σ of the {what})"),
                *sigma,
                max,
                unit,
            )?;
        }
        checks::sigma(
            "process_acceleration",
            filter.process_acceleration,
            PayloadBounds::SPEED,
            "m/s² per √Hz",
        )?;
        checks::sigma(
            "process_angular_acceleration",
            filter.process_angular_acceleration,
            PayloadBounds::ANGULAR_SPEED,
            "rad/s² per √Hz",
        )?;
        checks::probability("gate", filter.gate)?;
        let mut p = Cov::zeros();
        for (block, sigma) in sigmas.iter().enumerate() {
            for i in 0..3 {
                p[(3 * block + i, 3 * block + i)] = sigma * sigma;
            }
        }
        Ok(Self {
            time: t,
            state: *state,
            bias_position: Vector3::zeros(),
            bias_attitude: Vector3::zeros(),
            heading: 0.0,
            heading_growth: 0.0,
            heading_origin: Vector3::zeros(),
            velocity_error: Vector6::zeros(),
            velocity_error_cov: Matrix6::zeros(),
            velocity_error_time: 0.0,
            p,
            sigma_a: filter.process_acceleration,
            sigma_alpha: filter.process_angular_acceleration,
            gate: chi_square_quantile(6, filter.gate),
        })
    }

    /// `Ok` when the filter's numbers are finite and within [`PayloadBounds`] (the biases
    /// count with the pose they bias); else, as [`Error::Diverged`], what went wrong in `step`.
    fn check_step(&self, step: &str) -> Result<()> {
        let s = &self.state;
        let finite = checks::all_finite(&s.position)
            && checks::all_finite(&s.attitude.coords)
            && checks::all_finite(&s.velocity)
            && checks::all_finite(&s.angular_velocity)
            && checks::all_finite(&self.bias_position)
            && checks::all_finite(&self.bias_attitude)
            && checks::all_finite(&self.velocity_error)
            && checks::all_finite(&self.p);
        let sigma = |block: usize| {
            (0..3)
                .map(|i| self.p[(block + i, block + i)])
                .sum::<f64>()
                .max(0.0)
                .sqrt()
        };
        let reason = if !finite {
            Some("its state or covariance is not finite".to_owned())
        } else {
            [
                ("position", s.position.norm(), PayloadBounds::DISTANCE, "m"),
                (
                    "position bias",
                    self.bias_position.norm(),
                    PayloadBounds::DISTANCE,
                    "m",
                ),
                ("speed", s.velocity.norm(), PayloadBounds::SPEED, "m/s"),
                (
                    "angular speed",
                    s.angular_velocity.norm(),
                    PayloadBounds::ANGULAR_SPEED,
                    "rad/s",
                ),
                ("1σ of the position", sigma(X), PayloadBounds::DISTANCE, "m"),
                (
                    "1σ of the attitude",
                    sigma(TH),
                    PayloadBounds::ATTITUDE_SIGMA,
                    "rad",
                ),
                ("1σ of the velocity", sigma(V), PayloadBounds::SPEED, "m/s"),
                (
                    "1σ of the angular velocity",
                    sigma(W),
                    PayloadBounds::ANGULAR_SPEED,
                    "rad/s",
                ),
            ]
            .iter()
            .find(|(_, value, max, _)| value > max)
            .map(|(what, value, max, unit)| {
                format!("its {what} reached {value:.4e} {unit} (at most {max:?})")
            })
        };
        reason.map_or(Ok(()), |r| {
            Err(Error::Diverged {
                filter: NAME,
                reason: format!("after the {step}, {r}; the step was undone"),
                time: self.time,
            })
        })
    }

    /// The robots' VIO heading drift: `growth` (rad²/s) is the variance their mean heading
    /// error ψ̄ gains per second, `origin` (m, I) the payload's position when their VIOs
    /// started. A VIO whose frame has turned by ψ about e3 reports its displacement from its
    /// start turned by ψ, and its velocity too: the pose measurement is off by
    /// `ψ̄ e3 × (x_L − origin)` and the velocity measurement by `ψ̄ e3 × ẋ_L` (the payload's
    /// translation; what its rotation adds is of second order). The filter carries ψ̄ as an
    /// error state of its own, so that the velocities, which would otherwise pin the position
    /// they integrate, share the heading's uncertainty with it. Zero growth (the default)
    /// leaves ψ̄ at zero.
    /// `variance` (rad²) is ψ̄'s variance now (what the headings drifted before the filter
    /// started).
    pub fn set_heading_drift(
        &mut self,
        growth: f64,
        origin: &Vector3<f64>,
        variance: f64,
    ) -> Result<()> {
        checks::vector("origin", origin)?;
        for (what, v) in [("growth", growth), ("variance", variance)] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::InvalidInput(format!(
                    "the heading drift's {what} must be finite and not negative, not {v}"
                )));
            }
        }
        self.heading_growth = growth;
        self.heading_origin = *origin;
        self.p[(PSI, PSI)] = variance;
        Ok(())
    }

    /// The estimated mean VIO heading error ψ̄, rad.
    #[must_use]
    pub fn heading_bias(&self) -> f64 {
        self.heading
    }

    /// The filter's time, s.
    #[must_use]
    pub fn time(&self) -> f64 {
        self.time
    }

    /// The payload's estimated state.
    #[must_use]
    pub fn state(&self) -> &PayloadState {
        &self.state
    }

    /// The estimated bias of the pose measurement, `[β_x (m), β_Θ (rad)]`.
    #[must_use]
    pub fn measurement_bias(&self) -> Vector6<f64> {
        let mut b = Vector6::zeros();
        b.fixed_rows_mut::<3>(0).copy_from(&self.bias_position);
        b.fixed_rows_mut::<3>(3).copy_from(&self.bias_attitude);
        b
    }

    /// The estimated lasting part of the velocity measurement's error, `[γ_v (m/s), γ_Ω
    /// (rad/s)]` (see [`Self::update_velocity_correlated`]).
    #[must_use]
    pub fn velocity_measurement_error(&self) -> Vector6<f64> {
        self.velocity_error
    }

    /// The error state's covariance, `[δx, δΘ, δv, δΩ, β_x, β_Θ, ψ̄, γ_v, γ_Ω]`.
    #[must_use]
    pub fn covariance(&self) -> &Cov {
        &self.p
    }

    /// The normalised estimation error squared of `[x, Θ, v, Ω]` (12 degrees of freedom)
    /// against a true state. For analysis; the filter never sees the truth.
    #[must_use]
    pub fn nees(&self, truth: &PayloadState) -> f64 {
        let s = &self.state;
        let mut e = SMatrix::<f64, 12, 1>::zeros();
        e.fixed_rows_mut::<3>(X)
            .copy_from(&(truth.position - s.position));
        e.fixed_rows_mut::<3>(TH)
            .copy_from(&(s.attitude.inverse() * truth.attitude).scaled_axis());
        e.fixed_rows_mut::<3>(V)
            .copy_from(&(truth.velocity - s.velocity));
        e.fixed_rows_mut::<3>(W)
            .copy_from(&(truth.angular_velocity - s.angular_velocity));
        let p = self.p.fixed_view::<12, 12>(0, 0).into_owned();
        Cholesky::new(p).map_or(f64::NAN, |c| e.dot(&c.solve(&e)))
    }

    /// The NEES of each block of `[x, Θ, v, Ω]` alone (3 degrees of freedom each, their
    /// marginal covariances), for telling where a mismatch is.
    #[must_use]
    pub fn nees_parts(&self, truth: &PayloadState) -> [f64; 4] {
        let s = &self.state;
        let errors = [
            truth.position - s.position,
            (s.attitude.inverse() * truth.attitude).scaled_axis(),
            truth.velocity - s.velocity,
            truth.angular_velocity - s.angular_velocity,
        ];
        std::array::from_fn(|b| {
            let p = self.p.fixed_view::<3, 3>(3 * b, 3 * b).into_owned();
            Cholesky::new(p).map_or(f64::NAN, |c| errors[b].dot(&c.solve(&errors[b])))
        })
    }

    /// The process update (22)–(23) to time `t`. `acceleration` is the payload's expected
    /// linear (m/s², I) and angular (rad/s², L) acceleration over the step, zero for the
    /// paper's constant-velocity model. `bias_growth` is the covariance the measurement's
    /// bias `[β_x, β_Θ]` gains per second (from the robots' VIO drift). Non-finite inputs are
    /// refused (`InvalidInput`); a step the filter cannot hold is undone (`Diverged`).
    pub fn predict(
        &mut self,
        t: f64,
        acceleration: &(Vector3<f64>, Vector3<f64>),
        bias_growth: &Matrix6<f64>,
    ) -> Result<()> {
        checks::time("t", t)?;
        checks::vector("acceleration", &acceleration.0)?;
        checks::vector("angular_acceleration", &acceleration.1)?;
        checks::matrix("bias_growth", bias_growth)?;
        let dt = t - self.time;
        if dt <= 0.0 {
            return Ok(());
        }
        let before = self.clone();
        self.predict_unchecked(t, dt, acceleration, bias_growth);
        self.check_step("process update")
            .inspect_err(|_| *self = before)
    }

    fn predict_unchecked(
        &mut self,
        t: f64,
        dt: f64,
        acceleration: &(Vector3<f64>, Vector3<f64>),
        bias_growth: &Matrix6<f64>,
    ) {
        let s = &mut self.state;
        let (a, alpha) = acceleration;
        s.position += s.velocity * dt + a * (0.5 * dt * dt);
        s.velocity += a * dt;
        let w = s.angular_velocity + alpha * (0.5 * dt);
        s.attitude *= UnitQuaternion::from_scaled_axis(w * dt);
        s.angular_velocity += alpha * dt;
        // Φ P Φᵀ: the transition on the rows, then on the columns (P is symmetric).
        let e = UnitQuaternion::from_scaled_axis(-w * dt)
            .to_rotation_matrix()
            .into_inner();
        // The velocity measurement's lasting error decays over its correlation time and is
        // renewed so that its variance stays the stationary one: φ = e^(−dt/τ), and
        // (1 − φ²) Σ_γ of new error per step.
        let phi = if self.velocity_error_time > 0.0 {
            (-dt / self.velocity_error_time).exp()
        } else {
            0.0
        };
        self.velocity_error *= phi;
        // Rows outside these stay zero through Φ P Φᵀ (the set is closed under Φ).
        let (states, count) = uncertain_states(&self.p);
        let states = &states[..count];
        transition_rows(&mut self.p, &e, dt, phi, states);
        for (a, &j) in states.iter().enumerate() {
            for &i in &states[..a] {
                self.p.swap((i, j), (j, i));
            }
        }
        transition_rows(&mut self.p, &e, dt, phi, states);
        let mut gamma = self.p.fixed_view_mut::<6, 6>(GV, GV);
        gamma += self.velocity_error_cov * (1.0 - phi * phi);
        // White acceleration (and angular acceleration) integrated over the step.
        for (pos, vel, sigma) in [(X, V, self.sigma_a), (TH, W, self.sigma_alpha)] {
            let q = sigma * sigma;
            for i in 0..3 {
                self.p[(pos + i, pos + i)] += q * dt.powi(3) / 3.0;
                self.p[(pos + i, vel + i)] += q * dt * dt / 2.0;
                self.p[(vel + i, pos + i)] += q * dt * dt / 2.0;
                self.p[(vel + i, vel + i)] += q * dt;
            }
        }
        let mut bias = self.p.fixed_view_mut::<6, 6>(BX, BX);
        bias += bias_growth * dt;
        self.p[(PSI, PSI)] += self.heading_growth * dt;
        self.time = t;
    }

    /// The measurement update (24) with a pose `(position, attitude)` computed from the
    /// attach points, whose error `[δx (I), δΘ (in L)]` has covariance `covariance`.
    /// Non-finite inputs are refused (`InvalidInput`); an update the filter cannot hold is
    /// undone (`Diverged`).
    pub fn update(
        &mut self,
        position: &Vector3<f64>,
        attitude: &UnitQuaternion<f64>,
        covariance: &Matrix6<f64>,
    ) -> Result<Update> {
        checks::vector("position", position)?;
        checks::matrix("attitude", &attitude.coords)?;
        checks::matrix("covariance", covariance)?;
        let s = &self.state;
        let mut nu = Vector6::zeros();
        let turn = Vector3::z().cross(&(s.position - self.heading_origin));
        nu.fixed_rows_mut::<3>(0)
            .copy_from(&(position - s.position - self.bias_position - turn * self.heading));
        let predicted = s.attitude * UnitQuaternion::from_scaled_axis(self.bias_attitude);
        nu.fixed_rows_mut::<3>(3)
            .copy_from(&(predicted.inverse() * attitude).scaled_axis());
        // H selects [δx + β_x + (e3 × (x − origin)) δψ; δΘ + β_Θ] (first order in the bias).
        self.fuse_checked(&nu, [(X, Some(BX)), (TH, Some(BT))], &turn, covariance)
    }

    /// A measurement of the payload's velocity `ẋ_L` (m/s, I) and angular velocity `Ω_L`
    /// (rad/s, L), from the velocities of the attach points, with the covariance of its error
    /// `[δv, δΩ]`, taken as white. The VIOs' position drift does not bias velocities, but their
    /// mean heading error ψ̄ turns the velocity with their frames. Checked as [`Self::update`]
    /// is.
    pub fn update_velocity(
        &mut self,
        velocity: &Vector3<f64>,
        angular_velocity: &Vector3<f64>,
        covariance: &Matrix6<f64>,
    ) -> Result<Update> {
        self.update_velocity_correlated(
            velocity,
            angular_velocity,
            covariance,
            &Matrix6::zeros(),
            0.0,
        )
    }

    /// [`Self::update_velocity`] for a measurement whose error is a white part of covariance
    /// `white` plus a lasting part `γ` of stationary covariance `lasting` and correlation time
    /// `correlation_time` (s): an error that holds for a time T and is then renewed has the
    /// integrated autocorrelation of a first-order Gauss–Markov process of time constant
    /// T / 2 (both put a weight T on the error's zero-frequency spectrum), so T / 2 is what a
    /// caller whose error holds for T gives. The filter carries γ as an error state; the
    /// measurement is `[v + γ_v; Ω + γ_Ω]` (and the heading's turn of v). A zero time or
    /// `lasting` makes it the white update. Checked as [`Self::update`] is; also refused when
    /// the time is negative or not finite.
    pub fn update_velocity_correlated(
        &mut self,
        velocity: &Vector3<f64>,
        angular_velocity: &Vector3<f64>,
        white: &Matrix6<f64>,
        lasting: &Matrix6<f64>,
        correlation_time: f64,
    ) -> Result<Update> {
        checks::vector("velocity", velocity)?;
        checks::vector("angular_velocity", angular_velocity)?;
        checks::matrix("covariance", white)?;
        checks::matrix("lasting", lasting)?;
        if !(correlation_time.is_finite() && correlation_time >= 0.0) {
            return Err(Error::InvalidInput(format!(
                "the correlation time must be finite and not negative, not {correlation_time}"
            )));
        }
        let covariance = white;
        let lasting = if correlation_time > 0.0 {
            (lasting + lasting.transpose()) * 0.5
        } else {
            Matrix6::zeros()
        };
        // The first lasting error starts at its stationary covariance; afterwards the process
        // update renews it (a team whose cables' covariances change moves Σ_γ with them).
        if self.velocity_error_time == 0.0 && correlation_time > 0.0 {
            self.p.fixed_view_mut::<6, 6>(GV, GV).copy_from(&lasting);
        }
        self.velocity_error_cov = lasting;
        self.velocity_error_time = correlation_time;
        let s = &self.state;
        let mut nu = Vector6::zeros();
        let turn = Vector3::z().cross(&s.velocity);
        let g = &self.velocity_error;
        nu.fixed_rows_mut::<3>(0)
            .copy_from(&(velocity - s.velocity - turn * self.heading - g.fixed_rows::<3>(0)));
        nu.fixed_rows_mut::<3>(3)
            .copy_from(&(angular_velocity - s.angular_velocity - g.fixed_rows::<3>(3)));
        self.fuse_checked(&nu, [(V, Some(GV)), (W, Some(GW))], &turn, covariance)
    }

    /// [`Self::fuse`], undone when its result cannot be held.
    fn fuse_checked(
        &mut self,
        nu: &Vector6<f64>,
        blocks: [(usize, Option<usize>); 2],
        heading: &Vector3<f64>,
        covariance: &Matrix6<f64>,
    ) -> Result<Update> {
        let before = self.clone();
        let outcome = self.fuse(nu, blocks, heading, covariance);
        if outcome.applied() {
            self.check_step("measurement update")
                .inspect_err(|_| *self = before)?;
        }
        Ok(outcome)
    }

    /// The update for an innovation whose Jacobian selects, for each 3-row half, one block of
    /// the error state plus optionally a second (and, for the first half, the heading error
    /// ψ̄ with the column `heading`), through the shared update of
    /// [`kalman_update`](super::kalman::kalman_update): its Joseph form keeps the covariance
    /// symmetric positive semi-definite under rounding, which `P − K H P` does not.
    fn fuse(
        &mut self,
        nu: &Vector6<f64>,
        blocks: [(usize, Option<usize>); 2],
        heading: &Vector3<f64>,
        covariance: &Matrix6<f64>,
    ) -> Update {
        let mut h = SMatrix::<f64, 6, ERROR_DIM>::zeros();
        for (half, (a, b)) in blocks.iter().enumerate() {
            for i in 0..3 {
                h[(3 * half + i, a + i)] = 1.0;
                if let Some(b) = b {
                    h[(3 * half + i, b + i)] = 1.0;
                }
            }
        }
        // The first half's dependence on the heading error ψ̄ (none while it cannot grow).
        if self.heading_growth > 0.0 || self.p[(PSI, PSI)] > 0.0 {
            for i in 0..3 {
                h[(i, PSI)] = heading[i];
            }
        }
        // H selects and adds a few columns: X Hᵀ from those alone. The error states nothing has
        // made uncertain (drift states a profile leaves off) have zero rows in P: the update is
        // formed on the others alone (the same numbers).
        let times_ht = |x: &Cov| times_sparse_transpose(x, &h);
        let (states, count) = uncertain_states(&self.p);
        let (outcome, delta) = kalman_update_on_states(
            &mut self.p,
            nu,
            &h,
            covariance,
            self.gate,
            times_ht,
            &states[..count],
        );
        if !outcome.applied() {
            return outcome;
        }
        // Inject the error into the nominal state, and reset it (Solà, §7.2).
        let s = &mut self.state;
        let d_theta = delta.fixed_rows::<3>(TH).into_owned();
        s.position += delta.fixed_rows::<3>(X);
        s.attitude *= UnitQuaternion::from_scaled_axis(d_theta);
        s.velocity += delta.fixed_rows::<3>(V);
        s.angular_velocity += delta.fixed_rows::<3>(W);
        self.bias_position += delta.fixed_rows::<3>(BX);
        self.bias_attitude += delta.fixed_rows::<3>(BT);
        self.velocity_error += delta.fixed_rows::<6>(GV);
        self.heading += delta[PSI];
        let g = Matrix3::identity() - hat(&d_theta) * 0.5;
        let rows = g * self.p.fixed_rows::<3>(TH);
        self.p.fixed_rows_mut::<3>(TH).copy_from(&rows);
        let cols = self.p.fixed_columns::<3>(TH) * g.transpose();
        self.p.fixed_columns_mut::<3>(TH).copy_from(&cols);
        outcome
    }
}

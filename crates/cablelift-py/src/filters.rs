//! `cablelift.estimation.CableEkf` and `cablelift.estimation.PayloadEskf`: the cable EKF
//! (27)–(30) and the payload ESKF (21)–(24) of the core, one object each.

use cablelift_core::estimation::{
    AttachMeasurement, CableEkf as CoreCableEkf, CableInput, PayloadEskf as CorePayloadEskf,
    PayloadState, Update,
};
use cablelift_core::math::{quaternion_from_wxyz, rotation_from_matrix};
use cablelift_core::model::{CableFilter, PayloadFilter};
use nalgebra::{DMatrix, Matrix3, Matrix6, SMatrix, UnitQuaternion, Vector3};
use numpy::{AllowTypeChange, PyArray1, PyArray2, PyArrayLikeDyn};
use pyo3::prelude::*;

use crate::config::Config;
use crate::convert::{matrix_array, vector3};
use crate::errors::{guard, input_error};

type ArrayArg<'py> = PyArrayLikeDyn<'py, f64, AllowTypeChange>;

/// The outcome of an update as Python sees it: its name and the normalised innovation squared
/// (`None` when none was computed).
type Outcome = (&'static str, Option<f64>);

/// The largest number of process steps a cable filter keeps for latent detections
/// (`history / imu_dt`); each step holds a state, a covariance and an input.
const MAX_HISTORY_STEPS: f64 = 100_000.0;

fn outcome(update: Update) -> Outcome {
    match update {
        Update::Applied { nis } => ("applied", Some(nis)),
        Update::Rejected { nis } => ("rejected", Some(nis)),
        Update::TooOld => ("too_old", None),
        Update::Singular => ("singular", None),
    }
}

fn finite(py: Python<'_>, name: &str, value: f64) -> PyResult<f64> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(input_error(
            py,
            format!("{name} must be finite, got {value}"),
        ))
    }
}

fn positive(py: Python<'_>, name: &str, value: f64) -> PyResult<f64> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(input_error(
            py,
            format!("{name} must be positive and finite, got {value}"),
        ))
    }
}

fn non_negative(py: Python<'_>, name: &str, value: f64) -> PyResult<f64> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(input_error(
            py,
            format!("{name} must be non-negative and finite, got {value}"),
        ))
    }
}

fn probability(py: Python<'_>, name: &str, value: f64) -> PyResult<f64> {
    if value > 0.0 && value < 1.0 {
        Ok(value)
    } else {
        Err(input_error(
            py,
            format!("{name} is a probability inside the gate and must lie in (0, 1), got {value}"),
        ))
    }
}

/// A shape as Python writes it: `(3,)`, `(3, 3)`.
fn shape_text(shape: &[usize]) -> String {
    match shape {
        [n] => format!("({n},)"),
        _ => format!(
            "({})",
            shape
                .iter()
                .map(ToString::to_string)
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// An array of exactly `shape` with finite entries, in row-major order.
fn finite_entries(
    py: Python<'_>,
    name: &str,
    a: &ArrayArg<'_>,
    shape: &[usize],
) -> PyResult<Vec<f64>> {
    let view = a.as_array();
    if view.shape() != shape {
        return Err(input_error(
            py,
            format!(
                "{name} has shape {}, expected {}",
                shape_text(view.shape()),
                shape_text(shape)
            ),
        ));
    }
    let values: Vec<f64> = view.iter().copied().collect();
    if !values.iter().all(|v| v.is_finite()) {
        return Err(input_error(py, format!("{name} has non-finite entries")));
    }
    Ok(values)
}

fn vector_arg(py: Python<'_>, name: &str, a: &ArrayArg<'_>) -> PyResult<Vector3<f64>> {
    let v = finite_entries(py, name, a, &[3])?;
    Ok(Vector3::new(v[0], v[1], v[2]))
}

/// A vector argument that may be omitted (zero then).
fn optional_vector_arg(
    py: Python<'_>,
    name: &str,
    a: Option<&ArrayArg<'_>>,
) -> PyResult<Vector3<f64>> {
    a.map_or_else(|| Ok(Vector3::zeros()), |a| vector_arg(py, name, a))
}

fn nonzero_vector_arg(py: Python<'_>, name: &str, a: &ArrayArg<'_>) -> PyResult<Vector3<f64>> {
    let v = vector_arg(py, name, a)?;
    if v.norm() < 1e-12 {
        return Err(input_error(
            py,
            format!("{name} must be a non-zero vector, got {v:?}"),
        ));
    }
    Ok(v)
}

fn matrix_arg<const N: usize>(
    py: Python<'_>,
    name: &str,
    a: &ArrayArg<'_>,
) -> PyResult<SMatrix<f64, N, N>> {
    let v = finite_entries(py, name, a, &[N, N])?;
    Ok(SMatrix::<f64, N, N>::from_row_slice(&v))
}

/// `m` symmetrised, refused unless it is symmetric and positive semi-definite to rounding.
fn covariance<const N: usize>(
    py: Python<'_>,
    name: &str,
    m: SMatrix<f64, N, N>,
) -> PyResult<SMatrix<f64, N, N>> {
    let scale = m.abs().max();
    let tolerance = 1e-9 * scale;
    let asymmetry = (m - m.transpose()).abs().max();
    if asymmetry > tolerance {
        return Err(input_error(
            py,
            format!("{name} must be symmetric, max |C − Cᵀ| = {asymmetry:e}"),
        ));
    }
    let m = (m + m.transpose()) * 0.5;
    let lowest = DMatrix::from_column_slice(N, N, m.as_slice())
        .symmetric_eigenvalues()
        .min();
    if lowest < -tolerance {
        return Err(input_error(
            py,
            format!("{name} must be positive semi-definite, its smallest eigenvalue is {lowest:e}"),
        ));
    }
    Ok(m)
}

fn covariance_arg<const N: usize>(
    py: Python<'_>,
    name: &str,
    a: &ArrayArg<'_>,
) -> PyResult<SMatrix<f64, N, N>> {
    covariance(py, name, matrix_arg::<N>(py, name, a)?)
}

fn rotation_arg(
    py: Python<'_>,
    name: &str,
    a: &ArrayArg<'_>,
) -> PyResult<nalgebra::Rotation3<f64>> {
    let m = matrix_arg::<3>(py, name, a)?;
    rotation_from_matrix(&m).map_err(|e| input_error(py, format!("{name}: {e}")))
}

fn quaternion_arg(py: Python<'_>, name: &str, a: &ArrayArg<'_>) -> PyResult<UnitQuaternion<f64>> {
    let v = finite_entries(py, name, a, &[4])?;
    quaternion_from_wxyz([v[0], v[1], v[2], v[3]])
        .map_err(|e| input_error(py, format!("{name}: {e}")))
}

/// The cable EKF (27)–(30) of one robot: the direction ξ of its cable (unit, from the robot
/// to the attach point, in I) and its rate ξ̇, driven at the IMU rate by the thrust and the
/// attach point's acceleration, corrected by the attach point the robot's camera sees in its
/// body frame. Detections are fused at their exposure time within `history` seconds.
///
/// `update` and its kin return ``(outcome, nis)``: the outcome is ``"applied"``,
/// ``"rejected"`` (outside the χ² gate; nothing changes), ``"too_old"`` (older than the
/// history, or before the first ``predict``; nothing changes) or ``"singular"`` (the
/// innovation covariance is not positive definite; nothing changes), and ``nis`` the
/// normalised innovation squared, ``None`` for the last two.
#[pyclass(module = "cablelift.estimation", name = "CableEkf")]
pub struct CableEkf {
    ekf: CoreCableEkf,
}

impl CableEkf {
    fn build(
        py: Python<'_>,
        mass: f64,
        cable_length: f64,
        filter: &CableFilter,
        imu_dt: f64,
    ) -> PyResult<Self> {
        positive(py, "mass", mass)?;
        positive(py, "cable_length", cable_length)?;
        positive(py, "imu_dt", imu_dt)?;
        non_negative(py, "process_noise", filter.process_noise)?;
        non_negative(py, "initial_direction", filter.initial_direction)?;
        non_negative(py, "initial_rate", filter.initial_rate)?;
        probability(py, "gate", filter.gate)?;
        positive(py, "history", filter.history)?;
        if filter.history / imu_dt > MAX_HISTORY_STEPS {
            return Err(input_error(
                py,
                format!(
                    "history / imu_dt = {} process steps to keep, at most {MAX_HISTORY_STEPS} \
                     are allowed",
                    filter.history / imu_dt
                ),
            ));
        }
        Ok(Self {
            ekf: CoreCableEkf::new(mass, cable_length, filter, imu_dt),
        })
    }
}

#[pymethods]
impl CableEkf {
    /// A robot of `mass` (kg) on a cable of `cable_length` (m), with process steps of
    /// `imu_dt` (s). `process_noise` is the white noise on ξ̈ (1/s² per √Hz),
    /// `initial_direction` (rad) and `initial_rate` (1/s) the 1σ of the start, `gate` the
    /// probability inside the χ² gate and `history` (s) how far back detections are fused;
    /// their defaults are those of a scenario's `estimation.cable`. It starts at time 0 with
    /// the cable hanging straight down, at rest.
    #[new]
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (mass, cable_length, *, imu_dt = 0.004, process_noise = CableFilter::default().process_noise, initial_direction = CableFilter::default().initial_direction, initial_rate = CableFilter::default().initial_rate, gate = CableFilter::default().gate, history = CableFilter::default().history))]
    fn new(
        py: Python<'_>,
        mass: f64,
        cable_length: f64,
        imu_dt: f64,
        process_noise: f64,
        initial_direction: f64,
        initial_rate: f64,
        gate: f64,
        history: f64,
    ) -> PyResult<Self> {
        guard(py, || {
            let filter = CableFilter {
                process_noise,
                initial_direction,
                initial_rate,
                gate,
                history,
                ..CableFilter::default()
            };
            Self::build(py, mass, cable_length, &filter, imu_dt)
        })
    }

    /// Robot `k`'s filter as the scenario of `config` sets it up: its mass and cable length,
    /// the tuning `estimation.cable` and the IMU rate.
    #[staticmethod]
    fn for_robot(py: Python<'_>, config: &Bound<'_, Config>, k: isize) -> PyResult<Self> {
        guard(py, || {
            let config = config.get();
            let robot = &config.scenario.team.robots[config.robot_index(py, k)?];
            Self::build(
                py,
                robot.mass,
                robot.cable_length,
                &config.scenario.estimation.cable,
                1.0 / config.scenario.rates.imu,
            )
        })
    }

    /// Restarts at time `t` (s) from direction `xi` and rate `xi_dot` (1/s), with 1σ
    /// `sigma_direction` (rad) and `sigma_rate` (1/s) on each tangent axis. `xi` is
    /// normalised and `xi_dot` projected on its tangent plane; the history is cleared.
    fn reset(
        &mut self,
        py: Python<'_>,
        t: f64,
        xi: ArrayArg<'_>,
        xi_dot: ArrayArg<'_>,
        sigma_direction: f64,
        sigma_rate: f64,
    ) -> PyResult<()> {
        guard(py, || {
            let t = finite(py, "t", t)?;
            let xi = nonzero_vector_arg(py, "xi", &xi)?;
            let xi_dot = vector_arg(py, "xi_dot", &xi_dot)?;
            let sigma_direction = non_negative(py, "sigma_direction", sigma_direction)?;
            let sigma_rate = non_negative(py, "sigma_rate", sigma_rate)?;
            self.ekf.reset(t, &xi, &xi_dot, sigma_direction, sigma_rate);
            Ok(())
        })
    }

    /// The process update to time `t` (s). The input holds from `t` until the next call:
    /// `thrust` u (N, in I), `acceleration` of the attach point plus g e3 (m/s², in I), the
    /// robot's attitude `R` (body to I, (3, 3)) and body `rate` (rad/s). A `t` not after the
    /// filter's time only replaces the input.
    #[allow(non_snake_case)]
    fn predict(
        &mut self,
        py: Python<'_>,
        t: f64,
        thrust: ArrayArg<'_>,
        acceleration: ArrayArg<'_>,
        R: ArrayArg<'_>,
        rate: ArrayArg<'_>,
    ) -> PyResult<()> {
        guard(py, || {
            let input = CableInput {
                thrust: vector_arg(py, "thrust", &thrust)?,
                acceleration: vector_arg(py, "acceleration", &acceleration)?,
                attitude: rotation_arg(py, "R", &R)?,
                rate: vector_arg(py, "rate", &rate)?,
            };
            self.ekf.predict(finite(py, "t", t)?, &input);
            Ok(())
        })
    }

    /// Fuses a detection exposed at `stamp` (s): the attach point `p_body` in the body frame
    /// (m) with covariance `cov` ((3, 3), m²) and, when given, its rate `rate` (m/s) with
    /// covariance `rate_cov` ((3, 3)) and cross-covariance `cross_cov` ((3, 3), rows: the
    /// position; zero when omitted). Returns ``(outcome, nis)``.
    #[pyo3(signature = (stamp, p_body, cov, rate = None, rate_cov = None, cross_cov = None))]
    #[allow(clippy::too_many_arguments)]
    fn update(
        &mut self,
        py: Python<'_>,
        stamp: f64,
        p_body: ArrayArg<'_>,
        cov: ArrayArg<'_>,
        rate: Option<ArrayArg<'_>>,
        rate_cov: Option<ArrayArg<'_>>,
        cross_cov: Option<ArrayArg<'_>>,
    ) -> PyResult<Outcome> {
        guard(py, || {
            let stamp = finite(py, "stamp", stamp)?;
            let position = nonzero_vector_arg(py, "p_body", &p_body)?;
            let position_covariance = covariance_arg::<3>(py, "cov", &cov)?;
            let rate = match (rate, rate_cov, cross_cov) {
                (None, None, None) => None,
                (None, _, _) => {
                    return Err(input_error(
                        py,
                        "rate_cov and cross_cov are the covariances of a rate: give rate too"
                            .into(),
                    ))
                }
                (Some(_), None, _) => {
                    return Err(input_error(
                        py,
                        "rate_cov is needed with rate: the covariance of the measured rate".into(),
                    ))
                }
                (Some(rate), Some(rate_cov), cross_cov) => {
                    let rate = vector_arg(py, "rate", &rate)?;
                    let rate_cov = covariance_arg::<3>(py, "rate_cov", &rate_cov)?;
                    let cross = match cross_cov {
                        None => Matrix3::zeros(),
                        Some(c) => matrix_arg::<3>(py, "cross_cov", &c)?,
                    };
                    let mut joint = Matrix6::zeros();
                    joint
                        .fixed_view_mut::<3, 3>(0, 0)
                        .copy_from(&position_covariance);
                    joint.fixed_view_mut::<3, 3>(0, 3).copy_from(&cross);
                    joint
                        .fixed_view_mut::<3, 3>(3, 0)
                        .copy_from(&cross.transpose());
                    joint.fixed_view_mut::<3, 3>(3, 3).copy_from(&rate_cov);
                    covariance(
                        py,
                        "the joint covariance [[cov, cross_cov], [cross_covᵀ, rate_cov]]",
                        joint,
                    )?;
                    Some((rate, rate_cov, cross))
                }
            };
            Ok(outcome(self.ekf.update(&AttachMeasurement {
                stamp,
                position,
                position_covariance,
                rate,
            })))
        })
    }

    /// The filter's time, s.
    #[getter]
    fn time(&self) -> f64 {
        self.ekf.time()
    }

    /// ξ, unit, in I, (3,).
    #[getter]
    fn direction<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector3(py, &self.ekf.direction())
    }

    /// ξ̇, 1/s in I, (3,) (orthogonal to ξ).
    #[getter]
    fn direction_rate<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector3(py, &self.ekf.direction_rate())
    }

    /// ω = ξ × ξ̇, rad/s in I, (3,).
    #[getter]
    fn angular_rate<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector3(py, &self.ekf.angular_rate())
    }

    /// Covariance of [ξ; ξ̇], (6, 6), rank 4 (its range is the tangent space of
    /// {‖ξ‖ = 1, ξ·ξ̇ = 0}).
    #[getter]
    fn covariance<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        guard(py, || matrix_array(py, &self.ekf.covariance()))
    }

    /// The normalised estimation error squared against a true `xi`, `xi_dot`: 4 degrees of
    /// freedom, the error in the tangent space weighed by the covariance's pseudo-inverse.
    fn nees(&self, py: Python<'_>, xi: ArrayArg<'_>, xi_dot: ArrayArg<'_>) -> PyResult<f64> {
        guard(py, || {
            let xi = vector_arg(py, "xi", &xi)?;
            let xi_dot = vector_arg(py, "xi_dot", &xi_dot)?;
            Ok(self.ekf.nees(&xi, &xi_dot))
        })
    }

    fn __repr__(&self) -> String {
        let xi = self.ekf.direction();
        format!(
            "CableEkf(time={}, direction=[{}, {}, {}])",
            self.ekf.time(),
            xi.x,
            xi.y,
            xi.z
        )
    }
}

/// The payload's error-state Kalman filter (21)–(24): position x_L (m, I), attitude q_L (L to
/// I), velocity (m/s, I) and angular velocity Ω_L (rad/s, L), with the constant-velocity model
/// (22) (or a given acceleration), corrected by the pose computed from the attach points and
/// optionally by their velocities. The error state is `[δx, δΘ, δv, δΩ, β_x, β_Θ]`, the last
/// two the bias of the pose measurement (the robots' VIO drift), a random walk.
///
/// `update` and `update_velocity` return ``(outcome, nis)`` as `CableEkf.update` does.
#[pyclass(module = "cablelift.estimation", name = "PayloadEskf")]
pub struct PayloadEskf {
    eskf: CorePayloadEskf,
}

/// 1σ of `[δx, δΘ, δv, δΩ]` at the start (m, rad, m/s, rad/s).
type Sigmas = (f64, f64, f64, f64);

impl PayloadEskf {
    #[allow(clippy::too_many_arguments)]
    fn build(
        py: Python<'_>,
        t: f64,
        position: &ArrayArg<'_>,
        attitude_wxyz: &ArrayArg<'_>,
        velocity: &ArrayArg<'_>,
        angular_velocity: &ArrayArg<'_>,
        sigmas: Sigmas,
        filter: &PayloadFilter,
    ) -> PyResult<Self> {
        let state = Self::state_arg(py, position, attitude_wxyz, velocity, angular_velocity)?;
        let sigmas = [sigmas.0, sigmas.1, sigmas.2, sigmas.3];
        if !sigmas.iter().all(|s| s.is_finite() && *s >= 0.0) {
            return Err(input_error(
                py,
                format!("sigmas must be four non-negative finite numbers, got {sigmas:?}"),
            ));
        }
        non_negative(py, "process_acceleration", filter.process_acceleration)?;
        non_negative(
            py,
            "process_angular_acceleration",
            filter.process_angular_acceleration,
        )?;
        probability(py, "gate", filter.gate)?;
        Ok(Self {
            eskf: CorePayloadEskf::new(finite(py, "t", t)?, &state, sigmas, filter),
        })
    }

    fn state_arg(
        py: Python<'_>,
        position: &ArrayArg<'_>,
        attitude_wxyz: &ArrayArg<'_>,
        velocity: &ArrayArg<'_>,
        angular_velocity: &ArrayArg<'_>,
    ) -> PyResult<PayloadState> {
        Ok(PayloadState {
            position: vector_arg(py, "position", position)?,
            attitude: quaternion_arg(py, "attitude_wxyz", attitude_wxyz)?,
            velocity: vector_arg(py, "velocity", velocity)?,
            angular_velocity: vector_arg(py, "angular_velocity", angular_velocity)?,
        })
    }
}

#[pymethods]
impl PayloadEskf {
    /// The filter at time `t` (s) at the given state (`attitude_wxyz` is normalised), with 1σ
    /// `sigmas` on each axis of `[δx, δΘ, δv, δΩ]` and no bias yet. `process_acceleration`
    /// (m/s² per √Hz) and `process_angular_acceleration` (rad/s² per √Hz) are the white noise
    /// of the motion model, `gate` the probability inside the χ² gate (6 degrees of freedom);
    /// their defaults are those of a scenario's `estimation.payload`.
    #[new]
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (t, position, attitude_wxyz, velocity, angular_velocity, *, sigmas = (0.005, 0.01, 0.01, 0.02), process_acceleration = PayloadFilter::default().process_acceleration, process_angular_acceleration = PayloadFilter::default().process_angular_acceleration, gate = PayloadFilter::default().gate))]
    fn new(
        py: Python<'_>,
        t: f64,
        position: ArrayArg<'_>,
        attitude_wxyz: ArrayArg<'_>,
        velocity: ArrayArg<'_>,
        angular_velocity: ArrayArg<'_>,
        sigmas: Sigmas,
        process_acceleration: f64,
        process_angular_acceleration: f64,
        gate: f64,
    ) -> PyResult<Self> {
        guard(py, || {
            let filter = PayloadFilter {
                process_acceleration,
                process_angular_acceleration,
                gate,
                ..PayloadFilter::default()
            };
            Self::build(
                py,
                t,
                &position,
                &attitude_wxyz,
                &velocity,
                &angular_velocity,
                sigmas,
                &filter,
            )
        })
    }

    /// The filter with the tuning `estimation.payload` of the scenario of `config`.
    #[staticmethod]
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (config, t, position, attitude_wxyz, velocity, angular_velocity, *, sigmas = (0.005, 0.01, 0.01, 0.02)))]
    fn for_config(
        py: Python<'_>,
        config: &Bound<'_, Config>,
        t: f64,
        position: ArrayArg<'_>,
        attitude_wxyz: ArrayArg<'_>,
        velocity: ArrayArg<'_>,
        angular_velocity: ArrayArg<'_>,
        sigmas: Sigmas,
    ) -> PyResult<Self> {
        guard(py, || {
            Self::build(
                py,
                t,
                &position,
                &attitude_wxyz,
                &velocity,
                &angular_velocity,
                sigmas,
                &config.get().scenario.estimation.payload,
            )
        })
    }

    /// The process update to time `t` (s) with the expected `acceleration` (m/s², I) and
    /// `angular_acceleration` (rad/s², L) over the step, zero when omitted (the
    /// constant-velocity model), and `bias_growth` ((6, 6)) the covariance the measurement's
    /// bias `[β_x, β_Θ]` gains per second, zero when omitted. A `t` not after the filter's time
    /// changes nothing.
    #[pyo3(signature = (t, acceleration = None, angular_acceleration = None, bias_growth = None))]
    fn predict(
        &mut self,
        py: Python<'_>,
        t: f64,
        acceleration: Option<ArrayArg<'_>>,
        angular_acceleration: Option<ArrayArg<'_>>,
        bias_growth: Option<ArrayArg<'_>>,
    ) -> PyResult<()> {
        guard(py, || {
            let t = finite(py, "t", t)?;
            let a = optional_vector_arg(py, "acceleration", acceleration.as_ref())?;
            let alpha =
                optional_vector_arg(py, "angular_acceleration", angular_acceleration.as_ref())?;
            let growth = match bias_growth {
                None => Matrix6::zeros(),
                Some(g) => covariance_arg::<6>(py, "bias_growth", &g)?,
            };
            self.eskf.predict(t, &(a, alpha), &growth);
            Ok(())
        })
    }

    /// Fuses a pose `(position (m, I), attitude_wxyz)` computed from the attach points, whose
    /// error `[δx (I), δΘ (in L)]` has covariance `cov` ((6, 6)). Returns ``(outcome, nis)``.
    fn update(
        &mut self,
        py: Python<'_>,
        position: ArrayArg<'_>,
        attitude_wxyz: ArrayArg<'_>,
        cov: ArrayArg<'_>,
    ) -> PyResult<Outcome> {
        guard(py, || {
            let position = vector_arg(py, "position", &position)?;
            let attitude = quaternion_arg(py, "attitude_wxyz", &attitude_wxyz)?;
            let cov = covariance_arg::<6>(py, "cov", &cov)?;
            Ok(outcome(self.eskf.update(&position, &attitude, &cov)))
        })
    }

    /// Fuses a measurement of the `velocity` (m/s, I) and `angular_velocity` (rad/s, L), whose
    /// error `[δv, δΩ]` has covariance `cov` ((6, 6)). Returns ``(outcome, nis)``.
    fn update_velocity(
        &mut self,
        py: Python<'_>,
        velocity: ArrayArg<'_>,
        angular_velocity: ArrayArg<'_>,
        cov: ArrayArg<'_>,
    ) -> PyResult<Outcome> {
        guard(py, || {
            let velocity = vector_arg(py, "velocity", &velocity)?;
            let angular_velocity = vector_arg(py, "angular_velocity", &angular_velocity)?;
            let cov = covariance_arg::<6>(py, "cov", &cov)?;
            Ok(outcome(self.eskf.update_velocity(
                &velocity,
                &angular_velocity,
                &cov,
            )))
        })
    }

    /// The filter's time, s.
    #[getter]
    fn time(&self) -> f64 {
        self.eskf.time()
    }

    /// x_L, m in I, (3,).
    #[getter]
    fn position<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector3(py, &self.eskf.state().position)
    }

    /// q_L as [w, x, y, z] with w ≥ 0, (4,).
    #[getter]
    fn attitude_wxyz<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let q = self.eskf.state().attitude;
        let s = if q.w < 0.0 { -1.0 } else { 1.0 };
        PyArray1::from_slice(py, &[s * q.w, s * q.i, s * q.j, s * q.k])
    }

    /// ẋ_L, m/s in I, (3,).
    #[getter]
    fn velocity<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector3(py, &self.eskf.state().velocity)
    }

    /// Ω_L, rad/s in L, (3,).
    #[getter]
    fn angular_velocity<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector3(py, &self.eskf.state().angular_velocity)
    }

    /// Covariance of the error state `[δx, δΘ, δv, δΩ, β_x, β_Θ]`, (18, 18).
    #[getter]
    fn covariance<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        guard(py, || matrix_array(py, self.eskf.covariance()))
    }

    /// The estimated bias of the pose measurement `[β_x (m), β_Θ (rad)]`, (6,).
    #[getter]
    fn measurement_bias<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.eskf.measurement_bias().as_slice())
    }

    /// The normalised estimation error squared of `[x, Θ, v, Ω]` against a true state (12
    /// degrees of freedom); NaN when that block of the covariance is not positive definite.
    fn nees(
        &self,
        py: Python<'_>,
        position: ArrayArg<'_>,
        attitude_wxyz: ArrayArg<'_>,
        velocity: ArrayArg<'_>,
        angular_velocity: ArrayArg<'_>,
    ) -> PyResult<f64> {
        guard(py, || {
            let truth =
                Self::state_arg(py, &position, &attitude_wxyz, &velocity, &angular_velocity)?;
            Ok(self.eskf.nees(&truth))
        })
    }

    fn __repr__(&self) -> String {
        let x = self.eskf.state().position;
        format!(
            "PayloadEskf(time={}, position=[{}, {}, {}])",
            self.eskf.time(),
            x.x,
            x.y,
            x.z
        )
    }
}

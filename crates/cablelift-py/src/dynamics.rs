//! `cablelift.dynamics`: the reduced taut model (2)–(5).

use cablelift_core::dynamics::taut::taut_accelerations as core_taut_accelerations;
use nalgebra::{Matrix3, Rotation3, Vector3};
use numpy::PyArray1;
use pyo3::prelude::*;

use crate::args::rows_arg;
use crate::config::Config;
use crate::convert::{rows3, Arg, Floats};
use crate::errors::{guard, input_error, IntoPyResult};

/// ẍ_L (3,), Ω̇_L (3,), ω̇ (n, 3).
type TautResult<'py> = (
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, numpy::PyArray2<f64>>,
);

/// (2)–(5) with every cable taut: `(x_L_ddot (3,), Omega_L_dot (3,), omega_dot (n, 3))`.
#[pyfunction]
#[allow(non_snake_case)]
#[pyo3(signature = (config, R_L, Omega_L, xi, omega, thrusts))]
pub fn taut_accelerations<'py>(
    py: Python<'py>,
    config: Arg<Bound<'py, Config>>,
    R_L: Floats<'py>,
    Omega_L: Floats<'py>,
    xi: Floats<'py>,
    omega: Floats<'py>,
    thrusts: Floats<'py>,
) -> PyResult<TautResult<'py>> {
    guard(py, || {
        let scenario = &config.get().scenario;
        let n = scenario.team.len();
        let r = R_L.as_array();
        if r.shape() != [3, 3] {
            return Err(input_error(
                py,
                format!("R_L has shape {:?}, expected (3, 3)", r.shape()),
            ));
        }
        let r = cablelift_core::math::rotation_from_matrix(&Matrix3::from_fn(|i, j| r[[i, j]]))
            .py_err(py)?;
        let w: Vec<f64> = Omega_L.as_array().iter().copied().collect();
        if Omega_L.as_array().ndim() != 1 || w.len() != 3 || !w.iter().all(|v| v.is_finite()) {
            return Err(input_error(
                py,
                "Omega_L must be 3 finite numbers, shape (3,)".into(),
            ));
        }
        let omega_l = Vector3::new(w[0], w[1], w[2]);
        let xi = rows_arg(py, "xi", &xi, Some(n))?;
        if xi.iter().any(|v| (v.norm() - 1.0).abs() > 1e-6) {
            return Err(input_error(
                py,
                "every row of xi must be a unit vector".into(),
            ));
        }
        let omega = rows_arg(py, "omega", &omega, Some(n))?;
        let thrusts = rows_arg(py, "thrusts", &thrusts, Some(n))?;
        let mut omega_dot = vec![Vector3::zeros(); n];
        let acc = core_taut_accelerations(
            &scenario.team,
            scenario.physics.gravity,
            &Rotation3::from(r),
            &omega_l,
            &xi,
            &omega,
            &thrusts,
            &mut omega_dot,
        )
        .py_err(py)?;
        Ok((
            PyArray1::from_slice(py, acc.payload_acceleration.as_slice()),
            PyArray1::from_slice(py, acc.payload_angular_acceleration.as_slice()),
            rows3(py, omega_dot.into_iter())?,
        ))
    })
}

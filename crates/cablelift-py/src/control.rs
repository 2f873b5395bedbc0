//! `cablelift.control`: the allocation (9)–(10).

use nalgebra::{Matrix3, Rotation3, Vector3};
use numpy::PyArray2;
use pyo3::prelude::*;

use crate::args::vector_arg;
use crate::convert::{rows3, Floats};
use crate::errors::{guard, input_error, IntoPyResult};

/// (9)–(10): minimum-norm cable forces on the payload, `mu_des (n, 3)` in I.
#[pyfunction]
#[allow(non_snake_case)]
#[pyo3(signature = (rho, R_L, F, M))]
pub fn distribute_wrench<'py>(
    py: Python<'py>,
    rho: Floats<'py>,
    R_L: Floats<'py>,
    F: Floats<'py>,
    M: Floats<'py>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    guard(py, || {
        let view = rho.as_array();
        if view.ndim() != 2 || view.shape()[1] != 3 {
            return Err(input_error(
                py,
                format!("rho has shape {:?}, expected (n, 3)", view.shape()),
            ));
        }
        let points: Vec<Vector3<f64>> = (0..view.shape()[0])
            .map(|k| Vector3::new(view[[k, 0]], view[[k, 1]], view[[k, 2]]))
            .collect();
        if points.iter().any(|p| !p.iter().all(|x| x.is_finite())) {
            return Err(input_error(py, "rho has non-finite entries".into()));
        }
        let r = R_L.as_array();
        if r.shape() != [3, 3] {
            return Err(input_error(
                py,
                format!("R_L has shape {:?}, expected (3, 3)", r.shape()),
            ));
        }
        let r_l = cablelift_core::math::rotation_from_matrix(&Matrix3::from_fn(|i, j| r[[i, j]]))
            .py_err(py)?;
        let mu = cablelift_core::control::distribute_wrench(
            &points,
            &Rotation3::from(r_l),
            &vector_arg(py, "F", &F)?,
            &vector_arg(py, "M", &M)?,
        )
        .py_err(py)?;
        rows3(py, mu.into_iter())
    })
}

//! Reading the arguments of calls from Python: arrays of a given shape with finite entries,
//! vectors, matrices, covariances, rotations and quaternions, and the arrays of a dict's keys.
//! Every refusal is an `InputError` that names the argument and says what was expected.

use cablelift_core::math::{
    eigenvalue_range3, eigenvalue_range6, quaternion_from_wxyz, rotation_from_matrix,
};
use nalgebra::{Matrix3, Matrix6, Quaternion, SMatrix, UnitQuaternion, Vector3};
use numpy::{
    AllowTypeChange, PyArray1, PyArrayLikeDyn, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2,
};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::Floats;
use crate::errors::input_error;

pub(crate) type ArrayArg<'py> = PyArrayLikeDyn<'py, f64, AllowTypeChange>;

/// A shape as Python writes it: `(3,)`, `(3, 3)`.
pub(crate) fn shape_text(shape: &[usize]) -> String {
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
pub(crate) fn finite_entries(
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

/// Rows of 3 finite numbers, shape `(n, 3)` (any number of rows when `n` is `None`).
pub(crate) fn rows_arg(
    py: Python<'_>,
    name: &str,
    a: &ArrayArg<'_>,
    n: Option<usize>,
) -> PyResult<Vec<Vector3<f64>>> {
    let view = a.as_array();
    let fits = view.ndim() == 2 && view.shape()[1] == 3 && n.is_none_or(|n| view.shape()[0] == n);
    if !fits {
        let rows = n.map_or("m".to_owned(), |n| n.to_string());
        return Err(input_error(
            py,
            format!("{name} has shape {:?}, expected ({rows}, 3)", view.shape()),
        ));
    }
    let rows: Vec<Vector3<f64>> = (0..view.shape()[0])
        .map(|k| Vector3::new(view[[k, 0]], view[[k, 1]], view[[k, 2]]))
        .collect();
    if rows.iter().any(|v| !v.iter().all(|x| x.is_finite())) {
        return Err(input_error(py, format!("{name} has non-finite entries")));
    }
    Ok(rows)
}

/// `f` applied to each row along the last axis of `a` (`(…, IN)`, any leading shape), as a
/// numpy array `(…, OUT)`; `what` names the rows in the error for another last axis. Every
/// vectorised call of the bindings goes through it.
pub(crate) fn map_rows<'py, const IN: usize, const OUT: usize>(
    py: Python<'py>,
    what: &str,
    a: &ArrayArg<'py>,
    mut f: impl FnMut(&[f64; IN]) -> PyResult<[f64; OUT]>,
) -> PyResult<Bound<'py, PyAny>> {
    let view = a.as_array();
    let mut shape = view.shape().to_vec();
    if shape.last() != Some(&IN) {
        return Err(input_error(
            py,
            format!("{what} have shape {shape:?}, expected (…, {IN})"),
        ));
    }
    let flat: Vec<f64> = view.iter().copied().collect();
    let mut out = Vec::with_capacity(flat.len() / IN * OUT);
    for row in flat.chunks_exact(IN) {
        let row: &[f64; IN] = row.try_into().expect("chunks of IN");
        out.extend_from_slice(&f(row)?);
    }
    *shape.last_mut().expect("checked") = OUT;
    Ok(PyArray1::from_vec(py, out).reshape(shape)?.into_any())
}

pub(crate) fn vector_arg(py: Python<'_>, name: &str, a: &ArrayArg<'_>) -> PyResult<Vector3<f64>> {
    let v = finite_entries(py, name, a, &[3])?;
    Ok(Vector3::new(v[0], v[1], v[2]))
}

/// A vector argument that may be omitted (zero then).
pub(crate) fn optional_vector_arg(
    py: Python<'_>,
    name: &str,
    a: Option<&Floats<'_>>,
) -> PyResult<Vector3<f64>> {
    a.map_or_else(|| Ok(Vector3::zeros()), |a| vector_arg(py, name, a))
}

pub(crate) fn nonzero_vector_arg(
    py: Python<'_>,
    name: &str,
    a: &ArrayArg<'_>,
) -> PyResult<Vector3<f64>> {
    let v = vector_arg(py, name, a)?;
    if v.norm() < 1e-12 {
        return Err(input_error(
            py,
            format!("{name} must be a non-zero vector, got {v:?}"),
        ));
    }
    Ok(v)
}

pub(crate) fn matrix_arg<const N: usize>(
    py: Python<'_>,
    name: &str,
    a: &ArrayArg<'_>,
) -> PyResult<SMatrix<f64, N, N>> {
    let v = finite_entries(py, name, a, &[N, N])?;
    Ok(SMatrix::<f64, N, N>::from_row_slice(&v))
}

/// `m` symmetrised, refused unless it is symmetric and positive semi-definite to rounding.
pub(crate) fn covariance<const N: usize>(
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
    let lowest = smallest_eigenvalue(&m).ok_or_else(|| {
        input_error(
            py,
            format!("{name}: its eigenvalues cannot be computed (entries too large)"),
        )
    })?;
    if lowest < -tolerance {
        return Err(input_error(
            py,
            format!("{name} must be positive semi-definite, its smallest eigenvalue is {lowest:e}"),
        ));
    }
    Ok(m)
}

/// The smallest eigenvalue of a symmetric 3×3 or 6×6 matrix (bounded in time).
pub(crate) fn smallest_eigenvalue<const N: usize>(m: &SMatrix<f64, N, N>) -> Option<f64> {
    match N {
        3 => eigenvalue_range3(&Matrix3::from_fn(|i, j| m[(i, j)])).map(|r| r.0),
        6 => eigenvalue_range6(&Matrix6::from_fn(|i, j| m[(i, j)])).map(|r| r.0),
        _ => unreachable!("covariances are 3×3 or 6×6"),
    }
}

pub(crate) fn covariance_arg<const N: usize>(
    py: Python<'_>,
    name: &str,
    a: &ArrayArg<'_>,
) -> PyResult<SMatrix<f64, N, N>> {
    covariance(py, name, matrix_arg::<N>(py, name, a)?)
}

pub(crate) fn rotation_arg(
    py: Python<'_>,
    name: &str,
    a: &ArrayArg<'_>,
) -> PyResult<nalgebra::Rotation3<f64>> {
    let m = matrix_arg::<3>(py, name, a)?;
    rotation_from_matrix(&m).map_err(|e| input_error(py, format!("{name}: {e}")))
}

pub(crate) fn quaternion_arg(
    py: Python<'_>,
    name: &str,
    a: &ArrayArg<'_>,
) -> PyResult<UnitQuaternion<f64>> {
    let v = finite_entries(py, name, a, &[4])?;
    quaternion_from_wxyz([v[0], v[1], v[2], v[3]])
        .map_err(|e| input_error(py, format!("{name}: {e}")))
}

pub(crate) fn get_array1(
    py: Python<'_>,
    d: &Bound<'_, PyDict>,
    key: &str,
    len: usize,
) -> PyResult<Vec<f64>> {
    let item = d
        .get_item(key)?
        .ok_or_else(|| input_error(py, format!("`{key}` is missing")))?;
    let array: PyReadonlyArray1<'_, f64> = item.extract().map_err(|_| {
        input_error(
            py,
            format!("`{key}` must be a float64 array of shape ({len},)"),
        )
    })?;
    let v = array
        .as_slice()
        .map(<[f64]>::to_vec)
        .unwrap_or_else(|_| array.as_array().to_vec());
    if v.len() != len {
        return Err(input_error(
            py,
            format!("`{key}` has {} elements, expected {len}", v.len()),
        ));
    }
    Ok(v)
}

pub(crate) fn get_array2(
    py: Python<'_>,
    d: &Bound<'_, PyDict>,
    key: &str,
    rows: usize,
    cols: usize,
) -> PyResult<Vec<f64>> {
    let item = d
        .get_item(key)?
        .ok_or_else(|| input_error(py, format!("`{key}` is missing")))?;
    let array: PyReadonlyArray2<'_, f64> = item.extract().map_err(|_| {
        input_error(
            py,
            format!("`{key}` must be a float64 array of shape ({rows}, {cols})"),
        )
    })?;
    let view = array.as_array();
    let shape = view.shape();
    if shape != [rows, cols] {
        return Err(input_error(
            py,
            format!("`{key}` has shape {shape:?}, expected ({rows}, {cols})"),
        ));
    }
    Ok(view.iter().copied().collect())
}

/// A unit quaternion `[w, x, y, z]` given as one: its norm within 1e-6 of 1, else an
/// `InputError`. One whose norm is 1 to accumulated rounding (within 1e-12) is taken as it is,
/// bit for bit, so that what a simulator, a filter or a robot wrote comes back unchanged; the
/// others are normalised.
pub(crate) fn quaternion(py: Python<'_>, key: &str, q: &[f64]) -> PyResult<UnitQuaternion<f64>> {
    let raw = Quaternion::new(q[0], q[1], q[2], q[3]);
    let norm = raw.norm();
    if !norm.is_finite() || (norm - 1.0).abs() > 1e-6 {
        return Err(input_error(
            py,
            format!("`{key}` must be a unit quaternion [w, x, y, z], got norm {norm}"),
        ));
    }
    if (norm - 1.0).abs() <= 1e-12 {
        Ok(UnitQuaternion::new_unchecked(raw))
    } else {
        Ok(UnitQuaternion::new_normalize(raw))
    }
}

/// The number under `key` of `d` (`what` names the dict), finite.
pub(crate) fn get_float(
    py: Python<'_>,
    d: &Bound<'_, PyDict>,
    what: &str,
    key: &str,
) -> PyResult<f64> {
    let item = d
        .get_item(key)?
        .ok_or_else(|| input_error(py, format!("the {what} has no `{key}`")))?;
    let v: f64 = item
        .extract()
        .map_err(|_| input_error(py, format!("`{key}` of the {what} must be a number")))?;
    if !v.is_finite() {
        return Err(input_error(
            py,
            format!("`{key}` of the {what} is not finite: {v}"),
        ));
    }
    Ok(v)
}

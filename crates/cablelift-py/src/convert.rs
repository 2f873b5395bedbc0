//! Conversions between Python objects, TOML values and numpy arrays.

use nalgebra::{Matrix3, SMatrix, Vector3};
use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use toml::{Table, Value};

use crate::errors::config_error;

/// A Python value (dict, list, tuple, str, int, float, bool, numpy array or scalar) as TOML.
/// `key` is the key path so far, for the error that names a value TOML cannot hold.
pub fn to_toml(obj: &Bound<'_, PyAny>, origin: &str, key: &str) -> PyResult<Value> {
    let py = obj.py();
    // bool before int: Python's bool is an int.
    if let Ok(b) = obj.cast::<PyBool>() {
        return Ok(Value::Boolean(b.is_true()));
    }
    if obj.is_instance_of::<PyInt>() {
        return obj
            .extract::<i64>()
            .map(Value::Integer)
            .map_err(|_| config_error(py, origin, key, "integer out of the 64-bit range".into()));
    }
    if let Ok(f) = obj.cast::<PyFloat>() {
        return Ok(Value::Float(f.value()));
    }
    if let Ok(s) = obj.cast::<PyString>() {
        return Ok(Value::String(s.to_str()?.to_owned()));
    }
    if let Ok(d) = obj.cast::<PyDict>() {
        return dict_to_table(d, origin, key).map(Value::Table);
    }
    if obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>() {
        let items = obj
            .try_iter()?
            .enumerate()
            .map(|(i, item)| to_toml(&item?, origin, &format!("{key}[{i}]")))
            .collect::<PyResult<Vec<_>>>()?;
        return Ok(Value::Array(items));
    }
    // numpy arrays and scalars (and anything else array-like) through `tolist()`.
    if obj.hasattr("tolist")? {
        let list = obj.call_method0("tolist")?;
        if !list.is(obj) {
            return to_toml(&list, origin, key);
        }
    }
    let type_name = obj.get_type().name()?.to_string();
    Err(config_error(
        py,
        origin,
        key,
        format!("a value of type {type_name} cannot be a scenario value (numbers, strings, booleans, lists, tables)"),
    ))
}

/// A Python dict with string keys as a TOML table.
pub fn dict_to_table(dict: &Bound<'_, PyDict>, origin: &str, key: &str) -> PyResult<Table> {
    let mut table = Table::new();
    for (k, v) in dict.iter() {
        let Ok(name) = k.cast::<PyString>() else {
            return Err(config_error(
                dict.py(),
                origin,
                key,
                format!("table keys must be strings, got {k}"),
            ));
        };
        let name = name.to_str()?.to_owned();
        let child_key = if key.is_empty() {
            name.clone()
        } else {
            format!("{key}.{name}")
        };
        table.insert(name, to_toml(&v, origin, &child_key)?);
    }
    Ok(table)
}

/// A TOML value as plain Python objects (dict, list, str, int, float, bool).
pub fn from_toml<'py>(py: Python<'py>, value: &Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match value {
        Value::String(s) => s.into_pyobject(py)?.into_any(),
        Value::Integer(i) => i.into_pyobject(py)?.into_any(),
        Value::Float(f) => f.into_pyobject(py)?.into_any(),
        Value::Boolean(b) => b.into_pyobject(py)?.to_owned().into_any(),
        Value::Datetime(d) => d.to_string().into_pyobject(py)?.into_any(),
        Value::Array(items) => {
            let list = PyList::empty(py);
            for item in items {
                list.append(from_toml(py, item)?)?;
            }
            list.into_any()
        }
        Value::Table(table) => table_to_dict(py, table)?.into_any(),
    })
}

/// A TOML table as a Python dict.
pub fn table_to_dict<'py>(py: Python<'py>, table: &Table) -> PyResult<Bound<'py, PyDict>> {
    let dict = PyDict::new(py);
    for (k, v) in table {
        dict.set_item(k, from_toml(py, v)?)?;
    }
    Ok(dict)
}

/// A 3-vector as a numpy array of shape (3,).
pub fn vector3<'py>(py: Python<'py>, v: &Vector3<f64>) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, v.as_slice())
}

/// A matrix as a row-major numpy array of its shape: element [i, j] is row i, column j
/// (nalgebra stores columns first; indices, not memory, are carried over).
pub fn matrix_array<'py, const R: usize, const C: usize>(
    py: Python<'py>,
    m: &SMatrix<f64, R, C>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let row_major: Vec<f64> = (0..R)
        .flat_map(|i| (0..C).map(move |j| m[(i, j)]))
        .collect();
    PyArray1::from_vec(py, row_major).reshape([R, C])
}

/// A 3×3 matrix as a numpy array of shape (3, 3) (see [`matrix_array`]).
pub fn matrix3<'py>(py: Python<'py>, m: &Matrix3<f64>) -> PyResult<Bound<'py, PyArray2<f64>>> {
    matrix_array(py, m)
}

/// Rows of 3-vectors as a numpy array of shape (n, 3).
pub fn rows3<'py>(
    py: Python<'py>,
    rows: impl Iterator<Item = Vector3<f64>>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let flat: Vec<f64> = rows.flat_map(|v| [v.x, v.y, v.z]).collect();
    let n = flat.len() / 3;
    PyArray1::from_vec(py, flat).reshape([n, 3])
}

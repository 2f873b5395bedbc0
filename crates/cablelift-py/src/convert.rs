//! Conversions between Python objects, TOML values and numpy arrays.

use cablelift_core::model::value::MAX_DEPTH;
use nalgebra::{Matrix3, SMatrix, Vector3};
use numpy::{AllowTypeChange, PyArray1, PyArray2, PyArrayLikeDyn, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyComplex, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use toml::{Table, Value};

use crate::errors::{config_error, input_error};

/// A Python value (dict, list, tuple, str, int, float, bool, numpy array or scalar) as TOML.
/// `key` is the key path so far, for the error that names a value TOML cannot hold. Values
/// nested deeper than a scenario may be ([`MAX_DEPTH`]) and values that contain themselves are
/// refused.
pub fn to_toml(obj: &Bound<'_, PyAny>, origin: &str, key: &str) -> PyResult<Value> {
    Converter {
        origin,
        containers: Vec::new(),
    }
    .value(obj, key, 0)
}

/// A Python dict with string keys as a TOML table (see [`to_toml`]).
pub fn dict_to_table(dict: &Bound<'_, PyDict>, origin: &str, key: &str) -> PyResult<Table> {
    Converter {
        origin,
        containers: Vec::new(),
    }
    .table(dict, key, 0)
}

/// The walk of [`to_toml`]: the containers on the path from the root, to tell a cycle.
struct Converter<'a> {
    origin: &'a str,
    containers: Vec<usize>,
}

impl Converter<'_> {
    fn error(&self, py: Python<'_>, key: &str, reason: String) -> PyErr {
        config_error(py, self.origin, key, reason)
    }

    /// Enters the container `obj` at nesting `depth`, refusing a cycle or too deep a value.
    fn enter(&mut self, obj: &Bound<'_, PyAny>, key: &str, depth: usize) -> PyResult<()> {
        let id = obj.as_ptr() as usize;
        if self.containers.contains(&id) {
            return Err(self.error(
                obj.py(),
                key,
                "the value contains itself (a list or dict that holds itself cannot be a \
                 scenario value)"
                    .into(),
            ));
        }
        if depth >= MAX_DEPTH {
            return Err(self.error(
                obj.py(),
                key,
                format!("tables and arrays nest deeper than {MAX_DEPTH} levels; a scenario nests at most {MAX_DEPTH}"),
            ));
        }
        self.containers.push(id);
        Ok(())
    }

    fn value(&mut self, obj: &Bound<'_, PyAny>, key: &str, depth: usize) -> PyResult<Value> {
        let py = obj.py();
        // bool before int: Python's bool is an int.
        if let Ok(b) = obj.cast::<PyBool>() {
            return Ok(Value::Boolean(b.is_true()));
        }
        if obj.is_instance_of::<PyInt>() {
            return obj
                .extract::<i64>()
                .map(Value::Integer)
                .map_err(|_| self.error(py, key, "integer out of the 64-bit range".into()));
        }
        if let Ok(f) = obj.cast::<PyFloat>() {
            return Ok(Value::Float(f.value()));
        }
        if let Ok(s) = obj.cast::<PyString>() {
            return s
                .to_str()
                .map(|s| Value::String(s.to_owned()))
                .map_err(|_| self.error(py, key, "a string that is not valid UTF-8".into()));
        }
        if let Ok(d) = obj.cast::<PyDict>() {
            return self.table(d, key, depth).map(Value::Table);
        }
        if obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>() {
            self.enter(obj, key, depth)?;
            let items = obj
                .try_iter()?
                .enumerate()
                .map(|(i, item)| self.value(&item?, &format!("{key}[{i}]"), depth + 1))
                .collect::<PyResult<Vec<_>>>()?;
            self.containers.pop();
            return Ok(Value::Array(items));
        }
        // numpy arrays and scalars (and anything else array-like) through `tolist()`, one
        // level deeper each time: an object whose `tolist()` returns another such object
        // reaches the depth limit instead of the end of the stack.
        if obj.hasattr("tolist").unwrap_or(false) {
            if let Ok(list) = obj.call_method0("tolist") {
                if !list.is(obj) {
                    if depth + 1 >= MAX_DEPTH {
                        return Err(self.error(
                            py,
                            key,
                            format!("`tolist()` goes deeper than {MAX_DEPTH} levels"),
                        ));
                    }
                    return self.value(&list, key, depth + 1);
                }
            }
        }
        let type_name = obj
            .get_type()
            .name()
            .map_or_else(|_| "?".to_owned(), |n| n.to_string());
        Err(self.error(
            py,
            key,
            format!("a value of type {type_name} cannot be a scenario value (numbers, strings, booleans, lists, tables)"),
        ))
    }

    fn table(&mut self, dict: &Bound<'_, PyDict>, key: &str, depth: usize) -> PyResult<Table> {
        let py = dict.py();
        self.enter(dict.as_any(), key, depth)?;
        let mut table = Table::new();
        for (k, v) in dict.iter() {
            let Ok(name) = k.cast::<PyString>() else {
                return Err(self.error(py, key, format!("table keys must be strings, got {k}")));
            };
            let name = name
                .to_str()
                .map_err(|_| self.error(py, key, "a key that is not valid UTF-8".into()))?
                .to_owned();
            let child_key = if key.is_empty() {
                name.clone()
            } else {
                format!("{key}.{name}")
            };
            table.insert(name, self.value(&v, &child_key, depth + 1)?);
        }
        self.containers.pop();
        Ok(table)
    }
}

/// An argument of a call from Python: whatever `T` takes, and a value it cannot take is an
/// `InputError` saying what was expected (PyO3's own extraction raises `TypeError` or
/// `OverflowError`, outside cablelift's exception tree), for instance a negative or huge
/// robot index, or a string where a number belongs. PyO3 adds a note naming the argument.
pub struct Arg<T>(pub T);

impl<T> std::ops::Deref for Arg<T> {
    type Target = T;

    fn deref(&self) -> &T {
        &self.0
    }
}

impl<'a, 'py, T> FromPyObject<'a, 'py> for Arg<T>
where
    T: FromPyObject<'a, 'py>,
{
    type Error = PyErr;

    fn extract(obj: Borrowed<'a, 'py, PyAny>) -> PyResult<Self> {
        let py = obj.py();
        T::extract(obj).map(Arg).map_err(|e| {
            let e: PyErr = e.into();
            let given = obj
                .get_type()
                .name()
                .map_or_else(|_| "?".to_owned(), |n| n.to_string());
            input_error(
                py,
                format!(
                    "expected {}, got a value of type {given} ({})",
                    expected::<T>(),
                    e.value(py)
                ),
            )
        })
    }
}

/// An array argument of real numbers: anything numpy makes a float64 array of. Complex numbers
/// are refused rather than cut to their real part (numpy's cast would only warn), and a value
/// numpy cannot convert is an `InputError`.
pub struct Floats<'py>(pub PyArrayLikeDyn<'py, f64, AllowTypeChange>);

impl<'py> std::ops::Deref for Floats<'py> {
    type Target = PyArrayLikeDyn<'py, f64, AllowTypeChange>;

    fn deref(&self) -> &Self::Target {
        &self.0
    }
}

impl<'a, 'py> FromPyObject<'a, 'py> for Floats<'py> {
    type Error = PyErr;

    fn extract(obj: Borrowed<'a, 'py, PyAny>) -> PyResult<Self> {
        let py = obj.py();
        let complex = obj.is_instance_of::<PyComplex>()
            || obj
                .getattr("dtype")
                .and_then(|d| d.getattr("kind"))
                .and_then(|k| k.extract::<String>())
                .is_ok_and(|k| k == "c");
        if complex {
            return Err(input_error(
                py,
                "expected real numbers, got complex ones (take their real part or magnitude \
                 first)"
                    .into(),
            ));
        }
        Arg::<PyArrayLikeDyn<'py, f64, AllowTypeChange>>::extract(obj).map(|a| Floats(a.0))
    }
}

/// What an argument of type `T` takes, in words.
fn expected<T>() -> &'static str {
    let name = std::any::type_name::<T>();
    if name == "f64" {
        "a number"
    } else if ["usize", "isize", "u64", "i64", "u32"].contains(&name) {
        "an integer in range"
    } else if name.contains("str") || name.contains("String") || name.contains("PathBuf") {
        "a string"
    } else if name.starts_with('(') || name.contains("Vec<") {
        "a sequence of the right length and kind"
    } else if name.contains("PyArrayLike") {
        "an array of numbers"
    } else if name.contains("PyDict") {
        "a dict"
    } else {
        "a value of another type"
    }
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

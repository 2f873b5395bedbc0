//! The exception tree and the mapping from the core's `Error`; the panic barrier.

use std::panic::{catch_unwind, AssertUnwindSafe};

use cablelift_core::Error;
use pyo3::exceptions::{PyException, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyTuple, PyType};

/// Exception classes, created once at module initialisation (they need two bases, which PyO3's
/// `create_exception!` cannot give, so they are made with `type(name, bases, dict)`).
struct Classes {
    config: Py<PyType>,
    model: Py<PyType>,
    input: Py<PyType>,
    simulation: Py<PyType>,
    internal: Py<PyType>,
}

static CLASSES: PyOnceLock<Classes> = PyOnceLock::new();

fn make_type<'py>(
    py: Python<'py>,
    name: &str,
    bases: &[&Bound<'py, PyType>],
    doc: &str,
) -> PyResult<Bound<'py, PyType>> {
    let dict = PyDict::new(py);
    dict.set_item("__doc__", doc)?;
    dict.set_item("__module__", "cablelift")?;
    let bases = PyTuple::new(py, bases)?;
    Ok(py
        .get_type::<PyType>()
        .call1((name, bases, dict))?
        .cast_into::<PyType>()?)
}

/// Creates the exception classes and adds them to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    let exception = py.get_type::<PyException>();
    let value_error = py.get_type::<PyValueError>();
    let runtime_error = py.get_type::<PyRuntimeError>();
    let base = make_type(
        py,
        "CableliftError",
        &[&exception],
        "Root of every error cablelift raises.",
    )?;
    let config = make_type(
        py,
        "ConfigError",
        &[&base, &value_error],
        "A scenario could not be read: syntax, unknown key, wrong type, missing value, unknown \
         name. `origin` names the file, `key` the key path, `reason` what is wrong.",
    )?;
    let model = make_type(
        py,
        "ModelError",
        &[&config],
        "A scenario that reads fine but describes a team that cannot exist or cannot fly.",
    )?;
    let input = make_type(
        py,
        "InputError",
        &[&base, &value_error],
        "An argument out of its domain: wrong shape, not finite, out of range.",
    )?;
    let simulation = make_type(
        py,
        "SimulationError",
        &[&base, &runtime_error],
        "A simulation that cannot go on (a state that became non-finite, names the body).",
    )?;
    let internal = make_type(
        py,
        "InternalError",
        &[&base, &runtime_error],
        "A bug in cablelift: a Rust panic stopped at the boundary. Please report it.",
    )?;
    for class in [&base, &config, &model, &input, &simulation, &internal] {
        m.add(class.name()?, class)?;
    }
    let classes = Classes {
        config: config.unbind(),
        model: model.unbind(),
        input: input.unbind(),
        simulation: simulation.unbind(),
        internal: internal.unbind(),
    };
    // A second initialisation (a sub-interpreter) keeps the first classes.
    let _ = CLASSES.set(py, classes);
    Ok(())
}

fn classes(py: Python<'_>) -> &Classes {
    CLASSES
        .get(py)
        .expect("the exception classes are created when the module is imported")
}

/// An exception of `class` with message `message` and the given attributes.
fn raise(py: Python<'_>, class: &Py<PyType>, message: String, attrs: &[(&str, &str)]) -> PyErr {
    let build = || -> PyResult<PyErr> {
        let instance = class.bind(py).call1((message.clone(),))?;
        for (name, value) in attrs {
            instance.setattr(*name, *value)?;
        }
        Ok(PyErr::from_value(instance))
    };
    build().unwrap_or_else(|e| e)
}

/// The Python exception for a core error.
pub fn to_py(py: Python<'_>, error: Error) -> PyErr {
    let c = classes(py);
    let message = error.to_string();
    match &error {
        Error::Config {
            origin,
            key,
            message: reason,
        } => raise(
            py,
            &c.config,
            message,
            &[("origin", origin), ("key", key), ("reason", reason)],
        ),
        Error::Model {
            origin,
            key,
            message: reason,
        } => raise(
            py,
            &c.model,
            message,
            &[("origin", origin), ("key", key), ("reason", reason)],
        ),
        Error::InvalidInput(_) => raise(py, &c.input, message, &[]),
        Error::Solver { .. } => raise(
            py,
            &c.simulation,
            message,
            &[("body", ""), ("quantity", "")],
        ),
        Error::Diverged { filter, .. } => raise(
            py,
            &c.simulation,
            message,
            &[("body", filter), ("quantity", "state")],
        ),
        Error::NonFinite { body, quantity, .. } => raise(
            py,
            &c.simulation,
            message,
            &[("body", body), ("quantity", quantity)],
        ),
    }
}

/// An `InputError` raised by the bindings themselves (conversions).
pub fn input_error(py: Python<'_>, message: String) -> PyErr {
    raise(py, &classes(py).input, message, &[])
}

/// A `ConfigError` raised by the bindings themselves (a Python value that is not TOML).
pub fn config_error(py: Python<'_>, origin: &str, key: &str, reason: String) -> PyErr {
    let message = if key.is_empty() {
        format!("{origin}: {reason}")
    } else {
        format!("{origin}: {key}: {reason}")
    };
    raise(
        py,
        &classes(py).config,
        message,
        &[("origin", origin), ("key", key), ("reason", &reason)],
    )
}

/// Keeps Rust's default panic message off stderr: a panic inside [`guard`] reaches Python as an
/// `InternalError` carrying that message, and printing it as well would only repeat it out of
/// place (set `CABLELIFT_PANIC_BACKTRACE=1` to have Rust print it, with its backtrace).
pub fn quiet_panics() {
    if std::env::var_os("CABLELIFT_PANIC_BACKTRACE").is_none() {
        std::panic::set_hook(Box::new(|_| {}));
    }
}

/// The state behind `mutex`, or an `InputError` when another thread holds it now: a native
/// object flown or stepped by one thread at a time refuses a second one instead of blocking
/// it (and the GIL with it) or raising a bare `RuntimeError`. `what` names the object.
pub fn lock<'a, T>(
    py: Python<'_>,
    mutex: &'a std::sync::Mutex<T>,
    what: &str,
) -> PyResult<std::sync::MutexGuard<'a, T>> {
    match mutex.try_lock() {
        Ok(guard) => Ok(guard),
        // A panic inside an earlier call (turned into InternalError by `guard`) may have left
        // the state half-way through a step: it is not used again.
        Err(std::sync::TryLockError::Poisoned(_)) => Err(raise(
            py,
            &classes(py).internal,
            format!(
                "internal error in cablelift (a bug): an earlier call failed inside this {what}, \
                 which can no longer be used; make a new one"
            ),
            &[],
        )),
        Err(std::sync::TryLockError::WouldBlock) => Err(input_error(
            py,
            format!(
                "this {what} is in use by another thread: one belongs to one thread at a time \
                 (give each thread its own)"
            ),
        )),
    }
}

/// Runs `f`, turning a panic into `InternalError` so that no panic crosses into Python.
pub fn guard<T>(py: Python<'_>, f: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(result) => result,
        Err(payload) => {
            let what = payload
                .downcast_ref::<&str>()
                .map(|s| (*s).to_owned())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".to_owned());
            let message = format!("internal error in cablelift (a bug): {what}");
            Err(raise(py, &classes(py).internal, message, &[]))
        }
    }
}

/// `Err(e)` → Python exception, inside [`guard`].
pub trait IntoPyResult<T> {
    fn py_err(self, py: Python<'_>) -> PyResult<T>;
}

impl<T> IntoPyResult<T> for cablelift_core::Result<T> {
    fn py_err(self, py: Python<'_>) -> PyResult<T> {
        self.map_err(|e| to_py(py, e))
    }
}

//! Python bindings of cablelift-core, built by maturin as `cablelift._native`.
//!
//! Only conversions, `#[pyclass]` wrappers and error mapping live here; every computation is in
//! the core. Every entry point that computes runs inside `errors::guard`, so a Rust panic
//! becomes `InternalError` instead of crossing into Python (plain field reads cannot panic).

mod agent;
mod args;
mod config;
mod control;
mod convert;
mod dynamics;
mod errors;
mod estimation;
mod filters;
mod metrics;
mod sim;
mod world;

use pyo3::prelude::*;

/// Panics inside the panic barrier: a self-test that the barrier turns a panic into
/// `InternalError` instead of letting it cross into Python.
#[pyfunction]
fn _panic_barrier_selftest(py: Python<'_>) -> PyResult<()> {
    errors::guard(py, || panic!("panic barrier self-test"))
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    errors::register(m)?;
    errors::quiet_panics();
    m.add_class::<config::Config>()?;
    m.add_class::<sim::Simulator>()?;
    m.add_class::<sim::Snapshot>()?;
    m.add_function(wrap_pyfunction!(dynamics::taut_accelerations, m)?)?;
    m.add_function(wrap_pyfunction!(control::distribute_wrench, m)?)?;
    m.add_function(wrap_pyfunction!(world::time_agent_step, m)?)?;
    m.add_class::<world::Flight>()?;
    m.add_class::<agent::Agent>()?;
    m.add_function(wrap_pyfunction!(metrics::flight_metrics, m)?)?;
    m.add_function(wrap_pyfunction!(metrics::error_stats, m)?)?;
    m.add_function(wrap_pyfunction!(metrics::euler_rpy, m)?)?;
    m.add_function(wrap_pyfunction!(metrics::cable_angles, m)?)?;
    m.add_class::<estimation::Camera>()?;
    m.add_class::<filters::CableEkf>()?;
    m.add_class::<filters::PayloadEskf>()?;
    m.add_function(wrap_pyfunction!(estimation::payload_pose, m)?)?;
    m.add_function(wrap_pyfunction!(estimation::attach_point_from_pixel, m)?)?;
    m.add_function(wrap_pyfunction!(estimation::chi_square_quantile, m)?)?;
    m.add_function(wrap_pyfunction!(config::load_config, m)?)?;
    m.add_function(wrap_pyfunction!(config::builtin_scenarios, m)?)?;
    m.add_function(wrap_pyfunction!(config::builtin_scenario_text, m)?)?;
    m.add_function(wrap_pyfunction!(_panic_barrier_selftest, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}

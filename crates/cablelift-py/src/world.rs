//! `fly`: a whole flight in Rust, GIL released, and its tracking summary.

use cablelift_core::world::World;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::config::Config;
use crate::errors::{guard, IntoPyResult};

/// Flies the scenario's whole flight and returns its summary (native part of `cablelift.fly`).
#[pyfunction]
pub fn fly<'py>(py: Python<'py>, config: &Bound<'py, Config>) -> PyResult<Bound<'py, PyDict>> {
    guard(py, || {
        let scenario = config.get().scenario.clone();
        let mut world = World::new(&scenario).py_err(py)?;
        let start = std::time::Instant::now();
        let log = py.detach(|| world.run()).py_err(py)?;
        let wall = start.elapsed().as_secs_f64();
        let s = log.summary();
        let d = PyDict::new(py);
        d.set_item("rmse", s.rmse.to_vec())?;
        d.set_item("saturated_fraction", s.saturated_fraction)?;
        d.set_item("all_taut", s.all_taut)?;
        d.set_item("min_robot_distance", s.min_robot_distance)?;
        d.set_item("min_gear_clearance", s.min_gear_clearance)?;
        d.set_item("max_cable_angle", s.max_cable_angle)?;
        d.set_item("window", (s.window.0, s.window.1))?;
        d.set_item("last_phase", format!("{:?}", s.last_phase).to_lowercase())?;
        d.set_item("simulated_s", log.time.last().copied().unwrap_or(0.0))?;
        d.set_item("wall_s", wall)?;
        Ok(d)
    })
}

//! `fly`: a whole flight in Rust, GIL released, its summary and the paper's statistics.

use cablelift_core::world::{Metrics, Stats, World};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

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
        d.set_item("metrics", metrics(py, &log.metrics())?)?;
        Ok(d)
    })
}

fn stats<'py>(py: Python<'py>, s: &Stats) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("mean", s.mean)?;
    d.set_item("rmse", s.rmse)?;
    d.set_item("std", s.std)?;
    d.set_item("max", s.max)?;
    Ok(d)
}

fn axes<'py>(py: Python<'py>, names: [&str; 6], s: &[Stats; 6]) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (name, st) in names.iter().zip(s) {
        d.set_item(*name, stats(py, st)?)?;
    }
    Ok(d)
}

/// Tables II–V in the layout of the run folder's `metrics.json`.
fn metrics<'py>(py: Python<'py>, m: &Metrics) -> PyResult<Bound<'py, PyDict>> {
    let pose = ["x", "y", "z", "roll", "pitch", "yaw"];
    let d = PyDict::new(py);
    d.set_item("tracking", axes(py, pose, &m.tracking)?)?;
    d.set_item("pose_estimation", axes(py, pose, &m.pose_estimation)?)?;
    d.set_item(
        "velocity_estimation",
        axes(
            py,
            ["vx", "vy", "vz", "wx", "wy", "wz"],
            &m.velocity_estimation,
        )?,
    )?;
    let cable = PyList::empty(py);
    for (k, c) in m.cable.iter().enumerate() {
        let e = PyDict::new(py);
        e.set_item("robot", k + 1)?;
        e.set_item("angle", stats(py, &c.angle)?)?;
        e.set_item("rate", stats(py, &c.rate)?)?;
        e.set_item("nees", c.nees)?;
        cable.append(e)?;
    }
    d.set_item("cable", cable)?;
    d.set_item("payload_nees", m.payload_nees)?;
    let window = PyDict::new(py);
    window.set_item("start_s", m.window.0)?;
    window.set_item("end_s", m.window.1)?;
    d.set_item("window", window)?;
    d.set_item("samples", m.samples)?;
    Ok(d)
}

/// Wall time of robot 1's whole on-board step (IMU reading, the others' messages, a detection
/// exposed 32 ms before every tenth step, estimation and control) in flight, 3 s into the scenario's trajectory:
/// seconds per step for each of `repeats` runs of `steps` steps, GIL released. The same step
/// as `cargo bench --bench estimation`'s `agent_step`, for comparing with Python code.
#[pyfunction]
#[pyo3(signature = (config, steps = 2500, repeats = 5))]
pub fn time_agent_step(
    py: Python<'_>,
    config: &Bound<'_, Config>,
    steps: usize,
    repeats: usize,
) -> PyResult<Vec<f64>> {
    guard(py, || {
        use cablelift_core::agent::Message;
        use cablelift_core::sim::{Detection, Plant};
        use cablelift_core::world::FlightLog;
        let scenario = config.get().scenario.clone();
        let mut world = World::new(&scenario).py_err(py)?;
        let window_start = scenario.phases.rest + 10.0;
        let mut log = FlightLog::default();
        world.run_until(window_start, &mut log).py_err(py)?;
        let state = world.plant().state().clone();
        let t0 = state.time;
        let mut messages = Vec::new();
        for agent in &world.agents()[1..] {
            messages.push(agent.clone().control(t0, None).py_err(py)?.1);
        }
        let Some(detection) = world.sensors().clone().camera(&state, 0) else {
            return Err(crate::errors::input_error(
                py,
                "robot 1 does not see its tag at the benchmark's instant".into(),
            ));
        };
        let times = py.detach(|| -> cablelift_core::Result<Vec<f64>> {
            let mut out = Vec::with_capacity(repeats);
            for _ in 0..repeats {
                let mut agent = world.agents()[0].clone();
                let mut sensors = world.sensors().clone();
                let mut t = t0;
                let start = std::time::Instant::now();
                for i in 0..steps {
                    t += 0.004;
                    let mut reading = sensors.imu(&state, 0);
                    reading.stamp = t;
                    agent.on_imu(&reading);
                    for m in &messages {
                        agent.on_message(&Message { stamp: t, ..*m });
                    }
                    if i.is_multiple_of(10) {
                        agent.on_detection(&Detection {
                            // Exposed 32 ms ago: the camera's latency, as in flight.
                            stamp: t - 0.032,
                            ..detection
                        });
                    }
                    std::hint::black_box(agent.control(t, None)?);
                }
                out.push(start.elapsed().as_secs_f64() / steps as f64);
            }
            Ok(out)
        });
        times.py_err(py)
    })
}

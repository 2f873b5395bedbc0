//! `Simulator`: the plant alone, stepped from Python in batches with the GIL released.

use cablelift_core::dynamics::{BodyState, RobotState, TeamState};
use cablelift_core::math::wxyz_from_quaternion;
use cablelift_core::sim::{AnalyticPlant, Plant, PlantData};
use nalgebra::Vector3;
use numpy::{PyArray1, PyArrayMethods};
use std::sync::{Mutex, MutexGuard};

use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::args::{get_array1, get_array2, quaternion};
use crate::config::Config;
use crate::convert::{Arg, Floats};
use crate::errors::{guard, input_error, IntoPyResult};

/// The plant and its commands (rows of four, reused between calls).
struct Stepping {
    plant: AnalyticPlant,
    commands: Vec<[f64; 4]>,
}

/// The plant of one scenario (native part of `cablelift.Simulator`). One thread steps it at a
/// time: a call while another thread steps it is an `InputError`.
#[pyclass(module = "cablelift._native", name = "Simulator", frozen)]
pub struct Simulator {
    inner: Mutex<Stepping>,
}

/// Everything of a simulator's plant that evolves (native part of
/// `cablelift.Simulator.snapshot`): the bodies, the gust stream, the wind and the solver's warm
/// start. Opaque; `Simulator.restore` puts it back.
#[pyclass(module = "cablelift._native", name = "PlantSnapshot", frozen)]
pub struct Snapshot {
    inner: PlantData,
}

#[pymethods]
impl Snapshot {
    /// Simulated time of the snapshot, s.
    #[getter]
    fn time(&self) -> f64 {
        self.inner.state().time
    }
}

impl Simulator {
    fn lock(&self, py: Python<'_>) -> PyResult<MutexGuard<'_, Stepping>> {
        crate::errors::lock(py, &self.inner, "Simulator")
    }
}

fn flat<'py>(py: Python<'py>, values: Vec<f64>, shape: &[usize]) -> PyResult<Bound<'py, PyAny>> {
    let array = PyArray1::from_vec(py, values);
    Ok(match shape {
        [_] => array.into_any(),
        [a, b] => array.reshape([*a, *b])?.into_any(),
        _ => unreachable!("1-D and 2-D arrays only"),
    })
}

/// The state as a dict of numpy arrays (names of `cablelift.SimState`).
fn state_dict<'py>(
    py: Python<'py>,
    state: &TeamState,
    tensions: &[f64],
    taut: &[bool],
) -> PyResult<Bound<'py, PyDict>> {
    let n = state.robots.len();
    let d = PyDict::new(py);
    let p = &state.payload;
    d.set_item("time", state.time)?;
    d.set_item(
        "payload_position",
        flat(py, p.position.as_slice().to_vec(), &[3])?,
    )?;
    d.set_item(
        "payload_quaternion_wxyz",
        flat(py, wxyz_from_quaternion(&p.orientation).to_vec(), &[4])?,
    )?;
    d.set_item(
        "payload_velocity",
        flat(py, p.velocity.as_slice().to_vec(), &[3])?,
    )?;
    d.set_item(
        "payload_angular_velocity",
        flat(py, p.angular_velocity.as_slice().to_vec(), &[3])?,
    )?;
    let rows =
        |f: &dyn Fn(&RobotState) -> Vec<f64>| state.robots.iter().flat_map(f).collect::<Vec<f64>>();
    d.set_item(
        "robot_position",
        flat(py, rows(&|r| r.body.position.as_slice().to_vec()), &[n, 3])?,
    )?;
    d.set_item(
        "robot_quaternion_wxyz",
        flat(
            py,
            rows(&|r| wxyz_from_quaternion(&r.body.orientation).to_vec()),
            &[n, 4],
        )?,
    )?;
    d.set_item(
        "robot_velocity",
        flat(py, rows(&|r| r.body.velocity.as_slice().to_vec()), &[n, 3])?,
    )?;
    d.set_item(
        "robot_angular_velocity",
        flat(
            py,
            rows(&|r| r.body.angular_velocity.as_slice().to_vec()),
            &[n, 3],
        )?,
    )?;
    d.set_item(
        "rotor_speed",
        flat(py, rows(&|r| r.rotor_speeds.to_vec()), &[n, 4])?,
    )?;
    d.set_item("cable_tension", flat(py, tensions.to_vec(), &[n])?)?;
    d.set_item("cable_taut", PyArray1::from_iter(py, taut.iter().copied()))?;
    Ok(d)
}

/// A `TeamState` from the dict that `state_dict` makes (every key checked).
fn state_from_dict(py: Python<'_>, d: &Bound<'_, PyDict>, n: usize) -> PyResult<TeamState> {
    let time: f64 = d
        .get_item("time")?
        .ok_or_else(|| input_error(py, "the state has no `time`".into()))?
        .extract()
        .map_err(|_| input_error(py, "`time` must be a number of seconds".into()))?;
    let v3 = |key: &str| -> PyResult<Vector3<f64>> {
        Ok(Vector3::from_column_slice(&get_array1(py, d, key, 3)?))
    };
    let payload = BodyState {
        position: v3("payload_position")?,
        velocity: v3("payload_velocity")?,
        orientation: quaternion(
            py,
            "payload_quaternion_wxyz",
            &get_array1(py, d, "payload_quaternion_wxyz", 4)?,
        )?,
        angular_velocity: v3("payload_angular_velocity")?,
    };
    let position = get_array2(py, d, "robot_position", n, 3)?;
    let velocity = get_array2(py, d, "robot_velocity", n, 3)?;
    let rate = get_array2(py, d, "robot_angular_velocity", n, 3)?;
    let quat = get_array2(py, d, "robot_quaternion_wxyz", n, 4)?;
    let speeds = get_array2(py, d, "rotor_speed", n, 4)?;
    let robots = (0..n)
        .map(|k| {
            Ok(RobotState {
                body: BodyState {
                    position: Vector3::from_column_slice(&position[3 * k..3 * k + 3]),
                    velocity: Vector3::from_column_slice(&velocity[3 * k..3 * k + 3]),
                    orientation: quaternion(py, "robot_quaternion_wxyz", &quat[4 * k..4 * k + 4])?,
                    angular_velocity: Vector3::from_column_slice(&rate[3 * k..3 * k + 3]),
                },
                rotor_speeds: [
                    speeds[4 * k],
                    speeds[4 * k + 1],
                    speeds[4 * k + 2],
                    speeds[4 * k + 3],
                ],
            })
        })
        .collect::<PyResult<Vec<_>>>()?;
    Ok(TeamState {
        time,
        payload,
        robots,
    })
}

#[pymethods]
impl Simulator {
    #[new]
    #[pyo3(signature = (config, backend = Arg("analytic")), text_signature = "(config, backend='analytic')")]
    fn new(py: Python<'_>, config: Arg<Bound<'_, Config>>, backend: Arg<&str>) -> PyResult<Self> {
        let backend = backend.0;
        guard(py, || {
            if backend != "analytic" {
                return Err(input_error(
                    py,
                    format!("backend `{backend}` is not available: this build has the `analytic` backend only"),
                ));
            }
            let scenario = &config.get().scenario;
            let plant = AnalyticPlant::new(scenario).py_err(py)?;
            Ok(Self {
                inner: Mutex::new(Stepping {
                    commands: vec![[0.0; 4]; scenario.team.len()],
                    plant,
                }),
            })
        })
    }

    /// Runs `steps` physics steps with rotor speed commands `rotor_speed_cmd` (rad/s, shape
    /// (n, 4)), inside Rust with the GIL released.
    #[pyo3(signature = (rotor_speed_cmd, steps = Arg(1)), text_signature = "($self, rotor_speed_cmd, steps=1)")]
    fn step(&self, py: Python<'_>, rotor_speed_cmd: Floats<'_>, steps: Arg<usize>) -> PyResult<()> {
        let steps = steps.0;
        guard(py, || {
            let mut inner = self.lock(py)?;
            let Stepping { plant, commands } = &mut *inner;
            let n = commands.len();
            let array = rotor_speed_cmd.as_array();
            if array.shape() != [n, 4] {
                return Err(input_error(
                    py,
                    format!(
                        "rotor_speed_cmd has shape {:?}, expected ({n}, 4)",
                        array.shape()
                    ),
                ));
            }
            for (k, row) in commands.iter_mut().enumerate() {
                for (i, w) in row.iter_mut().enumerate() {
                    *w = array[[k, i]];
                }
            }
            // A stretch of steps at a time, looking at Python's signals between them, so
            // that Ctrl-C stops a long call.
            let chunk = (crate::world::SIGNAL_CHECK_S / plant.scenario().physics_step())
                .ceil()
                .max(1.0) as usize;
            let mut left = steps;
            while left > 0 {
                let now = left.min(chunk);
                let commands = &*commands;
                py.detach(|| plant.step(commands, now)).py_err(py)?;
                left -= now;
                if left > 0 {
                    py.check_signals()?;
                }
            }
            Ok(())
        })
    }

    /// The state as a dict of numpy arrays.
    fn state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        guard(py, || {
            let inner = self.lock(py)?;
            state_dict(
                py,
                inner.plant.state(),
                inner.plant.cable_tensions(),
                inner.plant.cable_taut(),
            )
        })
    }

    /// Replaces the state from a dict shaped like `state()` (tension and taut are ignored).
    fn set_state(&self, py: Python<'_>, state: Arg<Bound<'_, PyDict>>) -> PyResult<()> {
        guard(py, || {
            let mut inner = self.lock(py)?;
            let n = inner.commands.len();
            let state = state_from_dict(py, &state, n)?;
            inner.plant.set_state(&state).py_err(py)
        })
    }

    /// Everything that evolves, to `restore` later.
    fn snapshot(&self, py: Python<'_>) -> PyResult<Snapshot> {
        guard(py, || {
            Ok(Snapshot {
                inner: self.lock(py)?.plant.snapshot(),
            })
        })
    }

    /// Puts back a snapshot of this simulator or another of the same scenario: it continues
    /// bit for bit. A snapshot of another team is an `InputError` and changes nothing.
    fn restore(&self, py: Python<'_>, snapshot: PyRef<'_, Snapshot>) -> PyResult<()> {
        guard(py, || {
            let mut inner = self.lock(py)?;
            inner.plant.restore(&snapshot.inner).py_err(py)
        })
    }

    /// The scenario's initial state, as a dict.
    fn initial_state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        guard(py, || {
            let state = AnalyticPlant::initial_state(self.lock(py)?.plant.scenario());
            let n = state.robots.len();
            state_dict(py, &state, &vec![0.0; n], &vec![false; n])
        })
    }

    /// A taut hover at `height` m, as a dict (see `cablelift.Simulator.hover_state`).
    fn hover_state<'py>(&self, py: Python<'py>, height: Arg<f64>) -> PyResult<Bound<'py, PyDict>> {
        let height = height.0;
        guard(py, || {
            if !height.is_finite() {
                return Err(input_error(
                    py,
                    format!("height must be finite, got {height}"),
                ));
            }
            let inner = self.lock(py)?;
            let scenario = inner.plant.scenario();
            let state = AnalyticPlant::hover_state(scenario, height);
            let n = state.robots.len();
            // The equilibrium's tensions: each cable holds an equal share of the payload.
            let share = scenario.team.payload.mass * scenario.physics.gravity / n as f64;
            state_dict(py, &state, &vec![share; n], &vec![true; n])
        })
    }

    /// Largest cable stretch seen since the state was set, m.
    #[getter]
    fn max_cable_stretch(&self, py: Python<'_>) -> PyResult<f64> {
        Ok(self.lock(py)?.plant.max_cable_stretch())
    }

    /// Simulated time, s.
    #[getter]
    fn time(&self, py: Python<'_>) -> PyResult<f64> {
        Ok(self.lock(py)?.plant.state().time)
    }
}

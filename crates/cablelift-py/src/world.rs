//! `Flight`: a whole flight driven from Python (`cablelift.world.drive`), a stretch at a time
//! with the GIL released in `pixels` mode, at its camera instants in `images` mode; its
//! summary with the paper's statistics, and its log.

use std::sync::{Mutex, MutexGuard};

use cablelift_core::math::wxyz_from_quaternion;
use cablelift_core::sim::Plant;
use cablelift_core::world::{AgentReplay, FlightLog, Outcome, World};
use nalgebra::Vector3;
use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::config::Config;
use crate::convert::{matrix3, rows3, vector3, Arg};
use crate::errors::{guard, input_error, IntoPyResult};

/// Simulated seconds flown between two looks at Python's signals: Ctrl-C stops a flight
/// within this much simulated work (milliseconds of wall time in `pixels` mode).
pub const SIGNAL_CHECK_S: f64 = 0.2;

/// How a flight ended, as a dict: `status` (`"completed"`, `"aborted"`, or `"flying"` while it
/// goes on), and for an aborted flight its `reason` (`"diverged"`, `"numerical_failure"`,
/// `"time_limit"`, …), `time` (s), `robot` (from 1, or None), `message` (a sentence) and
/// `detail`; always `trajectory_flown`, the share of the planned trajectory flown.
pub fn outcome_dict<'py>(
    py: Python<'py>,
    outcome: Option<&Outcome>,
    flown: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("trajectory_flown", flown)?;
    match outcome {
        None => {
            d.set_item("status", "flying")?;
        }
        Some(Outcome::Completed) => {
            d.set_item("status", "completed")?;
        }
        Some(o @ Outcome::Aborted { reason, time }) => {
            d.set_item("status", o.status())?;
            d.set_item("reason", reason.name())?;
            d.set_item("time", *time)?;
            d.set_item("robot", reason.robot().map(|k| k + 1))?;
            d.set_item("message", o.to_string())?;
            d.set_item("detail", reason.to_string())?;
            if let cablelift_core::world::AbortReason::LandedEarly { touchdown, .. } = reason {
                d.set_item("touchdown", *touchdown)?;
            }
        }
    }
    Ok(d)
}

/// The scenario's faults and what the team noticed of them, as `summary()["faults"]` gives
/// them: per fault its `kind`, `robots` (from 1), `started` (s, or None if the flight ended
/// first), `detector` (`"own_tag"`, `"peer_silence"`, `"own_rotors"` or `"none"`),
/// `detected` (s, or None) with the robot that noticed it first (`detected_by`, from 1), and
/// `time_to_detect` (s, or None); and the team's false alarms (`time`, `robot` from 1, and
/// `peer` or `rotor` from 1): peers taken as silent, or rotors as weak, that no fault explains.
fn faults_dict<'py>(py: Python<'py>, world: &World) -> PyResult<Bound<'py, PyDict>> {
    let reports = PyList::empty(py);
    for r in world.fault_reports() {
        let d = PyDict::new(py);
        d.set_item("kind", r.kind.name())?;
        d.set_item("robots", r.robots.iter().map(|k| k + 1).collect::<Vec<_>>())?;
        d.set_item("started", r.started)?;
        d.set_item("detector", r.detector.name())?;
        d.set_item("detected", r.detected.map(|(t, _)| t))?;
        d.set_item("detected_by", r.detected.map(|(_, k)| k + 1))?;
        d.set_item("time_to_detect", r.time_to_detect())?;
        reports.append(d)?;
    }
    let alarms = PyList::empty(py);
    for a in world.false_alarms() {
        let d = PyDict::new(py);
        d.set_item("time", a.time)?;
        d.set_item("robot", a.robot + 1)?;
        match a.noticed {
            cablelift_core::agent::Noticed::PeerSilent(j) => d.set_item("peer", j + 1)?,
            cablelift_core::agent::Noticed::RotorWeak(i) => d.set_item("rotor", i + 1)?,
            _ => {}
        }
        alarms.append(d)?;
    }
    let d = PyDict::new(py);
    d.set_item("faults", reports)?;
    d.set_item("false_alarms", alarms)?;
    Ok(d)
}

/// The summary of a flown log, `wall` s after it started, `flown` the share of its trajectory.
fn summary<'py>(
    py: Python<'py>,
    log: &FlightLog,
    world: &World,
    wall: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let flown = world.trajectory_flown();
    let s = log.summary();
    let d = PyDict::new(py);
    d.set_item("faults", faults_dict(py, world)?)?;
    d.set_item("outcome", outcome_dict(py, s.outcome.as_ref(), flown)?)?;
    d.set_item("rmse", s.rmse.to_vec())?;
    d.set_item("saturated_fraction", s.saturated_fraction)?;
    d.set_item("all_taut", s.all_taut)?;
    d.set_item("min_robot_distance", s.min_robot_distance)?;
    d.set_item("min_gear_clearance", s.min_gear_clearance)?;
    d.set_item("max_cable_angle", s.max_cable_angle)?;
    d.set_item("peak_error", s.peak_error)?;
    d.set_item("window", (s.window.0, s.window.1))?;
    d.set_item("last_phase", format!("{:?}", s.last_phase).to_lowercase())?;
    d.set_item("simulated_s", log.time.last().copied().unwrap_or(0.0))?;
    d.set_item("wall_s", wall)?;
    d.set_item("metrics", crate::metrics::metrics_dict(py, &log.metrics())?)?;
    Ok(d)
}

/// The world and its log, flown by one thread at a time.
#[derive(Clone)]
struct Flying {
    world: World,
    log: FlightLog,
}

/// A flight driven from Python: in `pixels` mode `advance` flies it a stretch at a time; in
/// `images` mode, at every camera instant `next_exposures` returns what each camera needs to be
/// rendered and `deliver` takes each detection back. A flight is flown by one thread at a
/// time: a call while another thread flies it is an `InputError`, never a wait or a crash.
#[pyclass(module = "cablelift._native", name = "Flight", frozen)]
pub struct Flight {
    flying: Mutex<Flying>,
    start: std::time::Instant,
}

impl Flight {
    /// The flight, or an `InputError` when another thread is flying it now.
    fn lock(&self, py: Python<'_>) -> PyResult<MutexGuard<'_, Flying>> {
        crate::errors::lock(py, &self.flying, "Flight")
    }
}

#[pymethods]
impl Flight {
    #[new]
    fn new(py: Python<'_>, config: Arg<Bound<'_, Config>>) -> PyResult<Self> {
        guard(py, || {
            let scenario = config.get().scenario.clone();
            Ok(Self {
                flying: Mutex::new(Flying {
                    world: World::new(&scenario).py_err(py)?,
                    log: FlightLog::for_plan(&scenario),
                }),
                start: std::time::Instant::now(),
            })
        })
    }

    /// Flies on to the next camera instant: one dict per robot with `robot`, `time` (s) and
    /// the true `robot_position`, `robot_R`, `robot_velocity`, `robot_angular_velocity` (body),
    /// `payload_position`, `payload_R`, `payload_velocity`, `payload_angular_velocity` (body);
    /// empty once the flight is over.
    fn next_exposures<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        guard(py, || {
            let mut flying = self.lock(py)?;
            let Flying { world, log } = &mut *flying;
            let exposures = py.detach(|| world.next_exposures(log)).py_err(py)?;
            let mut out = Vec::with_capacity(exposures.len());
            for e in exposures {
                let d = PyDict::new(py);
                d.set_item("robot", e.robot)?;
                d.set_item("time", e.time)?;
                for (name, body) in [("robot", &e.robot_state), ("payload", &e.payload_state)] {
                    d.set_item(format!("{name}_position"), vector3(py, &body.position))?;
                    d.set_item(
                        format!("{name}_R"),
                        matrix3(py, body.orientation.to_rotation_matrix().matrix())?,
                    )?;
                    d.set_item(format!("{name}_velocity"), vector3(py, &body.velocity))?;
                    d.set_item(
                        format!("{name}_angular_velocity"),
                        vector3(py, &body.angular_velocity),
                    )?;
                }
                out.push(d);
            }
            Ok(out)
        })
    }

    /// What robot `robot`'s detector found in its image of the exposure at `time`: the tag
    /// centre `pixel` (u, v) and its `range` from the camera (m), or `pixel=None`.
    #[pyo3(signature = (robot, time, pixel, range = None))]
    fn deliver(
        &self,
        py: Python<'_>,
        robot: Arg<usize>,
        time: Arg<f64>,
        pixel: Option<Arg<(f64, f64)>>,
        range: Option<Arg<f64>>,
    ) -> PyResult<()> {
        let (robot, time) = (robot.0, time.0);
        let (pixel, range) = (pixel.map(|p| p.0), range.map(|r| r.0));
        guard(py, || {
            let found = match (pixel, range) {
                (Some((u, v)), Some(r)) => Some(([u, v], r)),
                (None, _) => None,
                (Some(_), None) => {
                    return Err(crate::errors::input_error(
                        py,
                        "a detection needs its range (from the tag's apparent size)".into(),
                    ))
                }
            };
            self.lock(py)?.world.deliver(robot, time, found).py_err(py)
        })
    }

    /// Records, from now on, every robot's inputs and commands (see `recording`). Only before
    /// the flight starts, and only on estimates (`state = "estimated"`); otherwise an
    /// `InputError`.
    fn record_inputs(&self, py: Python<'_>) -> PyResult<()> {
        guard(py, || self.lock(py)?.world.record_inputs().py_err(py))
    }

    /// Robot `robot`'s (from 0) recorded inputs, in their order, as `(kind, value)` pairs (see
    /// `cablelift.Agent`), and the rotor speeds its agent commanded at each control step,
    /// ``(m, 4)`` rad/s. `None` unless `record_inputs` was called.
    fn recording<'py>(
        &self,
        py: Python<'py>,
        robot: Arg<i64>,
    ) -> PyResult<Option<(Bound<'py, PyList>, Bound<'py, PyAny>)>> {
        guard(py, || {
            let flying = self.lock(py)?;
            let n = flying.world.agents().len();
            let k = usize::try_from(robot.0)
                .ok()
                .filter(|&k| k < n)
                .ok_or_else(|| input_error(py, format!("no robot {} in a team of {n}", robot.0)))?;
            let Some(r) = flying.world.recording(k) else {
                return Ok(None);
            };
            let inputs = PyList::empty(py);
            for input in &r.inputs {
                inputs.append(crate::agent::input_tuple(py, input)?)?;
            }
            let flat: Vec<f64> = r.commands.iter().flatten().copied().collect();
            let commands = PyArray1::from_vec(py, flat)
                .reshape([r.commands.len(), 4])?
                .into_any();
            Ok(Some((inputs, commands)))
        })
    }

    /// Whether the flight has ended (every robot landed, or it was aborted: see `outcome`).
    #[getter]
    fn done(&self, py: Python<'_>) -> PyResult<bool> {
        Ok(self.lock(py)?.world.done())
    }

    /// How the flight ended, as `summary()["outcome"]` gives it.
    #[getter]
    fn outcome<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        guard(py, || {
            let flying = self.lock(py)?;
            outcome_dict(py, flying.world.outcome(), flying.world.trajectory_flown())
        })
    }

    /// The plant's time, s.
    #[getter]
    fn time(&self, py: Python<'_>) -> PyResult<f64> {
        Ok(self.lock(py)?.world.plant().state().time)
    }

    /// In `pixels` mode: flies on until the plant's time reaches `until` (s) or the flight
    /// ends, with the GIL released; Python's signals are looked at every 0.2 simulated
    /// seconds, so Ctrl-C (`KeyboardInterrupt`) stops it within that. (`images` mode flies
    /// with `next_exposures` and `deliver`.)
    fn advance(&self, py: Python<'_>, until: Arg<f64>) -> PyResult<()> {
        let until = until.0;
        guard(py, || {
            if !until.is_finite() {
                return Err(input_error(
                    py,
                    format!("advance needs a finite time, got {until}"),
                ));
            }
            let mut flying = self.lock(py)?;
            let Flying { world, log } = &mut *flying;
            loop {
                let now = world.plant().state().time;
                if now >= until || world.done() {
                    return Ok(());
                }
                let next = until.min(now + SIGNAL_CHECK_S);
                py.detach(|| world.run_until(next, log)).py_err(py)?;
                py.check_signals()?;
            }
        })
    }

    /// The log so far, one row per control step, as numpy arrays (the arrays of the run
    /// folder's `log.npz`; per-robot arrays have shape (N, n, …)).
    fn log<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        guard(py, || {
            let flying = self.lock(py)?;
            log_arrays(py, &flying.log, flying.world.agents().len())
        })
    }

    /// The flight saved where it is: a new `Flight` with the same world (plant, random
    /// streams, wind, sensors, network, agents) and the log so far. Flown on, it gives the
    /// same log to the bit as this one does; the two are independent afterwards.
    fn copy(&self, py: Python<'_>) -> PyResult<Self> {
        guard(py, || {
            let flying = self.lock(py)?.clone();
            Ok(Self {
                flying: Mutex::new(flying),
                start: std::time::Instant::now(),
            })
        })
    }

    /// The flight's summary, as `fly` returns it (the flight need not be over).
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        guard(py, || {
            let flying = self.lock(py)?;
            summary(
                py,
                &flying.log,
                &flying.world,
                self.start.elapsed().as_secs_f64(),
            )
        })
    }
}

/// `rows` of `width` numbers each as a numpy array of shape (rows, width).
fn table<'py>(py: Python<'py>, width: usize, flat: Vec<f64>) -> PyResult<Bound<'py, PyAny>> {
    let rows = flat.len() / width;
    Ok(PyArray1::from_vec(py, flat)
        .reshape([rows, width])?
        .into_any())
}

/// Per-robot rows: shape (rows, robots, width), or (rows, robots) for width 1.
fn per_robot<'py>(
    py: Python<'py>,
    robots: usize,
    width: usize,
    flat: Vec<f64>,
) -> PyResult<Bound<'py, PyAny>> {
    let rows = flat.len() / (robots * width).max(1);
    let array = PyArray1::from_vec(py, flat);
    Ok(if width == 1 {
        array.reshape([rows, robots])?.into_any()
    } else {
        array.reshape([rows, robots, width])?.into_any()
    })
}

/// The log's arrays by their `log.npz` names.
/// The log's arrays by their `log.npz` names; per-robot arrays have `robots` columns even when
/// the log has no row (a flight stopped before its first control step).
fn log_arrays<'py>(
    py: Python<'py>,
    log: &FlightLog,
    robots: usize,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let n = log.time.len();
    let per3 = |rows: &[Vec<Vector3<f64>>]| {
        rows.iter()
            .flat_map(|r| r.iter().flat_map(|v| [v.x, v.y, v.z]))
            .collect::<Vec<_>>()
    };
    d.set_item("t", PyArray1::from_slice(py, &log.time))?;
    let phases: Vec<String> = log
        .phase
        .iter()
        .map(|p| p.map_or_else(String::new, |p| p.name().to_owned()))
        .collect();
    d.set_item("phase", phases)?;
    d.set_item(
        "payload_position",
        rows3(py, log.payload_position.iter().copied())?,
    )?;
    d.set_item(
        "payload_quaternion_wxyz",
        table(
            py,
            4,
            log.payload_attitude
                .iter()
                .flat_map(wxyz_from_quaternion)
                .collect(),
        )?,
    )?;
    d.set_item(
        "payload_velocity",
        rows3(py, log.payload_velocity.iter().copied())?,
    )?;
    d.set_item(
        "payload_angular_velocity",
        rows3(py, log.payload_angular_velocity.iter().copied())?,
    )?;
    d.set_item(
        "payload_position_des",
        rows3(py, log.payload_position_des.iter().copied())?,
    )?;
    d.set_item(
        "payload_velocity_des",
        rows3(py, log.payload_velocity_des.iter().copied())?,
    )?;
    d.set_item(
        "payload_quaternion_wxyz_des",
        table(
            py,
            4,
            log.payload_attitude_des
                .iter()
                .flat_map(wxyz_from_quaternion)
                .collect(),
        )?,
    )?;
    let est = |f: &dyn Fn(&cablelift_core::estimation::PayloadState) -> Vec<f64>, width: usize| {
        log.est_payload
            .iter()
            .flat_map(|e| e.as_ref().map_or_else(|| vec![f64::NAN; width], f))
            .collect::<Vec<f64>>()
    };
    d.set_item(
        "est_payload_position",
        table(py, 3, est(&|e| e.position.as_slice().to_vec(), 3))?,
    )?;
    d.set_item(
        "est_payload_quaternion_wxyz",
        table(
            py,
            4,
            est(&|e| wxyz_from_quaternion(&e.attitude).to_vec(), 4),
        )?,
    )?;
    d.set_item(
        "est_payload_velocity",
        table(py, 3, est(&|e| e.velocity.as_slice().to_vec(), 3))?,
    )?;
    d.set_item(
        "est_payload_angular_velocity",
        table(py, 3, est(&|e| e.angular_velocity.as_slice().to_vec(), 3))?,
    )?;
    d.set_item(
        "est_payload_nees",
        PyArray1::from_vec(
            py,
            log.payload_nees
                .iter()
                .map(|v| v.unwrap_or(f64::NAN))
                .collect(),
        ),
    )?;
    d.set_item(
        "est_payload_std",
        table(
            py,
            12,
            log.est_payload_std
                .iter()
                .flat_map(|s| s.unwrap_or([f64::NAN; 12]))
                .collect(),
        )?,
    )?;
    d.set_item(
        "cable_direction",
        per_robot(py, robots, 3, per3(&log.cable_direction))?,
    )?;
    d.set_item(
        "cable_rate",
        per_robot(py, robots, 3, per3(&log.cable_rate))?,
    )?;
    d.set_item(
        "est_cable_direction",
        per_robot(py, robots, 3, per3(&log.est_cable_direction))?,
    )?;
    d.set_item(
        "est_cable_rate",
        per_robot(py, robots, 3, per3(&log.est_cable_rate))?,
    )?;
    d.set_item(
        "est_cable_nees",
        per_robot(
            py,
            robots,
            1,
            log.cable_nees.iter().flatten().copied().collect(),
        )?,
    )?;
    d.set_item(
        "est_cable_std",
        per_robot(
            py,
            robots,
            2,
            log.est_cable_std
                .iter()
                .flatten()
                .flat_map(|&(a, b)| [a, b])
                .collect(),
        )?,
    )?;
    d.set_item(
        "robot_position",
        per_robot(py, robots, 3, per3(&log.robot_position))?,
    )?;
    d.set_item(
        "cable_tension",
        per_robot(
            py,
            robots,
            1,
            log.cable_tension.iter().flatten().copied().collect(),
        )?,
    )?;
    d.set_item(
        "rotor_speed",
        per_robot(
            py,
            robots,
            4,
            log.rotor_speed
                .iter()
                .flatten()
                .flatten()
                .copied()
                .collect(),
        )?,
    )?;
    let taut: Vec<bool> = log.cable_taut.iter().flatten().copied().collect();
    d.set_item(
        "cable_taut",
        PyArray1::from_vec(py, taut).reshape([n, robots])?,
    )?;
    Ok(d)
}

/// The most agent steps one `time_agent_step` call runs (about a minute at 7 µs a step).
const MAX_TIMED_STEPS: usize = 10_000_000;

/// Wall time of robot 1's whole on-board step in flight, 3 s into the scenario's trajectory
/// (`AgentReplay`: IMU reading, the others' messages, a detection exposed 32 ms before every
/// tenth step, estimation and control): seconds per step for each of `repeats` runs of `steps`
/// steps, GIL released, each run in windows of 250 steps from the flight's snapshot (a replay
/// stands for a flight that long). The same step as `cargo bench --bench estimation`'s
/// `agent_step`.
#[pyfunction]
#[pyo3(signature = (config, steps = Arg(2500), repeats = Arg(5)), text_signature = "(config, steps=2500, repeats=5)")]
pub fn time_agent_step(
    py: Python<'_>,
    config: Arg<Bound<'_, Config>>,
    steps: Arg<usize>,
    repeats: Arg<usize>,
) -> PyResult<Vec<f64>> {
    let (steps, repeats) = (steps.0, repeats.0);
    guard(py, || {
        if steps.saturating_mul(repeats) > MAX_TIMED_STEPS {
            return Err(input_error(
                py,
                format!(
                    "steps × repeats = {steps} × {repeats} is more than the {MAX_TIMED_STEPS} \
                     agent steps one call times"
                ),
            ));
        }
        let scenario = config.get().scenario.clone();
        let at = scenario.phases.rest + 10.0;
        let replay = AgentReplay::in_flight(&scenario, at).py_err(py)?;
        let times = py.detach(|| -> cablelift_core::Result<Vec<f64>> {
            let mut out = Vec::with_capacity(repeats);
            for _ in 0..repeats {
                let elapsed = replay.time(steps)?;
                out.push(elapsed.as_secs_f64() / steps.max(1) as f64);
            }
            Ok(out)
        });
        times.py_err(py)
    })
}

//! `cablelift.Agent`: one robot's on-board stack, built from a configuration and a robot index
//! and fed from Python with the robot's IMU readings, tag detections and the other robots'
//! messages; and the conversions of its inputs and messages to and from Python values.
//!
//! An input is a pair `(kind, value)`: `("imu", {stamp, vio_position, vio_velocity,
//! vio_attitude, gyro, rotor_speeds})` and `("detection", {stamp, pixel, range})` (the keyword arguments of
//! `on_imu` and `on_detection`), `("message", message)` (a message dict) and
//! `("control", time)`. A flight recorded with `Flight.record_inputs()` gives its robots'
//! inputs in this form, in their order.

use std::sync::{Mutex, MutexGuard};

use cablelift_core::agent::{
    Agent as CoreAgent, AgentOptions, Detection, ImuReading, Input, Message, SharedPoint,
};
use cablelift_core::math::wxyz_from_quaternion;
use nalgebra::{Matrix3, Vector3};
use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

use crate::args::{
    covariance, finite_entries, get_array1, get_array2, get_float, quaternion, vector_arg, ArrayArg,
};
use crate::config::Config;
use crate::convert::{matrix3, vector3, Arg};
use crate::errors::{guard, input_error, IntoPyResult};
use crate::filters::outcome;

/// A message as a dict: `robot` (its sender, from 0), `stamp` (the sender's clock, s),
/// `taut_since` (s or None), `sees_tag` (whether the sender saw its own tag in its last few
/// frames; True when absent), `landing` (whether the sender lands the payload early; False
/// when absent) and `attach` (None, or a dict of the attach point in I:
/// `position`, `velocity` and their covariances `position_covariance`, `velocity_covariance`,
/// and the cable EKF's share of them, `cable_position_covariance`,
/// `cable_velocity_covariance`).
pub fn message_dict<'py>(py: Python<'py>, m: &Message) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("robot", m.robot)?;
    d.set_item("stamp", m.stamp)?;
    d.set_item("taut_since", m.taut_since)?;
    d.set_item("sees_tag", m.sees_tag)?;
    d.set_item("landing", m.landing)?;
    match &m.attach {
        None => d.set_item("attach", py.None())?,
        Some(p) => {
            let a = PyDict::new(py);
            a.set_item("position", vector3(py, &p.position))?;
            a.set_item("position_covariance", matrix3(py, &p.position_covariance)?)?;
            a.set_item("velocity", vector3(py, &p.velocity))?;
            a.set_item("velocity_covariance", matrix3(py, &p.velocity_covariance)?)?;
            a.set_item(
                "cable_position_covariance",
                matrix3(py, &p.cable_position_covariance)?,
            )?;
            a.set_item(
                "cable_velocity_covariance",
                matrix3(py, &p.cable_velocity_covariance)?,
            )?;
            d.set_item("attach", a)?;
        }
    }
    Ok(d)
}

/// The message of a dict as [`message_dict`] writes it (every key checked).
fn message_from_dict(py: Python<'_>, d: &Bound<'_, PyDict>) -> PyResult<Message> {
    let robot: usize = d
        .get_item("robot")?
        .ok_or_else(|| input_error(py, "the message has no `robot`".into()))?
        .extract()
        .map_err(|_| input_error(py, "`robot` of the message must be an index ≥ 0".into()))?;
    let stamp = get_float(py, d, "message", "stamp")?;
    let taut_since = match d.get_item("taut_since")? {
        Some(v) if !v.is_none() => Some(get_float(py, d, "message", "taut_since")?),
        _ => None,
    };
    let attach = match d.get_item("attach")? {
        Some(a) if !a.is_none() => {
            let a = a.cast_into::<PyDict>().map_err(|_| {
                input_error(py, "`attach` of the message must be a dict or None".into())
            })?;
            let v3 = |key: &str| -> PyResult<Vector3<f64>> {
                let v = get_array1(py, &a, key, 3)?;
                if !v.iter().all(|x| x.is_finite()) {
                    return Err(input_error(py, format!("`{key}` has non-finite entries")));
                }
                Ok(Vector3::from_column_slice(&v))
            };
            let m3 = |key: &str| -> PyResult<Matrix3<f64>> {
                let v = get_array2(py, &a, key, 3, 3)?;
                if !v.iter().all(|x| x.is_finite()) {
                    return Err(input_error(py, format!("`{key}` has non-finite entries")));
                }
                covariance(py, key, Matrix3::from_row_slice(&v))
            };
            Some(SharedPoint {
                position: v3("position")?,
                position_covariance: m3("position_covariance")?,
                velocity: v3("velocity")?,
                velocity_covariance: m3("velocity_covariance")?,
                cable_position_covariance: m3("cable_position_covariance")?,
                cable_velocity_covariance: m3("cable_velocity_covariance")?,
            })
        }
        _ => None,
    };
    // Absent: the sender's point is taken as measured (a message written before the key).
    let sees_tag = match d.get_item("sees_tag")? {
        Some(v) if !v.is_none() => v.extract::<bool>().map_err(|_| {
            input_error(py, "`sees_tag` of the message must be True or False".into())
        })?,
        _ => true,
    };
    let landing = match d.get_item("landing")? {
        Some(v) if !v.is_none() => v.extract::<bool>().map_err(|_| {
            input_error(py, "`landing` of the message must be True or False".into())
        })?,
        _ => false,
    };
    Ok(Message {
        robot,
        stamp,
        taut_since,
        attach,
        sees_tag,
        landing,
    })
}

/// An input as the pair `(kind, value)` described in the module's documentation.
pub fn input_tuple<'py>(py: Python<'py>, input: &Input) -> PyResult<Bound<'py, PyTuple>> {
    let (kind, value): (&str, Bound<'py, PyAny>) = match input {
        Input::Imu(r) => {
            let d = PyDict::new(py);
            d.set_item("stamp", r.stamp)?;
            d.set_item("vio_position", vector3(py, &r.vio_position))?;
            d.set_item("vio_velocity", vector3(py, &r.vio_velocity))?;
            d.set_item(
                "vio_attitude",
                PyArray1::from_slice(py, &wxyz_from_quaternion(&r.vio_attitude)),
            )?;
            d.set_item("gyro", vector3(py, &r.gyro))?;
            d.set_item("rotor_speeds", PyArray1::from_slice(py, &r.rotor_speeds))?;
            ("imu", d.into_any())
        }
        Input::Detection(det) => {
            let d = PyDict::new(py);
            d.set_item("stamp", det.stamp)?;
            d.set_item("pixel", PyArray1::from_slice(py, &det.pixel))?;
            d.set_item("range", det.range)?;
            ("detection", d.into_any())
        }
        Input::Message(m) => ("message", message_dict(py, m)?.into_any()),
        Input::Control(t) => ("control", t.into_pyobject(py)?.into_any()),
    };
    PyTuple::new(py, [kind.into_pyobject(py)?.into_any(), value])
}

/// One robot's on-board stack (`cablelift_onboard::agent::Agent`), built from what the robot is
/// told: the configuration's `agent_config` for robot `robot` (from 0; its `[belief]` where it
/// differs from the world). It sees only what it is fed: `on_imu` with its IMU-rate VIO, gyro
/// and rotor-speed reading, `on_detection` with its camera's tag detections (stamped at their
/// exposure), `on_message` with the other robots' messages; `control(time)` runs one control
/// step and returns ``{"rotor_speeds": (4,), "message": dict}``. Fed a recorded flight's inputs
/// in their order (`cablelift.agent.replay`), it gives the flight's commands to the bit. An
/// agent belongs to one thread at a time.
#[pyclass(module = "cablelift._native", name = "Agent", frozen)]
pub struct Agent {
    agent: Mutex<CoreAgent>,
}

impl Agent {
    fn lock(&self, py: Python<'_>) -> PyResult<MutexGuard<'_, CoreAgent>> {
        crate::errors::lock(py, &self.agent, "Agent")
    }
}

#[pymethods]
impl Agent {
    #[new]
    fn new(py: Python<'_>, config: Arg<Bound<'_, Config>>, robot: Arg<i64>) -> PyResult<Self> {
        guard(py, || {
            let config = config.get();
            let k = config.robot_index(py, robot.0)?;
            let told = config.scenario.agent_config(k).py_err(py)?;
            let agent = CoreAgent::new(&told, AgentOptions::default()).py_err(py)?;
            Ok(Self {
                agent: Mutex::new(agent),
            })
        })
    }

    /// The robot's index, from 0.
    #[getter]
    fn robot(&self, py: Python<'_>) -> PyResult<usize> {
        guard(py, || Ok(self.lock(py)?.id()))
    }

    /// The mission's phase (`"rest"`, `"takeoff"`, …, `"done"`).
    #[getter]
    fn phase(&self, py: Python<'_>) -> PyResult<&'static str> {
        guard(py, || Ok(self.lock(py)?.phase().name()))
    }

    /// The control rate the agent was configured for, Hz.
    #[getter]
    fn control_rate(&self, py: Python<'_>) -> PyResult<f64> {
        guard(py, || Ok(self.lock(py)?.control_rate()))
    }

    /// One IMU-rate reading: `stamp` (the robot's clock, s), the VIO's `vio_position` (m) and
    /// `vio_velocity` (m/s) in the robot's VIO frame and its `vio_attitude` (unit quaternion
    /// [w, x, y, z], body to VIO frame), `gyro` (rad/s, body) and the measured `rotor_speeds`
    /// (rad/s, 4).
    #[pyo3(signature = (stamp, vio_position, vio_velocity, vio_attitude, gyro, rotor_speeds))]
    // One Python keyword argument per field of the reading.
    #[allow(clippy::too_many_arguments)]
    fn on_imu(
        &self,
        py: Python<'_>,
        stamp: Arg<f64>,
        vio_position: ArrayArg<'_>,
        vio_velocity: ArrayArg<'_>,
        vio_attitude: ArrayArg<'_>,
        gyro: ArrayArg<'_>,
        rotor_speeds: ArrayArg<'_>,
    ) -> PyResult<()> {
        guard(py, || {
            let arrays = [
                &vio_position,
                &vio_velocity,
                &vio_attitude,
                &gyro,
                &rotor_speeds,
            ];
            let reading = imu_reading(py, stamp.0, arrays)?;
            self.lock(py)?.on_imu(&reading).py_err(py)
        })
    }

    /// A tag detection: `stamp` (its exposure on the robot's clock, s), the tag centre's
    /// `pixel` (u, v) and its `range` from the camera (m, from its apparent size). Returns
    /// ``(outcome, nis)`` of the cable EKF's update, as `CableEkf.update` does.
    #[pyo3(signature = (stamp, pixel, range))]
    fn on_detection(
        &self,
        py: Python<'_>,
        stamp: Arg<f64>,
        pixel: ArrayArg<'_>,
        range: Arg<f64>,
    ) -> PyResult<(&'static str, Option<f64>)> {
        guard(py, || {
            let detection = detection(py, stamp.0, &pixel, range.0)?;
            Ok(outcome(self.lock(py)?.on_detection(&detection).py_err(py)?))
        })
    }

    /// Another robot's message, a dict as `control` returns it.
    fn on_message(&self, py: Python<'_>, message: Arg<Bound<'_, PyDict>>) -> PyResult<()> {
        guard(py, || {
            let m = message_from_dict(py, &message)?;
            self.lock(py)?.on_message(&m);
            Ok(())
        })
    }

    /// One control step at `time` (the robot's clock, s), on the agent's own estimates: its
    /// ``rotor_speeds`` (rad/s, (4,)) and its ``message`` for the others.
    fn control<'py>(&self, py: Python<'py>, time: Arg<f64>) -> PyResult<Bound<'py, PyDict>> {
        guard(py, || {
            let command = self.lock(py)?.control(time.0, None).py_err(py)?;
            let d = PyDict::new(py);
            d.set_item(
                "rotor_speeds",
                PyArray1::from_slice(py, &command.rotor_speeds),
            )?;
            d.set_item("message", message_dict(py, &command.message)?)?;
            Ok(d)
        })
    }

    /// Feeds `inputs`, an iterable of `(kind, value)` pairs as `Flight.recording` gives them,
    /// in their order and without a Python call per input, and returns the rotor speeds of
    /// every control step, ``(m, 4)`` rad/s. An input that cannot be read is an `InputError`
    /// naming its index, raised before it is fed (the ones before it were).
    fn replay<'py>(
        &self,
        py: Python<'py>,
        inputs: Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        guard(py, || {
            let mut agent = self.lock(py)?;
            let mut commands: Vec<f64> = Vec::new();
            for (i, item) in inputs.try_iter()?.enumerate() {
                let input = input_from_pair(py, &item?, i)?;
                if let Some(command) = agent.apply(&input).py_err(py)? {
                    commands.extend_from_slice(&command.rotor_speeds);
                }
            }
            let rows = commands.len() / 4;
            Ok(PyArray1::from_vec(py, commands)
                .reshape([rows, 4])?
                .into_any())
        })
    }
}

/// An IMU reading from its stamp and its arrays `[vio_position, vio_velocity, vio_attitude
/// (wxyz), gyro, rotor_speeds]`, each checked for shape and finiteness.
fn imu_reading(py: Python<'_>, stamp: f64, arrays: [&ArrayArg<'_>; 5]) -> PyResult<ImuReading> {
    let [position, velocity, attitude, gyro, rotors] = arrays;
    let q = finite_entries(py, "vio_attitude", attitude, &[4])?;
    let w = finite_entries(py, "rotor_speeds", rotors, &[4])?;
    Ok(ImuReading {
        stamp,
        vio_position: vector_arg(py, "vio_position", position)?,
        vio_velocity: vector_arg(py, "vio_velocity", velocity)?,
        vio_attitude: quaternion(py, "vio_attitude", &q)?,
        gyro: vector_arg(py, "gyro", gyro)?,
        rotor_speeds: [w[0], w[1], w[2], w[3]],
    })
}

fn detection(py: Python<'_>, stamp: f64, pixel: &ArrayArg<'_>, range: f64) -> PyResult<Detection> {
    let p = finite_entries(py, "pixel", pixel, &[2])?;
    Ok(Detection {
        stamp,
        pixel: [p[0], p[1]],
        range,
    })
}

/// Input `i` of a replay from its `(kind, value)` pair (see the module's documentation).
fn input_from_pair<'py>(py: Python<'py>, item: &Bound<'py, PyAny>, i: usize) -> PyResult<Input> {
    let refused = |why: String| input_error(py, format!("input {i}: {why}"));
    let (kind, value): (String, Bound<'py, PyAny>) = item
        .extract()
        .map_err(|_| refused("expected a (kind, value) pair".into()))?;
    let dict = || {
        value
            .cast::<PyDict>()
            .map_err(|_| refused(format!("the value of a {kind:?} input must be a dict")))
    };
    fn array_item<'py>(d: &Bound<'py, PyDict>, key: &str) -> Result<ArrayArg<'py>, String> {
        d.get_item(key)
            .ok()
            .flatten()
            .ok_or_else(|| format!("has no `{key}`"))?
            .extract()
            .map_err(|_| format!("`{key}` must be an array of numbers"))
    }
    let array = |d: &Bound<'py, PyDict>, key: &str| {
        array_item(d, key).map_err(|why| refused(format!("the {kind} input {why}")))
    };
    let with_index = |e: PyErr| refused(e.value(py).to_string());
    match kind.as_str() {
        "imu" => {
            let d = dict()?;
            let stamp = get_float(py, d, "imu input", "stamp").map_err(with_index)?;
            let keys = [
                "vio_position",
                "vio_velocity",
                "vio_attitude",
                "gyro",
                "rotor_speeds",
            ];
            let a = keys
                .iter()
                .map(|k| array(d, k))
                .collect::<PyResult<Vec<_>>>()?;
            imu_reading(py, stamp, [&a[0], &a[1], &a[2], &a[3], &a[4]])
                .map(Input::Imu)
                .map_err(with_index)
        }
        "detection" => {
            let d = dict()?;
            let stamp = get_float(py, d, "detection input", "stamp").map_err(with_index)?;
            let range = get_float(py, d, "detection input", "range").map_err(with_index)?;
            detection(py, stamp, &array(d, "pixel")?, range)
                .map(Input::Detection)
                .map_err(with_index)
        }
        "message" => message_from_dict(py, dict()?)
            .map(|m| Input::Message(Box::new(m)))
            .map_err(with_index),
        "control" => value
            .extract::<f64>()
            .ok()
            .filter(|t| t.is_finite())
            .map(Input::Control)
            .ok_or_else(|| refused("a control input's value is its time, a finite number".into())),
        other => Err(refused(format!(
            "of kind '{other}': expected 'imu', 'detection', 'message' or 'control'"
        ))),
    }
}

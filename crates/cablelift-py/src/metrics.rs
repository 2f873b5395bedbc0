//! The paper's Tables II–V (`cablelift_core::world::metrics`) on a log's arrays, as
//! `cablelift.metrics` calls them: the statistics of a saved `log.npz`, of any error array, and
//! the angles they are made of (roll–pitch–yaw, the cable angles of (33)) on arrays.

use cablelift_core::estimation::PayloadState;
use cablelift_core::world::{
    cable_angles as cable_angles_of, rpy, FlightLog, Metrics, Phase, Stats,
};
use nalgebra::{UnitQuaternion, Vector3};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::args::{map_rows, quaternion};
use crate::convert::{Arg, Floats};
use crate::errors::{guard, input_error};

fn stats_dict<'py>(py: Python<'py>, s: &Stats) -> PyResult<Bound<'py, PyDict>> {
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
        d.set_item(*name, stats_dict(py, st)?)?;
    }
    Ok(d)
}

/// Tables II–V in the layout of the run folder's `metrics.json`.
pub fn metrics_dict<'py>(py: Python<'py>, m: &Metrics) -> PyResult<Bound<'py, PyDict>> {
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
        e.set_item("angle", stats_dict(py, &c.angle)?)?;
        e.set_item("rate", stats_dict(py, &c.rate)?)?;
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

/// The array under `key` of the log: float64 of shape `(rows, *trailing)`, row-major.
fn column(
    py: Python<'_>,
    log: &Bound<'_, PyDict>,
    key: &str,
    rows: Option<usize>,
    trailing: &[usize],
) -> PyResult<(usize, Vec<f64>)> {
    let item = log
        .get_item(key)?
        .ok_or_else(|| input_error(py, format!("the log has no `{key}`")))?;
    let array: Floats<'_> = item
        .extract()
        .map_err(|_| input_error(py, format!("the log's `{key}` is not an array of numbers")))?;
    let view = array.as_array();
    let shape = view.shape();
    let fits = shape.len() == trailing.len() + 1
        && shape[1..] == *trailing
        && rows.is_none_or(|r| shape[0] == r);
    if !fits {
        let want: Vec<String> = std::iter::once(rows.map_or("rows".into(), |r| r.to_string()))
            .chain(trailing.iter().map(ToString::to_string))
            .collect();
        return Err(input_error(
            py,
            format!(
                "the log's `{key}` has shape {shape:?}, expected ({})",
                want.join(", ")
            ),
        ));
    }
    Ok((shape[0], view.iter().copied().collect()))
}

fn vectors(flat: &[f64]) -> Vec<Vector3<f64>> {
    flat.chunks_exact(3)
        .map(Vector3::from_column_slice)
        .collect()
}

fn quaternions(py: Python<'_>, key: &str, flat: &[f64]) -> PyResult<Vec<UnitQuaternion<f64>>> {
    flat.chunks_exact(4)
        .map(|q| quaternion(py, key, q))
        .collect()
}

/// The part of a flight log that Tables II–V read, from its `log.npz` arrays (every key and
/// shape checked; `phase` a list of the phases' names).
fn log_from_arrays(py: Python<'_>, log: &Bound<'_, PyDict>) -> PyResult<FlightLog> {
    let (rows, time) = column(py, log, "t", None, &[])?;
    let phase: Vec<String> = log
        .get_item("phase")?
        .ok_or_else(|| input_error(py, "the log has no `phase`".into()))?
        .extract()
        .map_err(|_| input_error(py, "the log's `phase` must be a list of phase names".into()))?;
    if phase.len() != rows {
        return Err(input_error(
            py,
            format!("the log's `phase` has {} rows, `t` {rows}", phase.len()),
        ));
    }
    let phase = phase
        .iter()
        .map(|name| match name.as_str() {
            "" => Ok(None),
            name => Phase::from_name(name).map(Some).ok_or_else(|| {
                input_error(
                    py,
                    format!("the log's `phase` has an unknown phase {name:?}"),
                )
            }),
        })
        .collect::<PyResult<Vec<_>>>()?;
    let r = Some(rows);
    let v3 = |key: &str| column(py, log, key, r, &[3]).map(|(_, v)| vectors(&v));
    let q4 = |key: &str| column(py, log, key, r, &[4]).and_then(|(_, v)| quaternions(py, key, &v));
    let robots = {
        let item = log
            .get_item("cable_direction")?
            .ok_or_else(|| input_error(py, "the log has no `cable_direction`".into()))?;
        let array: Floats<'_> = item.extract().map_err(|_| {
            input_error(
                py,
                "the log's `cable_direction` is not an array of numbers".into(),
            )
        })?;
        let shape = array.as_array().shape().to_vec();
        if shape.len() != 3 {
            return Err(input_error(
                py,
                format!(
                    "the log's `cable_direction` has shape {shape:?}, expected (rows, robots, 3)"
                ),
            ));
        }
        shape[1]
    };
    let per_robot3 = |key: &str| -> PyResult<Vec<Vec<Vector3<f64>>>> {
        let (_, v) = column(py, log, key, r, &[robots, 3])?;
        Ok(v.chunks_exact(3 * robots.max(1)).map(vectors).collect())
    };
    let (_, nees) = column(py, log, "est_cable_nees", r, &[robots])?;
    let est_position = v3("est_payload_position")?;
    let (_, est_q) = column(py, log, "est_payload_quaternion_wxyz", r, &[4])?;
    let est_velocity = v3("est_payload_velocity")?;
    let est_rate = v3("est_payload_angular_velocity")?;
    let (_, payload_nees) = column(py, log, "est_payload_nees", r, &[])?;
    // A row has an estimate where its position is finite (the log writes NaN where none).
    let mut est_payload = Vec::with_capacity(rows);
    let mut est_nees = Vec::with_capacity(rows);
    for i in 0..rows {
        if est_position[i].iter().all(|x| x.is_finite()) {
            est_payload.push(Some(PayloadState {
                position: est_position[i],
                attitude: quaternion(py, "est_payload_quaternion_wxyz", &est_q[4 * i..4 * i + 4])?,
                velocity: est_velocity[i],
                angular_velocity: est_rate[i],
            }));
            est_nees.push(Some(payload_nees[i]));
        } else {
            est_payload.push(None);
            est_nees.push(None);
        }
    }
    Ok(FlightLog {
        time,
        phase,
        payload_position: v3("payload_position")?,
        payload_attitude: q4("payload_quaternion_wxyz")?,
        payload_velocity: v3("payload_velocity")?,
        payload_angular_velocity: v3("payload_angular_velocity")?,
        payload_position_des: v3("payload_position_des")?,
        payload_attitude_des: q4("payload_quaternion_wxyz_des")?,
        est_payload,
        cable_direction: per_robot3("cable_direction")?,
        cable_rate: per_robot3("cable_rate")?,
        est_cable_direction: per_robot3("est_cable_direction")?,
        est_cable_rate: per_robot3("est_cable_rate")?,
        cable_nees: nees
            .chunks_exact(robots.max(1))
            .map(<[f64]>::to_vec)
            .collect(),
        payload_nees: est_nees,
        ..FlightLog::default()
    })
}

/// Tables II–V of a flight log given as the arrays of its `log.npz`, in `metrics.json`'s
/// layout: the statistics the flight's own summary has.
#[pyfunction]
pub fn flight_metrics<'py>(
    py: Python<'py>,
    log: Arg<Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    guard(py, || {
        metrics_dict(py, &log_from_arrays(py, &log)?.metrics())
    })
}

/// ``{mean, rmse, std, max}`` of the absolute values of `errors` (any shape); every one NaN
/// when there are none.
#[pyfunction]
pub fn error_stats<'py>(py: Python<'py>, errors: Floats<'py>) -> PyResult<Bound<'py, PyDict>> {
    guard(py, || {
        stats_dict(py, &Stats::of(errors.as_array().iter().copied()))
    })
}

/// Roll, pitch, yaw (rad; `R = Rz(yaw) Ry(pitch) Rx(roll)`) of unit quaternions `(…, 4)`
/// `[w, x, y, z]`, shape `(…, 3)`; NaN where a quaternion is not finite.
#[pyfunction]
pub fn euler_rpy<'py>(py: Python<'py>, q: Floats<'py>) -> PyResult<Bound<'py, PyAny>> {
    guard(py, || {
        map_rows(py, "quaternions", &q, |w: &[f64; 4]| {
            if w.iter().all(|x| x.is_finite()) {
                Ok(rpy(&quaternion(py, "q", w)?).into())
            } else {
                Ok([f64::NAN; 3])
            }
        })
    })
}

/// (33)'s angles φ_x = atan(−ξ₂/ξ₃), φ_y = −atan(−ξ₁/ξ₃) of cable directions `(…, 3)`, as
/// `(…, 2)`.
#[pyfunction]
pub fn cable_angles<'py>(py: Python<'py>, xi: Floats<'py>) -> PyResult<Bound<'py, PyAny>> {
    guard(py, || {
        map_rows(py, "cable directions", &xi, |v: &[f64; 3]| {
            let (x, y) = cable_angles_of(&Vector3::from(*v));
            Ok([x, y])
        })
    })
}

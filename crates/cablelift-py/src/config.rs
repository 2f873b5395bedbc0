//! `Config`: a validated scenario and the document it was read from.

use std::path::PathBuf;

use cablelift_core::model::{self, Scenario, ScenarioDocument};
use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};

use crate::convert::{
    dict_to_table, from_toml, matrix3, rows3, table_to_dict, to_toml, vector3, Arg,
};
use crate::errors::{guard, input_error, IntoPyResult};

/// The immutable parameters of one run, validated.
#[pyclass(module = "cablelift", name = "Config", frozen)]
pub struct Config {
    pub document: ScenarioDocument,
    pub scenario: Scenario,
}

impl Config {
    fn from_document(py: Python<'_>, document: ScenarioDocument) -> PyResult<Self> {
        let scenario = document.scenario().py_err(py)?;
        Ok(Self { document, scenario })
    }

    /// Robot `k` of the team, or an `InputError` saying which indices exist.
    pub(crate) fn robot_index(&self, py: Python<'_>, k: i64) -> PyResult<usize> {
        let n = self.scenario.team.len();
        usize::try_from(k).ok().filter(|&k| k < n).ok_or_else(|| {
            input_error(
                py,
                format!(
                    "robot index {k} out of range: the team has {n} robots, numbered 0 to {}",
                    n - 1
                ),
            )
        })
    }
}

#[pymethods]
impl Config {
    /// The paper's three-robot team flying the circle.
    #[staticmethod]
    fn default(py: Python<'_>) -> PyResult<Self> {
        guard(py, || {
            Self::from_document(py, ScenarioDocument::builtin("circle").py_err(py)?)
        })
    }

    /// A built-in scenario by name, or a scenario file by path.
    #[staticmethod]
    fn load(py: Python<'_>, path_or_name: Arg<PathBuf>) -> PyResult<Self> {
        guard(py, || {
            let text = path_or_name.to_string_lossy();
            Self::from_document(py, ScenarioDocument::load(&text).py_err(py)?)
        })
    }

    /// A scenario from TOML text; `origin` names it in error messages.
    #[staticmethod]
    #[pyo3(signature = (text, origin = Arg("<string>")), text_signature = "(text, origin='<string>')")]
    fn from_toml(py: Python<'_>, text: Arg<&str>, origin: Arg<&str>) -> PyResult<Self> {
        let (text, origin) = (text.0, origin.0);
        guard(py, || {
            Self::from_document(
                py,
                ScenarioDocument::from_toml_str(text, origin).py_err(py)?,
            )
        })
    }

    /// A scenario from a dict shaped like the TOML file (it may say `extends`).
    #[staticmethod]
    #[pyo3(signature = (data, origin = Arg("<dict>")), text_signature = "(data, origin='<dict>')")]
    fn from_dict(
        py: Python<'_>,
        data: Arg<Bound<'_, PyDict>>,
        origin: Arg<&str>,
    ) -> PyResult<Self> {
        let origin = origin.0;
        guard(py, || {
            let table = dict_to_table(&data, origin, "")?;
            Self::from_document(py, ScenarioDocument::from_table(table, origin).py_err(py)?)
        })
    }

    /// A copy with keys replaced: `{"team.robots[2].mass": 0.3, "trajectory.radius": 0.8}`.
    /// `[*]` sets every element: `{"team.robots[*].cable_length": 1.0}`.
    fn with_overrides(&self, py: Python<'_>, overrides: Arg<Bound<'_, PyDict>>) -> PyResult<Self> {
        guard(py, || {
            let mut document = self.document.clone();
            for (key, value) in overrides.iter() {
                let key = key.cast::<PyString>().map_err(|_| {
                    input_error(py, format!("override keys are key paths (str), got {key}"))
                })?;
                let key = key.to_str()?;
                let value = to_toml(&value, "overrides", key)?;
                document = document.with_override(key, value).py_err(py)?;
            }
            Self::from_document(py, document)
        })
    }

    /// A copy with `key=value` assignments as written on a command line (`--set`): the value
    /// is TOML (`0.3`, `[1, 2, 3]`, `true`) or a bare word (`lissajous`).
    fn with_assignments(&self, py: Python<'_>, assignments: Arg<Vec<String>>) -> PyResult<Self> {
        guard(py, || {
            let mut document = self.document.clone();
            for assignment in assignments.iter() {
                let Some((key, value)) = assignment.split_once('=') else {
                    return Err(input_error(py, format!("`{assignment}` is not an assignment: write key=value, e.g. payload.mass=0.3")));
                };
                document = document.with_override_str(key.trim(), value).py_err(py)?;
            }
            Self::from_document(py, document)
        })
    }

    /// The value at a key path, e.g. `config.get("team.robots[2].cable_length")`.
    fn get<'py>(&self, py: Python<'py>, key: Arg<&str>) -> PyResult<Bound<'py, PyAny>> {
        let key = key.0;
        guard(py, || {
            let value = self.document.get(key).py_err(py)?;
            from_toml(py, &value)
        })
    }

    /// The whole scenario as a dict (every key, `extends` resolved).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        guard(py, || table_to_dict(py, self.document.table()))
    }

    /// The whole scenario as TOML text, loadable again; with `comments`, each key keeps the
    /// comment of the file it comes from (units, sources).
    #[pyo3(signature = (*, comments = Arg(false)), text_signature = "($self, *, comments=False)")]
    fn to_toml(&self, py: Python<'_>, comments: Arg<bool>) -> PyResult<String> {
        guard(py, || {
            Ok(if comments.0 {
                self.document.to_toml_commented()
            } else {
                self.document.to_toml_string()
            })
        })
    }

    /// The scenario's name.
    #[getter]
    fn name(&self) -> &str {
        &self.scenario.name
    }

    /// One line saying what the scenario flies.
    #[getter]
    fn description(&self) -> &str {
        &self.scenario.description
    }

    /// Seed of the run's random generator.
    #[getter]
    fn seed(&self) -> u64 {
        self.scenario.seed
    }

    /// The key paths set on top of the scenario's files (`with_overrides`, `--set`), in order.
    #[getter]
    fn overrides(&self) -> Vec<String> {
        self.document.overrides()
    }

    /// Where the scenario was read from (file or built-in scenario).
    #[getter]
    fn origin(&self) -> &str {
        self.document.origin()
    }

    /// What validation accepted but a user should know, one sentence each (a plan that asks a
    /// robot for more than `safety.warn_thrust_fraction` of its thrust).
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.scenario.warnings.clone()
    }

    /// Number of robots n.
    #[getter]
    fn robots(&self) -> usize {
        self.scenario.team.len()
    }

    /// The flight's length as planned, s (rest, take-off climb, calibration, lift, transfer,
    /// trajectory, landing and settling; the take-off ends when the cables come taut, so it is
    /// an estimate).
    #[getter]
    fn planned_duration(&self) -> f64 {
        cablelift_core::agent::planned_duration(&self.scenario.phases, &self.scenario.trajectory)
    }

    /// The trajectory's length, s (the `fly` phase: faults' `start` counts from its start).
    #[getter]
    fn trajectory_duration(&self) -> f64 {
        cablelift_core::agent::trajectory_duration(&self.scenario.trajectory)
    }

    /// Simulated seconds after which a flight that has not ended is stopped (`time_limit`).
    #[getter]
    fn time_limit(&self) -> f64 {
        cablelift_core::world::time_limit(&self.scenario)
    }

    /// Physics step, s.
    #[getter]
    fn physics_step(&self) -> f64 {
        self.scenario.physics_step()
    }

    /// Payload mass m_L, kg.
    #[getter]
    fn payload_mass(&self) -> f64 {
        self.scenario.team.payload.mass
    }

    /// Payload inertia J_L, (3, 3), kg m².
    #[getter]
    fn payload_inertia<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        guard(py, || matrix3(py, &self.scenario.team.payload.inertia))
    }

    /// Attach points ρ_k in L, (n, 3), m.
    #[getter]
    fn attach_points<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let robots = &self.scenario.team.robots;
        guard(py, || rows3(py, robots.iter().map(|r| r.attach_point)))
    }

    /// Cable lengths l_k, (n,), m.
    #[getter]
    fn cable_lengths<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let robots = &self.scenario.team.robots;
        guard(py, || {
            Ok(PyArray1::from_iter(
                py,
                robots.iter().map(|r| r.cable_length),
            ))
        })
    }

    /// Each robot's rotor speed limits `[speed_min, speed_max]`, (n, 2), rad/s.
    #[getter]
    fn rotor_speed_limits<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let robots = &self.scenario.team.robots;
        guard(py, || {
            let flat: Vec<f64> = robots
                .iter()
                .flat_map(|r| [r.rotor.speed_min, r.rotor.speed_max])
                .collect();
            PyArray1::from_vec(py, flat).reshape([robots.len(), 2])
        })
    }

    /// Robot masses m_k, (n,), kg.
    #[getter]
    fn robot_masses<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let robots = &self.scenario.team.robots;
        guard(py, || {
            Ok(PyArray1::from_iter(py, robots.iter().map(|r| r.mass)))
        })
    }

    /// Rotation R_C^B of robot k's camera (camera to body), (3, 3).
    fn camera_rotation<'py>(
        &self,
        py: Python<'py>,
        k: Arg<i64>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        guard(py, || {
            let camera = &self.scenario.team.robots[self.robot_index(py, k.0)?].camera;
            matrix3(py, camera.rotation_body_camera.matrix())
        })
    }

    /// Position x_C^B of robot k's camera in its body frame, (3,), m.
    fn camera_position<'py>(
        &self,
        py: Python<'py>,
        k: Arg<i64>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        guard(py, || {
            let camera = &self.scenario.team.robots[self.robot_index(py, k.0)?].camera;
            Ok(vector3(py, &camera.position_body_camera))
        })
    }

    /// Robot k's tag camera, as the scenario gives it.
    fn camera(&self, py: Python<'_>, k: Arg<i64>) -> PyResult<crate::estimation::Camera> {
        guard(py, || {
            let k = self.robot_index(py, k.0)?;
            crate::estimation::camera_of(self, k)
                .ok_or_else(|| input_error(py, format!("no robot {k}")))
        })
    }

    fn __eq__(&self, py: Python<'_>, other: &Bound<'_, PyAny>) -> PyResult<bool> {
        guard(py, || {
            Ok(other
                .cast::<Config>()
                .is_ok_and(|o| o.get().document.table() == self.document.table()))
        })
    }

    /// Consistent with `==`: equal documents hash equal whatever the order of their keys.
    fn __hash__(&self, py: Python<'_>) -> PyResult<u64> {
        guard(py, || Ok(self.document.fingerprint()))
    }

    fn __repr__(&self) -> String {
        format!(
            "Config(name={:?}, robots={}, trajectory={:?}, origin={:?})",
            self.scenario.name,
            self.scenario.team.len(),
            self.scenario.trajectory.kind(),
            self.document.origin()
        )
    }

    fn __str__(&self, py: Python<'_>) -> PyResult<String> {
        self.to_toml(py, Arg(false))
    }
}

/// A built-in scenario or a scenario file (`extends` resolved, validated).
#[pyfunction]
pub fn load_config(py: Python<'_>, path_or_name: Arg<PathBuf>) -> PyResult<Config> {
    Config::load(py, path_or_name)
}

/// Names of the built-in scenarios.
#[pyfunction]
pub fn builtin_scenarios() -> Vec<&'static str> {
    model::builtin_names()
}

/// The TOML text of a built-in scenario, comments included.
#[pyfunction]
pub fn builtin_scenario_text(py: Python<'_>, name: Arg<&str>) -> PyResult<&'static str> {
    guard(py, || builtin_text_or_error(py, name.0))
}

fn builtin_text_or_error(py: Python<'_>, name: &str) -> PyResult<&'static str> {
    model::builtin_text(name).ok_or_else(|| {
        let known = model::builtin_names().join(", ");
        crate::errors::config_error(
            py,
            name,
            "",
            format!("no built-in scenario of that name; built-in scenarios: {known}"),
        )
    })
}

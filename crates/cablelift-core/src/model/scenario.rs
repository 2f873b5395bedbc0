//! A validated scenario: the immutable parameters of one run.

use nalgebra::{Matrix3, Vector3};

use super::value::check_finite;
use super::{
    Airframe, BeliefSpec, CameraSpec, Drag, Estimation, Gains, Inertia, Measurement, Network,
    Noise, Phases, PhysicsSpec, PoseMethodSpec, Rates, RobotSpec, Safety, ScenarioSpec,
    StateSource, Trajectory, WaypointsTrajectory, Wind, RANK_TOLERANCE,
};
use super::{Camera, Payload, Robot, Team};
use crate::agent::{AgentConfig, AssumedNoise, AssumedPayload};
use crate::error::{Error, Result};
use crate::estimation::cable::MAX_TUNING_RATE;
use crate::estimation::payload::PayloadBounds;
use crate::math::{eigenvalue_range6, rotation_from_matrix, symmetric_eigen3};

/// The most points of a `waypoints` trajectory: the minimum-snap spline through them is one
/// dense solve of 8 unknowns per segment, a tenth of a second at this size.
pub const MAX_WAYPOINTS: usize = 100;

/// The largest ground friction coefficient accepted: rubber on dry concrete is about 1.
const MAX_FRICTION: f64 = 2.0;

/// The longest flight plan, s, from the lift to the end of the landing: an hour, several
/// times what the batteries of such quadrotors hold (10–20 min), and a log of 900 000 control
/// steps. Longer plans are refused before anything is sampled or flown.
pub const MAX_FLIGHT_DURATION: f64 = 3600.0;

/// The immutable parameters of one run: team, sensing, control and flight plan, all checked.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    pub name: String,
    pub description: String,
    pub seed: u64,
    /// Whose on-board algorithm the robots fly ([`Scenario::agent_config`] applies it).
    pub algorithm: super::Algorithm,
    pub state: StateSource,
    pub measurement: Measurement,
    pub physics: PhysicsSpec,
    pub rates: Rates,
    pub team: Team,
    pub noise: Noise,
    pub network: Network,
    pub wind: Wind,
    /// The world's unmodelled errors: the drawn ones are already in `team`; the sensors and
    /// the plant read the rest (biases, time offsets, battery sag, thrust noise, vibration).
    pub imperfections: super::Imperfections,
    pub safety: Limits,
    pub gains: Gains,
    pub estimation: Estimation,
    pub trajectory: Trajectory,
    pub phases: Phases,
    /// What the robots believe of the world: `[belief]` where it says so, else the nominal
    /// team the scenario writes (the world's own, but for `[imperfections]`).
    pub belief: Belief,
    /// What goes wrong in the flight, checked, each start drawn for the seed.
    pub faults: Vec<super::faults::Fault>,
    /// What the checks accepted but a user should know (a plan close to the thrust limit).
    pub warnings: Vec<String>,
}

/// The scenario's `[belief]`, resolved against the world's parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct Belief {
    /// The sensor noise every robot's filters assume.
    pub noise: AssumedNoise,
    /// The payload every robot is told it carries.
    pub payload: AssumedPayload,
    /// The robots as the scenario writes them (airframe, cable, attach point): what each is
    /// told of itself and of the others, whatever `[imperfections]` made of the world's.
    pub robots: Vec<Robot>,
}

/// The scenario's `[safety]`, resolved.
#[derive(Debug, Clone, PartialEq)]
pub struct Limits {
    /// Largest share of a robot's maximum thrust the plan may ask for.
    pub max_thrust_fraction: f64,
    /// Share above which the plan is accepted with a warning.
    pub warn_thrust_fraction: f64,
    /// The flight stops when two robots' centres come closer than this, m.
    pub min_robot_distance: f64,
}

impl Scenario {
    /// Resolves the team of `spec` and refuses anything physically impossible, with the key
    /// that is wrong and why. `origin` names the file (or built-in scenario) in errors.
    pub fn from_spec(spec: &ScenarioSpec, origin: &str) -> Result<Self> {
        let value = toml::Value::try_from(spec).map_err(|e| Error::Config {
            origin: origin.to_owned(),
            key: String::new(),
            message: e.to_string(),
        })?;
        check_finite(&value, origin)?;
        let check = Checker { origin };
        check.rates(&spec.rates, &spec.team.airframe, &spec.team.robots)?;
        check.at_least("physics.gravity", spec.physics.gravity, 0.0)?;
        let contact_points: Vec<Vector3<f64>> = match &spec.payload.contact_points {
            Some(points) if points.is_empty() => {
                return Err(check.model(
                    "payload.contact_points",
                    "the payload needs at least one contact point to rest on the ground".into(),
                ))
            }
            Some(points) => points.iter().map(|p| Vector3::from(*p)).collect(),
            None => spec
                .team
                .robots
                .iter()
                .map(|r| Vector3::from(r.attach_point))
                .collect(),
        };
        let mass = check.positive("payload.mass", spec.payload.mass)?;
        let from_shape = match &spec.payload.shape {
            Some(shape) => Some(super::shape::mass_properties(shape, mass).ok_or_else(|| {
                check.model(
                    "payload.shape",
                    "the shape has no volume: its sizes must be positive, a plate needs three \
                     corners that enclose an area and a positive thickness"
                        .into(),
                )
            })?),
            None => None,
        };
        let inertia = match (&spec.payload.inertia, &from_shape) {
            (Some(inertia), _) => check.inertia("payload.inertia", inertia)?,
            (None, Some((_, j))) => check.inertia_matrix("payload.shape", *j)?,
            (None, None) => {
                return Err(check.model(
                    "payload.inertia",
                    "give the payload's inertia about its centre of mass, or its shape \
                     (payload.shape) to compute it from"
                        .into(),
                ))
            }
        };
        // The payload frame L has its origin at the centre of mass: every point written in the
        // geometric frame moves by it.
        let com = spec
            .payload
            .center_of_mass
            .map(Vector3::from)
            .or(from_shape.map(|(c, _)| c))
            .unwrap_or_else(Vector3::zeros);
        let payload = Payload {
            mass,
            inertia,
            drag: spec.payload.drag,
            contact_points: contact_points.into_iter().map(|c| c - com).collect(),
            tag_diameter: check.positive("payload.tag_diameter", spec.payload.tag_diameter)?,
        };
        check.at_least("payload.drag.linear", payload.drag.linear, 0.0)?;
        check.at_least("payload.drag.quadratic", payload.drag.quadratic, 0.0)?;
        if spec.team.robots.len() < 3 {
            return Err(check.model(
                "team.robots",
                format!(
                    "a payload needs at least three cables to be fully controlled (rank(P) = 6), \
                     got {} robot(s)",
                    spec.team.robots.len()
                ),
            ));
        }
        let mut robots = spec
            .team
            .robots
            .iter()
            .enumerate()
            .map(|(k, entry)| check.robot(k, entry, &spec.team.airframe))
            .collect::<Result<Vec<_>>>()?;
        for robot in &mut robots {
            robot.attach_point -= com;
        }
        let nominal = Team { payload, robots };
        check.attach_geometry(&nominal)?;
        check.noise(&spec.noise)?;
        let belief = check.belief(&spec.belief, &spec.noise, &nominal)?;
        check.imperfections(&spec.imperfections, nominal.robots.len())?;
        let team = super::imperfect::draw(&nominal, &spec.imperfections, spec.seed);
        if team != nominal {
            check.drawn(&team)?;
        }
        check.hover(&team, spec)?;
        check.cables(&spec.physics, &team, spec.rates.physics)?;
        if let Some(aero) = &spec.physics.aerodynamics {
            check.aerodynamics(aero, spec.physics.ground)?;
        }
        let mu = spec.physics.ground_friction;
        if !(mu.is_finite() && (0.0..=MAX_FRICTION).contains(&mu)) {
            return Err(check.model(
                "physics.ground_friction",
                format!("a friction coefficient lies in [0, {MAX_FRICTION}], got {mu}"),
            ));
        }
        if mu > 0.0 && team.payload.contact_points.len() > crate::sim::MAX_FRICTION_CONTACTS {
            return Err(check.model(
                "payload.contact_points",
                format!(
                    "ground friction takes at most {} contact points, got {}",
                    crate::sim::MAX_FRICTION_CONTACTS,
                    team.payload.contact_points.len()
                ),
            ));
        }
        check.at_least("network.latency", spec.network.latency, 0.0)?;
        check.at_least("network.jitter", spec.network.jitter, 0.0)?;
        if !(0.0..1.0).contains(&spec.network.loss) {
            return Err(check.model(
                "network.loss",
                format!(
                    "a loss probability must lie in [0, 1), got {}",
                    spec.network.loss
                ),
            ));
        }
        check.at_least("wind.gust_std", spec.wind.gust_std, 0.0)?;
        check.positive("wind.gust_time_constant", spec.wind.gust_time_constant)?;
        check.gains(&spec.gains)?;
        // The pose method works on the attach points the robots are told of.
        let rho: Vec<Vector3<f64>> = belief.robots.iter().map(|r| r.attach_point).collect();
        // As the robots will fly it: the paper's algorithm fixes the pose method, among others.
        check.estimation(
            &spec.algorithm.estimation(&spec.estimation),
            &spec.team.airframe.camera,
            &rho,
        )?;
        check.trajectory(&spec.trajectory)?;
        check.phases(&spec.phases, &team)?;
        check.duration(&spec.phases, &spec.trajectory, spec.rates.control)?;
        let safety = check.safety(&spec.safety, &team)?;
        let faults = super::faults::resolve(&spec.faults, team.len(), spec.seed)
            .map_err(|(key, why)| check.model(&key, why))?;
        let mut scenario = Self {
            name: spec.name.clone(),
            description: spec.description.clone(),
            seed: spec.seed,
            algorithm: spec.algorithm,
            state: spec.state,
            measurement: spec.measurement,
            physics: spec.physics.clone(),
            rates: spec.rates.clone(),
            team,
            noise: spec.noise.clone(),
            network: spec.network.clone(),
            wind: spec.wind.clone(),
            imperfections: spec.imperfections.clone(),
            gains: spec.gains.clone(),
            estimation: spec.estimation.clone(),
            trajectory: spec.trajectory.clone(),
            phases: spec.phases.clone(),
            safety,
            belief,
            faults,
            warnings: Vec::new(),
        };
        scenario.warnings = check.feasibility(&scenario)?;
        Ok(scenario)
    }

    /// What robot `id` (0-based) is told: its airframe, cable and attach point, the team's
    /// attach geometry, cable lengths and camera rates, the payload, gravity, rates, gains,
    /// filter tuning, the mission, and the noise of `[belief]` (checked by
    /// [`crate::agent::Agent::new`],
    /// through [`AgentConfig::check`]). `InvalidInput` when the team has no such robot.
    pub fn agent_config(&self, id: usize) -> Result<AgentConfig> {
        let told = &self.belief.robots;
        let robot = told.get(id).ok_or_else(|| {
            Error::InvalidInput(format!("no robot {id} in a team of {}", told.len()))
        })?;
        Ok(AgentConfig {
            id,
            robot: robot.clone(),
            attach_points: told.iter().map(|r| r.attach_point).collect(),
            cable_lengths: told.iter().map(|r| r.cable_length).collect(),
            camera_rates: told.iter().map(|r| r.camera.frame_rate).collect(),
            payload: self.belief.payload,
            gravity: self.physics.gravity,
            imu_rate: self.rates.imu,
            control_rate: self.rates.control,
            gains: self.gains.clone(),
            estimation: self.algorithm.estimation(&self.estimation),
            noise: self.belief.noise,
            state: self.state,
            // The plan tells the robots where the payload starts, resting on a floor or (in a
            // world without one) hanging in free space: only on a floor do they set down.
            phases: Phases {
                floor: self.physics.ground,
                ..self.phases.clone()
            },
            trajectory: self.trajectory.clone(),
        })
    }

    /// Physics step, s.
    #[must_use]
    pub fn physics_step(&self) -> f64 {
        1.0 / self.rates.physics
    }

    /// Number of physics steps per period of a loop at `rate` Hz, or `None` when `rate` does
    /// not divide the physics rate (every rate of a validated scenario does).
    #[must_use]
    pub fn steps_per_period(&self, rate: f64) -> Option<u32> {
        steps_per_period(self.rates.physics, rate)
    }
}

/// `physics / rate` when it is a positive integer (to 1e-9 relative), else `None`.
fn steps_per_period(physics: f64, rate: f64) -> Option<u32> {
    let ratio = physics / rate;
    let rounded = ratio.round();
    (rounded >= 1.0 && (ratio - rounded).abs() <= 1e-9 * ratio && rounded < f64::from(u32::MAX))
        .then_some(rounded as u32)
}

/// Checks of one scenario, each naming the key it checks.
struct Checker<'a> {
    origin: &'a str,
}

impl Checker<'_> {
    fn model(&self, key: &str, message: String) -> Error {
        Error::Model {
            origin: self.origin.to_owned(),
            key: key.to_owned(),
            message,
        }
    }

    fn positive(&self, key: &str, value: f64) -> Result<f64> {
        if value > 0.0 {
            Ok(value)
        } else {
            Err(self.model(key, format!("must be positive, got {value:?}")))
        }
    }

    /// Positive and at most `max` (`why` gives the unit and the reason for the bound).
    fn within(&self, key: &str, value: f64, max: f64, why: &str) -> Result<f64> {
        self.positive(key, value)?;
        if value > max {
            return Err(self.model(key, format!("must be at most {max:e} {why}, got {value:?}")));
        }
        Ok(value)
    }

    fn at_least(&self, key: &str, value: f64, min: f64) -> Result<f64> {
        if value >= min {
            Ok(value)
        } else {
            Err(self.model(key, format!("must be at least {min}, got {value:?}")))
        }
    }

    fn all_at_least(&self, key: &str, values: &[f64; 3], min: f64) -> Result<()> {
        for (i, &v) in values.iter().enumerate() {
            if v < min {
                return Err(self.model(
                    &format!("{key}[{i}]"),
                    format!("must be at least {min}, got {v:?}"),
                ));
            }
        }
        Ok(())
    }

    /// Symmetric positive definite, and a physical inertia: its principal moments obey the
    /// triangle inequality `J_i + J_j ≥ J_k` (a mass distribution exists).
    fn inertia(&self, key: &str, inertia: &Inertia) -> Result<Matrix3<f64>> {
        let m = match inertia {
            Inertia::Principal(d) => Matrix3::from_diagonal(&Vector3::from(*d)),
            Inertia::Matrix(rows) => Matrix3::from_fn(|i, j| rows[i][j]),
        };
        self.inertia_matrix(key, m)
    }

    fn inertia_matrix(&self, key: &str, m: Matrix3<f64>) -> Result<Matrix3<f64>> {
        let scale = m.abs().max();
        if (m - m.transpose()).abs().max() > 1e-12 * scale {
            return Err(self.model(key, format!("an inertia must be symmetric, got {m}")));
        }
        let eig = symmetric_eigen3(&m)
            .ok_or_else(|| {
                self.model(
                    key,
                    format!("the principal moments of this inertia cannot be computed: {m}"),
                )
            })?
            .eigenvalues;
        let (lo, hi) = (eig.min(), eig.max());
        if lo <= 0.0 || m.cholesky().is_none() {
            return Err(self.model(
                key,
                format!(
                    "an inertia must be positive definite, got principal moments \
                     {:.6e}, {:.6e}, {:.6e} kg m²",
                    eig[0], eig[1], eig[2]
                ),
            ));
        }
        let sum = eig.sum();
        if 2.0 * hi > sum * (1.0 + 1e-9) {
            return Err(self.model(
                key,
                format!(
                    "no mass distribution has these principal moments: the largest, {hi:.6e} \
                     kg m², exceeds the sum of the other two, {:.6e} kg m²",
                    sum - hi
                ),
            ));
        }
        Ok(m)
    }

    fn rate_divides(&self, key: &str, physics: f64, rate: f64) -> Result<()> {
        self.positive(key, rate)?;
        if steps_per_period(physics, rate).is_none() {
            return Err(self.model(
                key,
                format!(
                    "{rate} Hz does not divide the physics rate {physics} Hz: every loop must \
                     run every k-th physics step (physics/rate = {:.4})",
                    physics / rate
                ),
            ));
        }
        Ok(())
    }

    fn rates(&self, rates: &Rates, airframe: &Airframe, robots: &[RobotSpec]) -> Result<()> {
        self.positive("rates.physics", rates.physics)?;
        self.rate_divides("rates.control", rates.physics, rates.control)?;
        self.rate_divides("rates.imu", rates.physics, rates.imu)?;
        self.rate_divides(
            "team.airframe.camera.rate",
            rates.physics,
            airframe.camera.rate,
        )?;
        for (k, robot) in robots.iter().enumerate() {
            if let Some(camera) = &robot.camera {
                let key = format!("team.robots[{k}].camera.rate");
                self.rate_divides(&key, rates.physics, camera.rate)?;
            }
        }
        Ok(())
    }

    fn robot(&self, k: usize, entry: &RobotSpec, airframe: &Airframe) -> Result<Robot> {
        // A key names the robot's own entry when it overrides the airframe, else the airframe.
        let key = |field: &str, overridden: bool| {
            if overridden {
                format!("team.robots[{k}].{field}")
            } else {
                format!("team.airframe.{field}")
            }
        };
        let mass = self.positive(
            &key("mass", entry.mass.is_some()),
            entry.mass.unwrap_or(airframe.mass),
        )?;
        let inertia = self.inertia(
            &key("inertia", entry.inertia.is_some()),
            entry.inertia.as_ref().unwrap_or(&airframe.inertia),
        )?;
        let arm_length = self.positive(
            &key("arm_length", entry.arm_length.is_some()),
            entry.arm_length.unwrap_or(airframe.arm_length),
        )?;
        self.at_least("team.airframe.gear_height", airframe.gear_height, 0.0)?;
        let rotor = entry.rotor.unwrap_or(airframe.rotor);
        let rotor_key = key("rotor", entry.rotor.is_some());
        self.positive(
            &format!("{rotor_key}.thrust_coefficient"),
            rotor.thrust_coefficient,
        )?;
        self.positive(
            &format!("{rotor_key}.moment_coefficient"),
            rotor.moment_coefficient,
        )?;
        self.at_least(&format!("{rotor_key}.speed_min"), rotor.speed_min, 0.0)?;
        if rotor.speed_max <= rotor.speed_min {
            return Err(self.model(
                &format!("{rotor_key}.speed_max"),
                format!(
                    "must exceed speed_min = {} rad/s, got {} rad/s",
                    rotor.speed_min, rotor.speed_max
                ),
            ));
        }
        self.positive(&format!("{rotor_key}.time_constant"), rotor.time_constant)?;
        let drag = entry.drag.unwrap_or(airframe.drag);
        let drag_key = key("drag", entry.drag.is_some());
        self.at_least(&format!("{drag_key}.linear"), drag.linear, 0.0)?;
        self.at_least(&format!("{drag_key}.quadratic"), drag.quadratic, 0.0)?;
        let camera = self.camera(
            &key("camera", entry.camera.is_some()),
            entry.camera.as_ref().unwrap_or(&airframe.camera),
        )?;
        let cable_length = self.positive(
            &format!("team.robots[{k}].cable_length"),
            entry.cable_length,
        )?;
        Ok(Robot {
            mass,
            inertia,
            arm_length,
            gear_height: airframe.gear_height,
            rotor,
            drag,
            camera,
            cable_length,
            attach_point: Vector3::from(entry.attach_point),
        })
    }

    fn camera(&self, key: &str, spec: &CameraSpec) -> Result<Camera> {
        for (name, v) in [("fx", spec.fx), ("fy", spec.fy)] {
            self.positive(&format!("{key}.{name}"), v)?;
        }
        for (name, v) in [("width", spec.width), ("height", spec.height)] {
            if v == 0 {
                return Err(self.model(&format!("{key}.{name}"), "must be positive".into()));
            }
        }
        self.at_least(&format!("{key}.latency"), spec.latency, 0.0)?;
        if !(spec.max_view_angle > 0.0 && spec.max_view_angle <= std::f64::consts::FRAC_PI_2) {
            return Err(self.model(
                &format!("{key}.max_view_angle"),
                format!("must lie in (0, π/2] rad, got {}", spec.max_view_angle),
            ));
        }
        self.at_least(&format!("{key}.defocus"), spec.defocus, 0.0)?;
        self.at_least(&format!("{key}.exposure"), spec.exposure, 0.0)?;
        if spec.exposure >= 1.0 / spec.rate {
            return Err(self.model(
                &format!("{key}.exposure"),
                format!(
                    "{} s does not fit in one frame at {} Hz ({} s)",
                    spec.exposure,
                    spec.rate,
                    1.0 / spec.rate
                ),
            ));
        }
        let rows = spec.rotation_body_camera;
        let rotation = rotation_from_matrix(&Matrix3::from_fn(|i, j| rows[i][j]))
            .map_err(|e| self.model(&format!("{key}.R_body_camera"), e.to_string()))?;
        Ok(Camera {
            lens: spec.lens,
            width: spec.width,
            height: spec.height,
            fx: spec.fx,
            fy: spec.fy,
            cx: spec.cx,
            cy: spec.cy,
            distortion: spec.distortion,
            rotation_body_camera: rotation,
            position_body_camera: Vector3::from(spec.position_body_camera),
            frame_rate: spec.rate,
            latency: spec.latency,
            max_view_angle: spec.max_view_angle,
            exposure: spec.exposure,
            defocus: spec.defocus,
        })
    }

    /// rank(P) = 6 (EQUATIONS §2): the cables can apply any wrench to the payload.
    fn attach_geometry(&self, team: &Team) -> Result<()> {
        let range = eigenvalue_range6(&team.allocation_gram());
        if range.is_none_or(|(lo, hi)| lo <= RANK_TOLERANCE * hi) {
            let (lo, hi) = range.unwrap_or((f64::NAN, f64::NAN));
            return Err(self.model(
                "team.robots[*].attach_point",
                format!(
                    "the attach points leave rank(P) < 6 (they are collinear or coincide): the \
                     cables cannot apply every force and moment to the payload (smallest/largest \
                     eigenvalue of P Pᵀ = {:.3e})",
                    lo / hi
                ),
            ));
        }
        Ok(())
    }

    fn hover(&self, team: &Team, spec: &ScenarioSpec) -> Result<()> {
        let thrust: f64 = team.robots.iter().map(Robot::max_thrust).sum();
        let weight = team.total_mass() * spec.physics.gravity;
        if thrust <= weight {
            let robots_mass: f64 = team.robots.iter().map(|r| r.mass).sum();
            return Err(self.model(
                "team",
                format!(
                    "the robots' total maximum thrust, {thrust:.3} N, cannot hover the team's \
                     weight, {weight:.3} N (payload {:.3} kg + robots {robots_mass:.3} kg)",
                    team.payload.mass
                ),
            ));
        }
        Ok(())
    }

    fn noise(&self, noise: &Noise) -> Result<()> {
        for (name, v) in [
            ("vio_drift_per_distance", noise.vio_drift_per_distance),
            ("vio_yaw_drift", noise.vio_yaw_drift),
            ("vio_position", noise.vio_position),
            ("vio_velocity", noise.vio_velocity),
            ("gyro", noise.gyro),
            ("rotor_speed", noise.rotor_speed),
            ("pixel", noise.pixel),
            ("image", noise.image),
            ("camera_jitter", noise.camera_jitter),
            ("clock_offset", noise.clock_offset),
        ] {
            self.at_least(&format!("noise.{name}"), v, 0.0)?;
        }
        self.positive("noise.vio_drift_scale", noise.vio_drift_scale)?;
        Ok(())
    }

    /// The cable model's keys: stiffness and damping only for elastic cables, where the
    /// stiffness is positive, the damping not negative, and the physics step resolves the
    /// cables' fastest mode (see `dynamics::elastic`).
    fn cables(&self, physics: &super::PhysicsSpec, team: &Team, rate: f64) -> Result<()> {
        use crate::dynamics::elastic::{ElasticCables, MAX_STEP_RATIO};
        match physics.cables {
            super::CableModel::Inextensible => {
                for (key, given) in [
                    ("physics.cable_stiffness", physics.cable_stiffness),
                    ("physics.cable_damping", physics.cable_damping),
                ] {
                    if given.is_some() {
                        return Err(self.model(
                            key,
                            "is for elastic cables: set physics.cables = \"elastic\" or drop it"
                                .into(),
                        ));
                    }
                }
                Ok(())
            }
            super::CableModel::Elastic => {
                let stiffness = physics.cable_stiffness.ok_or_else(|| {
                    self.model(
                        "physics.cable_stiffness",
                        "elastic cables need their axial stiffness E·A, N".into(),
                    )
                })?;
                self.positive("physics.cable_stiffness", stiffness)?;
                let damping = physics.cable_damping.unwrap_or(0.0);
                self.at_least("physics.cable_damping", damping, 0.0)?;
                let cables = ElasticCables::new(team, stiffness, damping);
                let omega = cables.fastest_mode(team);
                let needed = omega / MAX_STEP_RATIO;
                if needed > rate {
                    return Err(self.model(
                        "physics.cable_stiffness",
                        format!(
                            "E·A = {stiffness} N makes the cables' fastest mode {omega:.0} \
                             rad/s, which an explicit step resolves only at rates.physics ≥ \
                             {needed:.0} Hz (ω dt ≤ {MAX_STEP_RATIO}); got {rate} Hz"
                        ),
                    ));
                }
                let needed = damping * ElasticCables::mobility(team) / MAX_STEP_RATIO;
                if needed > rate {
                    return Err(self.model(
                        "physics.cable_damping",
                        format!(
                            "{damping} N s/m damps the cables' stretch faster than a step of \
                             1/{rate} s resolves: needs rates.physics ≥ {needed:.0} Hz"
                        ),
                    ));
                }
                Ok(())
            }
        }
    }

    /// `[physics.aerodynamics]`: positive radius, spread and drag coefficients, and a ground
    /// for the ground effect.
    fn aerodynamics(&self, aero: &super::AerodynamicsSpec, ground: bool) -> Result<()> {
        if aero.ground_effect && !ground {
            return Err(self.model(
                "physics.aerodynamics.ground_effect",
                "there is no ground (physics.ground = false) for the rotors to feel".into(),
            ));
        }
        for (name, v) in [
            ("rotor_radius", aero.rotor_radius),
            ("spread", aero.spread),
            ("payload_drag_coefficient", aero.payload_drag_coefficient),
            ("robot_drag_coefficient", aero.robot_drag_coefficient),
        ] {
            self.positive(&format!("physics.aerodynamics.{name}"), v)?;
        }
        // A plate that turns the whole jet back on itself has C_d = 4 at most.
        for (name, v) in [
            ("payload_drag_coefficient", aero.payload_drag_coefficient),
            ("robot_drag_coefficient", aero.robot_drag_coefficient),
        ] {
            if v > 4.0 {
                return Err(self.model(
                    &format!("physics.aerodynamics.{name}"),
                    format!(
                        "a surface can take at most twice the jet's momentum (C_d ≤ 4), got {v}"
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Every 1σ of `[imperfections]` finite and not negative, the relative ones at most
    /// [`super::imperfect::MAX_RELATIVE`], a list of one per robot as long as the team.
    fn imperfections(&self, imperfections: &super::Imperfections, robots: usize) -> Result<()> {
        for (name, values) in imperfections.entries() {
            let base = format!("imperfections.{name}");
            // Only a per-robot key can hold a list (any other is one number).
            if values.len() != 1 && values.len() != robots {
                return Err(self.model(
                    &base,
                    format!(
                        "a list gives one 1σ per robot: the team has {robots}, the list {}",
                        values.len()
                    ),
                ));
            }
            for (k, &v) in values.iter().enumerate() {
                let key = if values.len() == 1 {
                    base.clone()
                } else {
                    format!("{base}[{k}]")
                };
                self.imperfection(name, &key, v)?;
            }
        }
        Ok(())
    }

    /// One 1σ of `[imperfections]`, written at `key`.
    fn imperfection(&self, name: &str, key: &str, v: f64) -> Result<()> {
        self.at_least(key, v, 0.0)?;
        if name == "thrust_noise_time_constant" {
            self.positive(key, v)?;
        }
        let relative = matches!(
            name,
            "thrust_coefficient"
                | "moment_coefficient"
                | "motor_time_constant"
                | "payload_mass"
                | "thrust_noise"
        );
        if relative && v > super::imperfect::MAX_RELATIVE {
            return Err(self.model(
                key,
                format!(
                    "a relative 1σ above {} would draw coefficients near zero or negative, \
                     got {v}",
                    super::imperfect::MAX_RELATIVE
                ),
            ));
        }
        Ok(())
    }

    /// The world's team as drawn still flies: every robot passes its own checks and the attach
    /// points still give rank(P) = 6.
    fn drawn(&self, team: &Team) -> Result<()> {
        for (k, robot) in team.robots.iter().enumerate() {
            robot.check().map_err(|e| {
                self.model(
                    "imperfections",
                    format!("this seed draws robot {k} of the world beyond physics: {e}"),
                )
            })?;
        }
        if !(team.payload.mass.is_finite() && team.payload.mass > 0.0) {
            return Err(self.model(
                "imperfections.payload_mass",
                format!(
                    "this seed draws the world's payload mass beyond physics: {} kg",
                    team.payload.mass
                ),
            ));
        }
        self.attach_geometry(team)
    }

    fn belief(&self, belief: &BeliefSpec, world: &Noise, nominal: &Team) -> Result<Belief> {
        let payload = &nominal.payload;
        let b = &belief.noise;
        let noise = AssumedNoise {
            pixel: b.pixel.unwrap_or(world.pixel),
            vio_position: b.vio_position.unwrap_or(world.vio_position),
            vio_velocity: b.vio_velocity.unwrap_or(world.vio_velocity),
            vio_drift_per_distance: b
                .vio_drift_per_distance
                .unwrap_or(world.vio_drift_per_distance),
            vio_drift_scale: b.vio_drift_scale.unwrap_or(world.vio_drift_scale),
            vio_yaw_drift: b.vio_yaw_drift.unwrap_or(world.vio_yaw_drift),
        };
        for (name, v) in noise.entries() {
            let key = format!("belief.noise.{name}");
            if name == "vio_drift_scale" {
                self.positive(&key, v)?;
            } else {
                self.at_least(&key, v, 0.0)?;
            }
        }
        let told = &belief.payload;
        let mass = match told.mass {
            Some(m) => self.positive("belief.payload.mass", m)?,
            None => payload.mass,
        };
        let inertia = match &told.inertia {
            Some(i) => self.inertia("belief.payload.inertia", i)?,
            None => payload.inertia,
        };
        let drag = |key: &str, d: Drag| -> Result<Drag> {
            self.at_least(&format!("{key}.linear"), d.linear, 0.0)?;
            self.at_least(&format!("{key}.quadratic"), d.quadratic, 0.0)?;
            Ok(d)
        };
        let payload_drag = match told.drag {
            Some(d) => drag("belief.payload.drag", d)?,
            None => payload.drag,
        };
        let mut robots = nominal.robots.clone();
        if let Some(d) = belief.airframe.drag {
            let d = drag("belief.airframe.drag", d)?;
            for robot in &mut robots {
                robot.drag = d;
            }
        }
        Ok(Belief {
            noise,
            payload: AssumedPayload {
                mass,
                inertia,
                drag: payload_drag,
            },
            robots,
        })
    }

    fn estimation(
        &self,
        estimation: &Estimation,
        camera: &CameraSpec,
        rho: &[Vector3<f64>],
    ) -> Result<()> {
        if estimation.pose == PoseMethodSpec::Svd {
            // (19) defines L by the attach points: all in one plane parallel to x_L–y_L,
            // ρ_1 − ρ_3 along +y_L, 1, 2, 3 clockwise seen from above.
            let scale = rho.iter().map(|r| r.norm()).fold(0.0, f64::max).max(1e-9);
            let planar = rho.iter().all(|r| (r.z - rho[0].z).abs() <= 1e-6 * scale);
            let d = rho[0] - rho[2];
            let along_y = d.y > 0.0 && d.x.hypot(d.z) <= 1e-6 * d.norm();
            let clockwise = (rho[2] - rho[0]).cross(&(rho[1] - rho[0])).z > 0.0;
            if !(planar && along_y && clockwise) {
                return Err(self.model(
                    "estimation.pose",
                    "\"svd\" is (18)–(20) as in the paper, which needs the attach points in one \
                     plane parallel to x_L–y_L, ρ_1 − ρ_3 along +y_L and points 1, 2, 3 \
                     clockwise seen from above; this payload's are not: use \"kabsch\""
                        .into(),
                ));
            }
        }
        let c = &estimation.cable;
        if let Some(q) = c.process_noise.fixed() {
            self.within(
                "estimation.cable.process_noise",
                q,
                MAX_TUNING_RATE,
                "1/s² per √Hz: a tenth of the fastest cable rate the filter holds, a margin \
                 below the bound at which it is taken to have diverged",
            )?;
        }
        self.within(
            "estimation.cable.initial_direction",
            c.initial_direction,
            std::f64::consts::PI,
            "rad: beyond π nothing is known of a direction",
        )?;
        self.within(
            "estimation.cable.initial_rate",
            c.initial_rate,
            MAX_TUNING_RATE,
            "1/s, a tenth of the fastest cable rate the filter holds",
        )?;
        self.positive("estimation.cable.position_floor", c.position_floor)?;
        self.positive("estimation.cable.range_gate", c.range_gate)?;
        if !(c.gate > 0.0 && c.gate < 1.0) {
            return Err(self.model(
                "estimation.cable.gate",
                format!("a gate probability must lie in (0, 1), got {}", c.gate),
            ));
        }
        if c.history <= camera.latency + 1.0 / camera.rate {
            return Err(self.model(
                "estimation.cable.history",
                format!(
                    "the state history ({} s) must outlast the camera's latency and one frame \
                     ({} s), or latent detections cannot be applied where they belong",
                    c.history,
                    camera.latency + 1.0 / camera.rate
                ),
            ));
        }
        let p = &estimation.payload;
        if !(p.gate > 0.0 && p.gate < 1.0) {
            return Err(self.model(
                "estimation.payload.gate",
                format!("a gate probability must lie in (0, 1), got {}", p.gate),
            ));
        }
        self.within(
            "estimation.payload.process_acceleration",
            p.process_acceleration,
            PayloadBounds::SPEED,
            "m/s² per √Hz, the payload filter's largest speed",
        )?;
        self.within(
            "estimation.payload.process_angular_acceleration",
            p.process_angular_acceleration,
            PayloadBounds::ANGULAR_SPEED,
            "rad/s² per √Hz, the payload filter's largest angular speed",
        )?;
        if let Some(c) = p.correlation.fixed() {
            self.at_least("estimation.payload.correlation", c, 1.0)?;
        }
        if let Some(c) = p.velocity_correlation.fixed() {
            self.at_least("estimation.payload.velocity_correlation", c, 1.0)?;
        }
        self.positive("estimation.payload.message_timeout", p.message_timeout)?;
        Ok(())
    }

    fn gains(&self, gains: &Gains) -> Result<()> {
        let p = &gains.payload;
        self.all_at_least("gains.payload.kp", &p.kp, 0.0)?;
        self.all_at_least("gains.payload.kd", &p.kd, 0.0)?;
        self.all_at_least("gains.payload.ki", &p.ki, 0.0)?;
        self.at_least("gains.payload.integral_limit", p.integral_limit, 0.0)?;
        self.all_at_least("gains.payload.kr", &p.kr, 0.0)?;
        self.all_at_least("gains.payload.komega", &p.komega, 0.0)?;
        self.all_at_least("gains.robot.kr", &gains.robot.kr, 0.0)?;
        self.all_at_least("gains.robot.komega", &gains.robot.komega, 0.0)?;
        self.all_at_least("gains.cable.kxi", &gains.cable.kxi, 0.0)?;
        self.all_at_least("gains.cable.komega", &gains.cable.komega, 0.0)?;
        if let Some(angle) = gains.allocation.max_cable_angle {
            if !(angle > 0.0 && angle < std::f64::consts::FRAC_PI_2) {
                return Err(self.model(
                    "gains.allocation.max_cable_angle",
                    format!("must lie in (0, π/2) rad, got {angle}"),
                ));
            }
        }
        Ok(())
    }

    fn trajectory(&self, trajectory: &Trajectory) -> Result<()> {
        let [roll, pitch, _] = trajectory.attitude();
        for (i, angle) in [roll, pitch].into_iter().enumerate() {
            if angle.abs() > std::f64::consts::FRAC_PI_4 {
                return Err(self.model(
                    &format!("trajectory.attitude[{i}]"),
                    format!(
                        "a payload tilted by {angle} rad (more than π/4) would hang from its \
                         cables at angles the team cannot hold"
                    ),
                ));
            }
        }
        match trajectory {
            Trajectory::Hover(t) => {
                self.at_least("trajectory.position[2]", t.position[2], 0.0)?;
                self.positive("trajectory.duration", t.duration)?;
            }
            Trajectory::Circle(t) => {
                self.positive("trajectory.radius", t.radius)?;
                self.positive("trajectory.period", t.period)?;
                self.positive("trajectory.height", t.height)?;
                self.positive("trajectory.periods", t.periods)?;
            }
            Trajectory::Lissajous(t) => {
                self.at_least("trajectory.ax", t.ax, 0.0)?;
                self.at_least("trajectory.ay", t.ay, 0.0)?;
                self.positive("trajectory.period", t.period)?;
                self.positive("trajectory.height", t.height)?;
                self.positive("trajectory.periods", t.periods)?;
            }
            Trajectory::Waypoints(t) => self.waypoints(t)?,
        }
        Ok(())
    }

    fn waypoints(&self, t: &WaypointsTrajectory) -> Result<()> {
        if t.points.len() < 2 {
            return Err(self.model(
                "trajectory.points",
                format!("a path needs at least two points, got {}", t.points.len()),
            ));
        }
        // The spline is one dense solve of 8 unknowns per segment (cubic in their number).
        if t.points.len() > MAX_WAYPOINTS {
            return Err(self.model(
                "trajectory.points",
                format!(
                    "a path takes at most {MAX_WAYPOINTS} points, got {}: thin the route or split \
                     it into several flights",
                    t.points.len()
                ),
            ));
        }
        for (i, p) in t.points.iter().enumerate() {
            self.positive(&format!("trajectory.points[{i}][2]"), p[2])?;
        }
        match (&t.durations, t.speed) {
            (Some(_), Some(_)) => {
                return Err(self.model(
                    "trajectory.speed",
                    "give the segments' durations or a speed, not both".into(),
                ))
            }
            (None, None) => {
                return Err(self.model(
                    "trajectory.durations",
                    "give each segment's duration (s) or an average speed (trajectory.speed, \
                     m/s)"
                        .into(),
                ))
            }
            (Some(d), None) => {
                if d.len() + 1 != t.points.len() {
                    return Err(self.model(
                        "trajectory.durations",
                        format!(
                            "{} points make {} segments, got {} durations",
                            t.points.len(),
                            t.points.len() - 1,
                            d.len()
                        ),
                    ));
                }
                for (i, &v) in d.iter().enumerate() {
                    self.positive(&format!("trajectory.durations[{i}]"), v)?;
                }
            }
            (None, Some(v)) => {
                self.positive("trajectory.speed", v)?;
                if t.points.windows(2).any(|w| w[0] == w[1]) {
                    return Err(self.model(
                        "trajectory.points",
                        "two consecutive points coincide: their segment has no length to fly \
                         at a speed (give durations instead)"
                            .into(),
                    ));
                }
            }
        }
        let points: Vec<Vector3<f64>> = t.points.iter().map(|p| Vector3::from(*p)).collect();
        let times = t.times().unwrap_or_default();
        if crate::control::MinSnapPath::through(&points, &vec![0.0; points.len()], &times).is_none()
        {
            return Err(self.model(
                "trajectory.points",
                "no minimum-snap path through these points and times".into(),
            ));
        }
        Ok(())
    }

    fn safety(&self, safety: &Safety, team: &Team) -> Result<Limits> {
        let max = self.positive("safety.max_thrust_fraction", safety.max_thrust_fraction)?;
        if max > 1.0 {
            return Err(self.model(
                "safety.max_thrust_fraction",
                format!("a share of the maximum thrust is at most 1, got {max}"),
            ));
        }
        // A warning level above the limit is the limit: nothing between them to warn of.
        let warn = self
            .positive("safety.warn_thrust_fraction", safety.warn_thrust_fraction)?
            .min(max);
        let arm = team.robots.iter().map(|r| r.arm_length).fold(0.0, f64::max);
        let distance = match safety.min_robot_distance {
            Some(d) => self.at_least("safety.min_robot_distance", d, 0.0)?,
            None => 2.0 * arm,
        };
        Ok(Limits {
            max_thrust_fraction: max,
            warn_thrust_fraction: warn,
            min_robot_distance: distance,
        })
    }

    /// The plan's thrust demand against each robot's rotors (see
    /// [`crate::model::feasibility`]): refused above `max_thrust_fraction`, a warning above
    /// `warn_thrust_fraction`.
    fn feasibility(&self, scenario: &Scenario) -> Result<Vec<String>> {
        let limits = &scenario.safety;
        let mut warnings = Vec::new();
        self.start(scenario)?;
        let report = crate::model::feasibility::examine(scenario)?;
        if let Some(c) = report.clearance {
            if c.height <= crate::world::GROUND_TOUCH {
                return Err(self.model(
                    "trajectory",
                    format!(
                        "the plan takes the payload's underside {:.4} m above the ground {:.2} s \
                         into it (phase {}), where it must fly clear of it: raise the trajectory \
                         or level the payload",
                        c.height,
                        c.time,
                        c.phase.name()
                    ),
                ));
            }
        }
        for d in report.demands {
            let what = |p: &crate::model::feasibility::Peak| {
                format!(
                    "robot {} needs {:.1} % of its maximum thrust {:.2} s into the plan (phase \
                     {}; {:.1} % at hover)",
                    d.robot + 1,
                    100.0 * p.fraction,
                    p.time,
                    p.phase.name(),
                    100.0 * d.hover
                )
            };
            let refuse = |why: String| {
                Err(self.model(
                    &format!("team.robots[{}]", d.robot),
                    format!(
                        "{why}: the team cannot fly this plan (lighten the payload, slow the \
                         trajectory or the phases, or give this robot stronger rotors)"
                    ),
                ))
            };
            if d.trajectory.fraction > limits.max_thrust_fraction {
                return refuse(format!(
                    "{}, more than safety.max_thrust_fraction = {:.0} %",
                    what(&d.trajectory),
                    100.0 * limits.max_thrust_fraction
                ));
            }
            if d.segments.fraction > 1.0 {
                return refuse(format!("{}, more than its rotors give", what(&d.segments)));
            }
            for peak in [&d.trajectory, &d.segments] {
                if peak.fraction > limits.warn_thrust_fraction {
                    warnings.push(format!(
                        "{}: above {:.0} % little is left for control, wind and the cables' \
                         swing",
                        what(peak),
                        100.0 * limits.warn_thrust_fraction
                    ));
                    break;
                }
            }
        }
        Ok(warnings)
    }

    /// The team where it starts: robots clear of each other (the separation the flight is
    /// stopped at) and of the ground.
    fn start(&self, scenario: &Scenario) -> Result<()> {
        let state = crate::sim::AnalyticPlant::initial_state(scenario);
        let team = &scenario.team;
        let limit = scenario.safety.min_robot_distance;
        for i in 0..state.robots.len() {
            for j in i + 1..state.robots.len() {
                let d = (state.robots[i].body.position - state.robots[j].body.position).norm();
                if d < limit {
                    return Err(self.model(
                        "safety.min_robot_distance",
                        format!(
                            "robots {} and {} start {d:.3} m apart, closer than the {limit:.3} m \
                             at which a flight is stopped",
                            i + 1,
                            j + 1
                        ),
                    ));
                }
            }
        }
        let ground = team.ground_height();
        let robots = state.robots.iter().zip(&team.robots).enumerate();
        for (k, (s, r)) in robots.filter(|_| scenario.physics.ground) {
            let clearance = s.body.position.z - r.gear_height - ground;
            if clearance <= crate::world::GROUND_TOUCH {
                return Err(self.model(
                    &format!("team.robots[{k}]"),
                    format!(
                        "robot {} would start with its landing gear {clearance:.3} m above the \
                         ground (gear height {} m, {} m up): it must start in the air",
                        k + 1,
                        r.gear_height,
                        s.body.position.z - ground
                    ),
                ));
            }
        }
        Ok(())
    }

    fn duration(&self, phases: &Phases, trajectory: &Trajectory, control: f64) -> Result<()> {
        // A segment shorter than a control period cannot be followed at all: the payload
        // controller would see its start and its end.
        let period = 1.0 / control;
        let mut segments = vec![("phases.lift", phases.lift)];
        if phases.land {
            segments.push(("phases.landing", phases.landing));
        }
        for (key, length) in segments {
            if length < period {
                return Err(self.model(
                    key,
                    format!(
                        "a segment of {length:e} s is shorter than one control period \
                         ({period} s at rates.control): the robots could not follow it"
                    ),
                ));
            }
        }
        let planned = crate::agent::planned_duration(phases, trajectory);
        if planned <= MAX_FLIGHT_DURATION {
            return Ok(());
        }
        // Name the part that makes the plan too long.
        let parts = [
            ("phases.rest", phases.rest),
            (
                "phases.takeoff_speed",
                phases.start_slack / phases.takeoff_speed,
            ),
            ("phases.calibration", phases.calibration),
            ("phases.lift", phases.lift),
            ("phases.transfer", phases.transfer),
            (
                "phases.landing",
                if phases.land { phases.landing } else { 0.0 },
            ),
            (
                "phases.setdown",
                if phases.land { phases.setdown } else { 0.0 },
            ),
            ("trajectory", crate::agent::trajectory_duration(trajectory)),
        ];
        let key = parts
            .iter()
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .map_or("trajectory", |p| p.0);
        Err(self.model(
            key,
            format!(
                "the flight plan would last {planned:.4e} s, more than the \
                 {MAX_FLIGHT_DURATION} s a flight may plan"
            ),
        ))
    }

    fn phases(&self, phases: &Phases, team: &Team) -> Result<()> {
        self.at_least("phases.start_slack", phases.start_slack, 0.0)?;
        let shortest = team
            .robots
            .iter()
            .map(|r| r.cable_length)
            .fold(f64::INFINITY, f64::min);
        if phases.start_slack >= shortest {
            return Err(self.model(
                "phases.start_slack",
                format!(
                    "{} m would start a robot at or below its attach point (shortest cable \
                     {shortest} m)",
                    phases.start_slack
                ),
            ));
        }
        self.at_least("phases.rest", phases.rest, 0.0)?;
        self.positive("phases.takeoff_speed", phases.takeoff_speed)?;
        self.at_least("phases.calibration", phases.calibration, 0.0)?;
        self.positive("phases.lift", phases.lift)?;
        self.at_least("phases.transfer", phases.transfer, 0.0)?;
        if phases.land {
            self.positive("phases.landing", phases.landing)?;
        }
        // The set-down follows every landing, planned or not.
        self.positive("phases.setdown", phases.setdown)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::steps_per_period;

    #[test]
    fn rates_divide_only_when_integer() {
        assert_eq!(steps_per_period(1000.0, 250.0), Some(4));
        assert_eq!(steps_per_period(1000.0, 25.0), Some(40));
        assert_eq!(steps_per_period(1000.0, 1000.0), Some(1));
        assert_eq!(steps_per_period(1000.0, 30.0), None);
        assert_eq!(steps_per_period(1000.0, 2000.0), None);
    }
}

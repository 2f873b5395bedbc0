//! The scenario file, as read: plain structs that mirror the TOML one to one.
//!
//! Every struct rejects unknown keys, so a misspelt key is an error that names it. Units are SI
//! (m, kg, s, rad, N) unless a field says otherwise. These structs carry no validation of their
//! own: [`super::Scenario::from_spec`] checks the physics and resolves the team.

use serde::{Deserialize, Deserializer, Serialize};

use cablelift_onboard::config::*;

/// A whole scenario file after `extends` has been resolved.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioSpec {
    /// Short name, used in reports and run folders.
    pub name: String,
    /// One line saying what the scenario flies.
    #[serde(default)]
    pub description: String,
    /// Seed of the run's one random generator (sensor noise, network, wind gusts).
    #[serde(default)]
    pub seed: u64,
    /// Whose on-board algorithm the robots fly: this project's or the paper's as it describes
    /// it (see [`Algorithm`]).
    #[serde(default)]
    pub algorithm: Algorithm,
    /// Where the controllers read the state from.
    #[serde(default)]
    pub state: StateSource,
    /// How camera measurements are produced.
    #[serde(default)]
    pub measurement: Measurement,
    pub physics: PhysicsSpec,
    pub rates: Rates,
    pub payload: PayloadSpec,
    pub team: TeamSpec,
    pub noise: Noise,
    #[serde(default)]
    pub network: Network,
    #[serde(default)]
    pub wind: Wind,
    /// When a flight is judged unsafe or impossible: before it (the thrust a trajectory asks
    /// of each robot) and while it flies (robots too close).
    #[serde(default)]
    pub safety: Safety,
    pub gains: Gains,
    #[serde(default)]
    pub estimation: Estimation,
    pub trajectory: Trajectory,
    pub phases: Phases,
    /// What the robots believe of the world where it differs from the world itself.
    #[serde(default)]
    pub belief: BeliefSpec,
    /// How far the world's team departs from the nominal one the scenario writes, drawn per
    /// seed: manufacturing and calibration errors.
    #[serde(default)]
    pub imperfections: Imperfections,
    /// What goes wrong in the flight (`[[faults]]`, see [`super::faults`]); none by default.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub faults: Vec<super::faults::FaultSpec>,
}

/// `[imperfections]`: 1σ of the world's manufacturing and calibration errors, each drawn once
/// per seed from a Gaussian (a stream of its own, so that one key's draws never move another's).
/// The robots keep believing the nominal team (`[belief]` aside); every key is 0 by default,
/// an ideal world.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Imperfections {
    /// Relative 1σ of each robot's rotor thrust coefficient k_f (all four rotors of a robot
    /// alike).
    pub thrust_coefficient: PerRobot,
    /// Relative 1σ of each robot's rotor drag-moment coefficient k_m.
    pub moment_coefficient: PerRobot,
    /// Relative 1σ of each robot's rotor speed time constant.
    pub motor_time_constant: PerRobot,
    /// Relative 1σ of the payload's mass; its inertia scales with it.
    pub payload_mass: f64,
    /// 1σ of the payload's centre of mass on each axis of L, m: attach and contact points move
    /// by the opposite (the inertia about the centre of mass is kept).
    pub payload_center_of_mass: f64,
    /// 1σ of each attach point on each axis of L, m.
    pub attach_point: PerRobot,
    /// 1σ of each cable's length, m.
    pub cable_length: PerRobot,
    /// 1σ of each camera's mounting rotation about each axis, rad: the world's `R_C^B` is the
    /// nominal one turned by it (a camera–body calibration error).
    pub camera_rotation: PerRobot,
    /// 1σ of each camera's mounting position on each axis of the body frame, m.
    pub camera_position: PerRobot,
    /// 1σ of each robot's VIO frame tilt about its x and y axes, rad: the VIO's gravity
    /// direction is off by it, so its positions, velocities and attitudes are all written in
    /// a frame tilted by it (drawn once per seed; yaw drifts by `noise.vio_yaw_drift`).
    pub vio_tilt: PerRobot,
    /// 1σ of white noise on each axis of every VIO attitude reading, rad.
    pub vio_attitude: f64,
    /// How old each VIO position and velocity is when the robot gets it, s (stamped as fresh:
    /// a latency the robot does not know of), to first order: position less the velocity times
    /// it, velocity less the acceleration times it. The attitude stays fresh (the IMU's own
    /// attitude filter runs at its rate).
    pub vio_latency: f64,
    /// 1σ of each robot's gyro bias on each axis, rad/s (constant over a flight: the
    /// turn-on bias left after calibration).
    pub gyro_bias: PerRobot,
    /// 1σ of each robot's camera–IMU time offset, s: its detections are stamped this much
    /// after the instant of exposure (drawn once per seed, constant).
    pub camera_time_offset: PerRobot,
    /// Rate at which the battery's voltage sag slows each rotor for the same command, 1/s:
    /// a rotor settles at `ω_cmd e^{−s t}` (an open-loop speed controller's speed follows the
    /// voltage) and its maximum falls alike.
    pub battery_sag: f64,
    /// Relative 1σ of each rotor's thrust (and moment) fluctuation, a first-order
    /// Gauss–Markov process per rotor with `thrust_noise_time_constant`.
    pub thrust_noise: f64,
    /// Correlation time of the thrust fluctuation, s.
    pub thrust_noise_time_constant: f64,
    /// 1σ of the gyro's vibration noise at hover speed on each axis, rad/s; it grows with
    /// the square of the rotors' mean speed (the rotors' unbalance forces).
    pub vibration: f64,
}

impl Imperfections {
    /// Each key with its values (one, or one per robot), for checks.
    #[must_use]
    pub fn entries(&self) -> [(&'static str, &[f64]); 18] {
        use std::slice::from_ref;
        [
            ("thrust_coefficient", self.thrust_coefficient.values()),
            ("moment_coefficient", self.moment_coefficient.values()),
            ("motor_time_constant", self.motor_time_constant.values()),
            ("payload_mass", from_ref(&self.payload_mass)),
            (
                "payload_center_of_mass",
                from_ref(&self.payload_center_of_mass),
            ),
            ("attach_point", self.attach_point.values()),
            ("cable_length", self.cable_length.values()),
            ("camera_rotation", self.camera_rotation.values()),
            ("camera_position", self.camera_position.values()),
            ("vio_tilt", self.vio_tilt.values()),
            ("vio_attitude", from_ref(&self.vio_attitude)),
            ("vio_latency", from_ref(&self.vio_latency)),
            ("gyro_bias", self.gyro_bias.values()),
            ("camera_time_offset", self.camera_time_offset.values()),
            ("battery_sag", from_ref(&self.battery_sag)),
            ("thrust_noise", from_ref(&self.thrust_noise)),
            (
                "thrust_noise_time_constant",
                from_ref(&self.thrust_noise_time_constant),
            ),
            ("vibration", from_ref(&self.vibration)),
        ]
    }
}

/// A robot's 1σ in `[imperfections]`: one number for every robot, or a list with one per
/// robot (a team whose robots were built or calibrated unequally, say one camera mounted
/// without a jig).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum PerRobot {
    /// The same 1σ for every robot.
    All(f64),
    /// Robot k's 1σ at index k.
    Each(Vec<f64>),
}

impl PerRobot {
    /// Robot `k`'s 1σ (a list shorter than the team is refused by the scenario's checks).
    #[must_use]
    pub fn of(&self, k: usize) -> f64 {
        match self {
            PerRobot::All(v) => *v,
            PerRobot::Each(v) => {
                debug_assert!(k < v.len(), "a checked list has one 1σ per robot");
                v.get(k).copied().unwrap_or(0.0)
            }
        }
    }

    /// The values written.
    #[must_use]
    pub fn values(&self) -> &[f64] {
        match self {
            PerRobot::All(v) => std::slice::from_ref(v),
            PerRobot::Each(v) => v,
        }
    }
}

impl<'de> Deserialize<'de> for PerRobot {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(untagged)]
        enum Either {
            All(f64),
            Each(Vec<f64>),
        }
        // serde's own message for a failed untagged enum says nothing useful; say what is taken.
        match Either::deserialize(deserializer) {
            Ok(Either::All(v)) => Ok(PerRobot::All(v)),
            Ok(Either::Each(v)) => Ok(PerRobot::Each(v)),
            Err(_) => Err(serde::de::Error::custom(
                "expected a 1σ: a number for every robot, or a list of numbers with one per robot",
            )),
        }
    }
}

impl From<f64> for PerRobot {
    fn from(v: f64) -> Self {
        PerRobot::All(v)
    }
}

impl Default for Imperfections {
    /// The ideal world: every error 0 (the thrust noise's correlation time is that of a
    /// rotor's turbulent inflow, 20 ms, used only when its 1σ is not 0).
    fn default() -> Self {
        Self {
            thrust_coefficient: PerRobot::All(0.0),
            moment_coefficient: PerRobot::All(0.0),
            motor_time_constant: PerRobot::All(0.0),
            payload_mass: 0.0,
            payload_center_of_mass: 0.0,
            attach_point: PerRobot::All(0.0),
            cable_length: PerRobot::All(0.0),
            camera_rotation: PerRobot::All(0.0),
            camera_position: PerRobot::All(0.0),
            vio_tilt: PerRobot::All(0.0),
            vio_attitude: 0.0,
            vio_latency: 0.0,
            gyro_bias: PerRobot::All(0.0),
            camera_time_offset: PerRobot::All(0.0),
            battery_sag: 0.0,
            thrust_noise: 0.0,
            thrust_noise_time_constant: 0.02,
            vibration: 0.0,
        }
    }
}

/// `[belief]`: what the robots are told of the world, key by key; every key left out is the
/// world's own value.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BeliefSpec {
    /// The noise the robots' filters assume of their sensors.
    #[serde(default)]
    pub noise: AssumedNoiseSpec,
    /// The payload the robots' controllers and filters assume they carry.
    #[serde(default)]
    pub payload: AssumedPayloadSpec,
    /// What every robot is told of its own airframe where it differs from the world's.
    #[serde(default)]
    pub airframe: AssumedAirframeSpec,
}

/// `[belief.airframe]`: each key, when given, replaces every robot's own in what the robots are
/// told (the air drag that their controllers' feed-forward and their cable filters subtract).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AssumedAirframeSpec {
    /// Air drag on each robot.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub drag: Option<Drag>,
}

/// `[belief.payload]`: each key, when given, replaces the payload's own in what the robots are
/// told (a key left out is the scenario's nominal value: a believed mass alone keeps the
/// nominal inertia; `[imperfections]` never reaches the belief).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AssumedPayloadSpec {
    /// Mass, kg.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mass: Option<f64>,
    /// Inertia about the centre of mass, in L, kg m² (principal moments or a 3×3 matrix).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inertia: Option<Inertia>,
    /// Air drag on the payload.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub drag: Option<Drag>,
}

/// `[belief.noise]`: each key, when given, replaces the `[noise]` key of the same name in
/// what the filters assume.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AssumedNoiseSpec {
    /// Tag pixel noise, px.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pixel: Option<f64>,
    /// VIO position white noise, m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vio_position: Option<f64>,
    /// VIO velocity white noise, m/s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vio_velocity: Option<f64>,
    /// VIO position drift as a fraction of the distance travelled (see [`Noise`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vio_drift_per_distance: Option<f64>,
    /// Distance at which the drift's RMS is `vio_drift_per_distance` of it, m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vio_drift_scale: Option<f64>,
    /// VIO yaw drift, rad/√s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vio_yaw_drift: Option<f64>,
}

/// How camera measurements are produced.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Measurement {
    /// The tag centre projected through the camera model, with pixel noise and drop-outs.
    #[default]
    Pixels,
    /// Rendered camera images and the roundel detector.
    Images,
}

/// The world the team flies in.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PhysicsSpec {
    /// Gravitational acceleration g, m/s² (acts along −z).
    pub gravity: f64,
    /// Whether the ground plane z = 0 is present (payload rests on it at the start).
    #[serde(default = "default_true")]
    pub ground: bool,
    /// How the cables behave: `"inextensible"` (the default: unilateral distance constraints,
    /// solved exactly) or `"elastic"` (axial springs with dampers that pull only when
    /// stretched; `cable_stiffness` and `cable_damping` then say how).
    #[serde(default)]
    pub cables: CableModel,
    /// Axial stiffness E·A of every cable, N: a cable of length l is a spring of E·A/l N/m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cable_stiffness: Option<f64>,
    /// Axial damping of every cable, N s/m: the tension is `k s + c ṡ` while the cable is
    /// stretched by `s > 0`, and never negative.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cable_damping: Option<f64>,
    /// Rotor downwash on the payload and on robots below another, and ground effect
    /// (`dynamics::aero`); none without the table.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub aerodynamics: Option<AerodynamicsSpec>,
    /// Coulomb friction coefficient μ between the payload's contact points and the ground
    /// (0, the default: a frictionless floor). Each contact's tangential impulse stops its
    /// sliding within the cone of μ times its normal impulse.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub ground_friction: f64,
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

/// `[physics.aerodynamics]`: the rotors' air beside their thrust.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AerodynamicsSpec {
    /// Whether each robot's jet pushes on the payload and on robots below it.
    pub downwash: bool,
    /// Whether rotors near the ground give more thrust for their speed.
    pub ground_effect: bool,
    /// Propeller radius, m.
    pub rotor_radius: f64,
    /// The jet's half-width growth per distance along it.
    pub spread: f64,
    /// Drag coefficient of the payload's face in a jet.
    pub payload_drag_coefficient: f64,
    /// Drag coefficient of a robot's rotor disc in another robot's jet.
    pub robot_drag_coefficient: f64,
}

impl Default for AerodynamicsSpec {
    /// Both effects on, for the paper's 3-inch propellers in room air.
    fn default() -> Self {
        Self {
            downwash: true,
            ground_effect: true,
            rotor_radius: 0.0381,
            spread: 0.094,
            payload_drag_coefficient: 1.17,
            robot_drag_coefficient: 1.0,
        }
    }
}

/// The robots' on-board estimation choices.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Algorithm {
    /// The scenario's `[estimation]` as it is written.
    #[default]
    Cablelift,
    /// Exactly what the paper describes, whatever `[estimation]` says: the SVD pose
    /// (18)–(20), the constant-velocity payload ESKF (22) fusing the pose alone (24) with its
    /// covariance as white noise, no VIO drift states, no disturbance estimate, and each cable
    /// EKF with a process noise that holds (`adapt = false`: the density derived from its cable
    /// and the payload's pendulum mode, in place of the paper's hand tuning) and a gate that
    /// never gives way (`recover = false`), and no watch on the robots' own rotors
    /// (`rotor_monitor = false`). Gains, rates and the mission are the scenario's.
    Paper,
}

impl Algorithm {
    /// `estimation` as this algorithm flies it.
    #[must_use]
    pub fn estimation(self, estimation: &Estimation) -> Estimation {
        match self {
            Algorithm::Cablelift => estimation.clone(),
            Algorithm::Paper => {
                let mut e = estimation.clone();
                e.pose = PoseMethodSpec::Svd;
                e.payload.model = PayloadModel::ConstantVelocity;
                e.payload.velocity_measurement = false;
                e.payload.drift_states = false;
                e.payload.disturbance = false;
                e.payload.correlation = Tuning::Fixed(1.0);
                e.cable.process_noise = Tuning::Auto;
                e.cable.adapt = false;
                e.cable.recover = false;
                e.rotor_monitor = false;
                e
            }
        }
    }
}

/// How the plant models the cables.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum CableModel {
    /// Unilateral distance constraints `‖x_k − p_k‖ ≤ l_k`: rigid when taut.
    #[default]
    Inextensible,
    /// Springs with dampers, pulling only when stretched.
    Elastic,
}

/// Loop rates, Hz. Every rate must divide the physics rate: each loop runs every k-th step.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Rates {
    /// Physics integration rate, Hz (the step is its inverse).
    pub physics: f64,
    /// Controller rate of every robot, Hz.
    pub control: f64,
    /// IMU, VIO output and cable-EKF process-update rate, Hz.
    pub imu: f64,
}

/// A 3×3 inertia, written either as its principal moments `[Jxx, Jyy, Jzz]` (kg m², a diagonal
/// inertia) or as the full matrix `[[…], […], […]]` (rows).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(untagged)]
pub enum Inertia {
    Principal([f64; 3]),
    Matrix([[f64; 3]; 3]),
}

impl<'de> Deserialize<'de> for Inertia {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(untagged)]
        enum Either {
            Principal([f64; 3]),
            Matrix([[f64; 3]; 3]),
        }
        // serde's own message for a failed untagged enum says nothing useful; say what is taken.
        match Either::deserialize(deserializer) {
            Ok(Either::Principal(d)) => Ok(Inertia::Principal(d)),
            Ok(Either::Matrix(m)) => Ok(Inertia::Matrix(m)),
            Err(_) => Err(serde::de::Error::custom(
                "expected an inertia in kg m²: three principal moments [Jxx, Jyy, Jzz] \
                 or a 3×3 array of rows",
            )),
        }
    }
}

/// The payload. Its attach points are given with the robots (`team.robots[k].attach_point`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PayloadSpec {
    /// Mass m_L, kg.
    pub mass: f64,
    /// Inertia J_L about the centre of mass, in L, kg m². Absent: that of a uniform body of
    /// the payload's `shape` and mass.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inertia: Option<Inertia>,
    /// The payload's shape, for an inertia and a centre of mass computed from it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shape: Option<Shape>,
    /// The centre of mass in the payload's geometric frame (the frame in which attach points,
    /// contact points and the shape are written), m. Absent: the shape's centroid, or the
    /// frame's origin. The payload frame L of the equations has its origin there.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub center_of_mass: Option<[f64; 3]>,
    #[serde(default)]
    pub drag: Drag,
    /// Points of the payload that touch the ground, in the geometric frame, m (the corners of
    /// its underside). The ground is the plane on which the payload rests at the start, with
    /// L = I. Default: the attach points.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub contact_points: Option<Vec<[f64; 3]>>,
    /// Outer diameter of the roundel tags at the attach points, m (the detector's range check
    /// reads the range from the tag's apparent size).
    #[serde(default = "default_tag_diameter")]
    pub tag_diameter: f64,
}

fn default_tag_diameter() -> f64 {
    0.068
}

/// A uniform body whose inertia and centroid stand for the payload's.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase", deny_unknown_fields)]
pub enum Shape {
    /// A box of edges `size` along x, y, z, centred at `center`.
    Box {
        size: [f64; 3],
        #[serde(default)]
        center: [f64; 3],
    },
    /// A cylinder about z of `radius` and `height`, centred at `center`.
    Cylinder {
        radius: f64,
        height: f64,
        #[serde(default)]
        center: [f64; 3],
    },
    /// A flat plate: the polygon of `corners` (x, y, counter-clockwise or clockwise) of
    /// `thickness`, its mid-plane at `z`.
    Plate {
        corners: Vec<[f64; 2]>,
        thickness: f64,
        #[serde(default)]
        z: f64,
    },
}

/// The robots: one airframe shared by all, and each robot's cable, attach point and overrides.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TeamSpec {
    /// The airframe every robot uses unless its entry overrides a part of it.
    pub airframe: Airframe,
    /// One entry per robot, numbered from 1 in reports, in this order.
    pub robots: Vec<RobotSpec>,
}

/// A quadrotor airframe (X configuration: rotors at ±45° and ±135°, arm length from the centre).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Airframe {
    /// Mass m_k, kg.
    pub mass: f64,
    /// Inertia J_k about the centre of mass, in B_k, kg m².
    pub inertia: Inertia,
    /// Distance from the centre of mass to each rotor axis, m.
    pub arm_length: f64,
    /// Height of the centre of mass above the feet of the landing gear, m: the robot's centre
    /// of mass never comes closer to the ground than this.
    #[serde(default)]
    pub gear_height: f64,
    pub rotor: Rotor,
    #[serde(default)]
    pub drag: Drag,
    pub camera: CameraSpec,
}

/// One robot's entry: its cable and attach point, and optional overrides of the airframe.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotSpec {
    /// Attach point ρ_k of this robot's cable, in L, m.
    pub attach_point: [f64; 3],
    /// Cable length l_k, m.
    pub cable_length: f64,
    /// This robot's mass, kg, instead of the airframe's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mass: Option<f64>,
    /// This robot's inertia about its centre of mass, in B_k, kg m², instead of the airframe's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inertia: Option<Inertia>,
    /// This robot's centre-to-rotor distance, m, instead of the airframe's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub arm_length: Option<f64>,
    /// This robot's rotors (SI units as in [`Rotor`]) instead of the airframe's: the keys given
    /// replace the airframe's, the others are the airframe's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rotor: Option<Rotor>,
    /// This robot's air drag (as in [`Drag`]), key by key over the airframe's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub drag: Option<Drag>,
    /// This robot's camera (as in [`CameraSpec`]), key by key over the airframe's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub camera: Option<CameraSpec>,
}

/// A robot's downward tag camera.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraSpec {
    pub lens: Lens,
    /// Image width, px.
    pub width: u32,
    /// Image height, px.
    pub height: u32,
    /// Focal lengths, px.
    pub fx: f64,
    pub fy: f64,
    /// Principal point, px.
    pub cx: f64,
    pub cy: f64,
    /// Fisheye coefficients k1…k4 (ignored by the pinhole lens).
    #[serde(default)]
    pub distortion: [f64; 4],
    /// Rotation R_C^B from camera to body coordinates (rows).
    #[serde(rename = "R_body_camera")]
    pub rotation_body_camera: [[f64; 3]; 3],
    /// Position x_C^B of the camera centre in the body frame, m.
    #[serde(rename = "p_body_camera")]
    pub position_body_camera: [f64; 3],
    /// Frame rate, Hz (must divide the physics rate).
    pub rate: f64,
    /// Time from exposure to the measurement being available on board, s.
    pub latency: f64,
    /// Largest angle between the optical ray and the tag's normal at which the tag is still
    /// detected, rad (grazing views are dropped).
    pub max_view_angle: f64,
    /// Exposure time, s: in `images` mode the image is blurred by the tag's motion over it.
    #[serde(default = "default_exposure")]
    pub exposure: f64,
    /// Defocus blur of the lens in `images` mode, Gaussian σ in px.
    #[serde(default = "default_defocus")]
    pub defocus: f64,
}

fn default_exposure() -> f64 {
    0.004
}

fn default_defocus() -> f64 {
    0.5
}

/// Sensor noise. Standard deviations (1σ) unless a field says otherwise.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Noise {
    /// VIO position drift, as a fraction of the distance travelled: each robot's drift is a
    /// random walk in the distance D it has travelled whose RMS length is
    /// `vio_drift_per_distance × √(D × vio_drift_scale)`, i.e. this fraction of D at
    /// D = `vio_drift_scale`.
    pub vio_drift_per_distance: f64,
    /// Distance at which the drift's RMS length is `vio_drift_per_distance` of it, m.
    #[serde(default = "default_drift_scale")]
    pub vio_drift_scale: f64,
    /// VIO yaw drift, random-walk density, rad/√s.
    pub vio_yaw_drift: f64,
    /// VIO position white noise, m.
    pub vio_position: f64,
    /// VIO velocity white noise, m/s.
    pub vio_velocity: f64,
    /// Gyro white noise, rad/s.
    pub gyro: f64,
    /// Rotor speed measurement noise, as a fraction of the speed.
    pub rotor_speed: f64,
    /// Tag pixel noise in `pixels` mode, px.
    pub pixel: f64,
    /// Sensor noise of the rendered images in `images` mode, grey levels (of 255).
    #[serde(default = "default_image_noise")]
    pub image: f64,
    /// In `images` mode, the camera's attitude jitter on its mount at each exposure, about
    /// each axis of the body, rad: vibration the robot's attitude estimate does not see.
    /// (`pixels` mode's `pixel` noise stands for it and the detector's error together.)
    #[serde(default = "default_camera_jitter")]
    pub camera_jitter: f64,
    /// Largest clock offset between robots, s (each robot's offset is drawn uniformly within ±).
    pub clock_offset: f64,
}

fn default_camera_jitter() -> f64 {
    0.0017
}

fn default_image_noise() -> f64 {
    2.0
}

fn default_drift_scale() -> f64 {
    10.0
}

/// The links between robots, for the attach-point messages they exchange.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Network {
    /// Mean one-way latency, s.
    #[serde(default)]
    pub latency: f64,
    /// Latency jitter (1σ, truncated so a message never arrives before it is sent), s.
    #[serde(default)]
    pub jitter: f64,
    /// Probability that a message is lost, in [0, 1).
    #[serde(default)]
    pub loss: f64,
}

/// Wind: a constant velocity plus gusts (a first-order Gauss–Markov process per axis).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Wind {
    /// Mean wind velocity in I, m/s.
    #[serde(default)]
    pub velocity: [f64; 3],
    /// Stationary standard deviation of the gusts per axis, m/s.
    #[serde(default)]
    pub gust_std: f64,
    /// Correlation time of the gusts, s.
    #[serde(default = "default_gust_time")]
    pub gust_time_constant: f64,
}

/// When a flight is refused before it starts, or stopped while it flies.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Safety {
    /// A scenario whose trajectory asks some robot for more than this share of its maximum
    /// thrust (its own weight, its share of the payload's weight and inertial force along the
    /// planned references, through the team's allocation) is refused before it flies.
    pub max_thrust_fraction: f64,
    /// Above this share the scenario is accepted with a warning: little margin is left for
    /// control, wind and the swing of the cables.
    pub warn_thrust_fraction: f64,
    /// The flight is stopped when two robots' centres come closer than this, m. Absent: twice
    /// the largest arm length of the team (their rotor hubs would touch; their propellers
    /// overlap before).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub min_robot_distance: Option<f64>,
}

impl Default for Safety {
    fn default() -> Self {
        Self {
            max_thrust_fraction: 0.97,
            warn_thrust_fraction: 0.85,
            min_robot_distance: None,
        }
    }
}

fn default_true() -> bool {
    true
}

fn default_gust_time() -> f64 {
    1.0
}

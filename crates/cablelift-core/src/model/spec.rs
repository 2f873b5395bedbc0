//! The scenario file, as read: plain structs that mirror the TOML one to one.
//!
//! Every struct rejects unknown keys, so a misspelt key is an error that names it. Units are SI
//! (m, kg, s, rad, N) unless a field says otherwise. These structs carry no validation of their
//! own: [`super::Scenario::from_spec`] checks the physics and resolves the team.

use serde::{Deserialize, Deserializer, Serialize};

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
}

/// `[belief]`: what the robots are told of the world, key by key; every key left out is the
/// world's own value.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BeliefSpec {
    /// The noise the robots' filters assume of their sensors.
    #[serde(default)]
    pub noise: AssumedNoiseSpec,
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

/// Where the controllers read the state from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum StateSource {
    /// The plant's true state (controller development, upper bound of performance).
    Truth,
    /// Each robot's own on-board estimates (the paper's system).
    #[default]
    Estimated,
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

/// Linear and quadratic air drag, `F = −(c₁ + c₂‖v_rel‖) v_rel` with `v_rel` the velocity
/// relative to the air.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Drag {
    /// Linear coefficient c₁, N s/m.
    #[serde(default)]
    pub linear: f64,
    /// Quadratic coefficient c₂, N s²/m².
    #[serde(default)]
    pub quadratic: f64,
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

/// One rotor with its speed controller.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Rotor {
    /// Thrust coefficient k_f: thrust = k_f ω², N/(rad/s)².
    pub thrust_coefficient: f64,
    /// Drag-moment coefficient k_m: yaw moment = k_m ω², N m/(rad/s)².
    pub moment_coefficient: f64,
    /// Lowest speed the speed controller holds while armed, rad/s.
    pub speed_min: f64,
    /// Highest speed, rad/s: thrust saturates at k_f speed_max².
    pub speed_max: f64,
    /// Time constant of the first-order lag from commanded to actual speed, s.
    pub time_constant: f64,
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

/// Camera lens model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Lens {
    /// Pinhole with no distortion.
    Pinhole,
    /// Equidistant fisheye (OpenCV's `cv::fisheye` model, coefficients k1…k4).
    Fisheye,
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

/// What the robots' on-board filters assume: their tuning, not the truth.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Estimation {
    /// How each agent computes the payload's pose from the shared attach points.
    #[serde(default)]
    pub pose: PoseMethodSpec,
    #[serde(default)]
    pub cable: CableFilter,
    #[serde(default)]
    pub payload: PayloadFilter,
}

/// The payload pose from attach points: (18)–(20) or the Procrustes fit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PoseMethodSpec {
    /// (18)–(20) as in the paper: L's axes defined by attach points 1, 2, 3.
    #[default]
    Svd,
    /// Orthogonal Procrustes (Kabsch) fit of every attach point, for any geometry.
    Kabsch,
}

/// A filter's process noise: a fixed density, or `"auto"`: derived from the team and adapted
/// in flight to the filter's innovations.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Tuning {
    /// Derived from the team and adapted on line (the default).
    #[default]
    Auto,
    /// This density, held.
    Fixed(f64),
}

impl Tuning {
    /// The fixed value, if any.
    #[must_use]
    pub fn fixed(&self) -> Option<f64> {
        match self {
            Tuning::Auto => None,
            Tuning::Fixed(v) => Some(*v),
        }
    }
}

impl From<f64> for Tuning {
    fn from(v: f64) -> Self {
        Tuning::Fixed(v)
    }
}

impl Serialize for Tuning {
    fn serialize<S: serde::Serializer>(
        &self,
        serializer: S,
    ) -> std::result::Result<S::Ok, S::Error> {
        match self {
            Tuning::Auto => serializer.serialize_str("auto"),
            Tuning::Fixed(v) => serializer.serialize_f64(*v),
        }
    }
}

impl<'de> Deserialize<'de> for Tuning {
    fn deserialize<D: serde::Deserializer<'de>>(
        deserializer: D,
    ) -> std::result::Result<Self, D::Error> {
        struct Visitor;
        impl serde::de::Visitor<'_> for Visitor {
            type Value = Tuning;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a number or \"auto\"")
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> std::result::Result<Tuning, E> {
                Ok(Tuning::Fixed(v))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> std::result::Result<Tuning, E> {
                Ok(Tuning::Fixed(v as f64))
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> std::result::Result<Tuning, E> {
                Ok(Tuning::Fixed(v as f64))
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> std::result::Result<Tuning, E> {
                if v == "auto" {
                    Ok(Tuning::Auto)
                } else {
                    Err(E::invalid_value(serde::de::Unexpected::Str(v), &self))
                }
            }
        }
        deserializer.deserialize_any(Visitor)
    }
}

/// The cable EKF (27)–(30) of every robot.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CableFilter {
    /// White noise on ξ̈ (errors of the thrust and of the attach point's acceleration), 1/s² per
    /// √Hz: a number fixes it; `"auto"` (the default) derives it from the cable's length and
    /// adapts it in flight to the filter's innovations (see `estimation::cable`).
    pub process_noise: Tuning,
    /// 1σ of the cable direction before the first detection, rad.
    pub initial_direction: f64,
    /// 1σ of the cable rate ξ̇ before the first detection, 1/s.
    pub initial_rate: f64,
    /// 1σ added to each axis of a detected attach point (tag centre versus attach point, cable
    /// sag, camera calibration), m.
    pub position_floor: f64,
    /// Whether the rate measurement ṗ^B of (30), the difference of successive detections, is
    /// fused with the position.
    pub rate_measurement: bool,
    /// Probability mass inside the Mahalanobis gate (χ² of the measurement's dimension).
    pub gate: f64,
    /// Detections whose range from the tag's apparent size misses l_k by this much are rejected,
    /// m (the real robots' check).
    pub range_gate: f64,
    /// State history kept for latent detections, s (must exceed the camera latency).
    pub history: f64,
}

impl Default for CableFilter {
    fn default() -> Self {
        Self {
            process_noise: Tuning::Auto,
            initial_direction: 0.1,
            initial_rate: 0.2,
            position_floor: 0.0005,
            rate_measurement: true,
            gate: 0.999,
            range_gate: 0.2,
            history: 0.2,
        }
    }
}

/// How the payload ESKF predicts the payload's motion between measurements.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PayloadModel {
    /// (22) as in the paper: constant linear and angular velocity.
    ConstantVelocity,
    /// The acceleration the robot's own payload controller commands, `F/m_L − g e3` and
    /// `J_L⁻¹ (M − Ω × J_L Ω)`: every robot knows the wrench the team is asked for.
    #[default]
    Commanded,
}

/// The payload ESKF (21)–(24) of every robot.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PayloadFilter {
    /// The process model between measurements.
    pub model: PayloadModel,
    /// Whether the velocities of the attach points (each robot's VIO velocity plus its cable
    /// rate) are fused as a measurement of the payload's velocity and angular velocity, beside
    /// the pose (24).
    pub velocity_measurement: bool,
    /// White noise on ẍ_L of the constant-velocity model, m/s² per √Hz.
    pub process_acceleration: f64,
    /// White noise on Ω̇_L, rad/s² per √Hz.
    pub process_angular_acceleration: f64,
    /// How the pose measurement's covariance counts errors that last from one update to the
    /// next. `"auto"` (the default): each shared attach point's cable part (`l² P_ξ` of its
    /// cable EKF) changes only when that robot's camera sees its tag, so the control steps
    /// between two detections see one error: that part is counted once per frame, a factor of
    /// control rate over camera rate on it (the VIO's white noise counts as it is). A number
    /// is a factor on the whole covariance instead (at least 1).
    pub correlation: Tuning,
    /// The same for the velocity measurement, whose cable part is `l² P_ξ̇`. `"auto"`: that
    /// part is a first-order Gauss–Markov error state of the filter with the cables' covariance
    /// and a correlation time of half the robots' mean camera frame (see
    /// `estimation::payload`); a number is a factor on the whole covariance, taken as white.
    pub velocity_correlation: Tuning,
    /// Attach points older than this are not used, s.
    pub message_timeout: f64,
    /// Probability mass inside the Mahalanobis gate on the pose measurement (χ², 6 dof).
    pub gate: f64,
}

impl Default for PayloadFilter {
    fn default() -> Self {
        Self {
            model: PayloadModel::Commanded,
            velocity_measurement: true,
            process_acceleration: 0.5,
            process_angular_acceleration: 1.0,
            correlation: Tuning::Auto,
            velocity_correlation: Tuning::Auto,
            message_timeout: 0.1,
            gate: 0.9999,
        }
    }
}

/// Controller gains. Diagonal gains are written as their three diagonal entries.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Gains {
    pub payload: PayloadGains,
    pub robot: RobotGains,
    pub cable: CableGains,
    #[serde(default)]
    pub allocation: AllocationOptions,
}

/// How the payload's wrench is shared among the cables, (9).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AllocationOptions {
    /// Keep every cable within this angle of vertical (rad, in (0, π/2)) by internal forces
    /// from P's null space; absent: the minimum-norm forces P†.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_cable_angle: Option<f64>,
}

/// Payload controller (6)–(7).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PayloadGains {
    /// K_p, 1/s² (acceleration per metre of error).
    pub kp: [f64; 3],
    /// K_d, 1/s.
    pub kd: [f64; 3],
    /// K_i, 1/s³.
    pub ki: [f64; 3],
    /// Anti-windup bound on each axis of ∫e_x dτ, m s.
    pub integral_limit: f64,
    /// K_R, N m.
    pub kr: [f64; 3],
    /// K_Ω, N m s.
    pub komega: [f64; 3],
}

/// Robot attitude controller (13).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotGains {
    /// K_R, N m.
    pub kr: [f64; 3],
    /// K_Ω, N m s.
    pub komega: [f64; 3],
}

/// Cable direction controller (14).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CableGains {
    /// K_ξ, 1/s².
    pub kxi: [f64; 3],
    /// K_ω, 1/s.
    pub komega: [f64; 3],
}

/// The payload's reference trajectory during the flight phase, chosen by its `kind`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum Trajectory {
    Hover(HoverTrajectory),
    Circle(CircleTrajectory),
    Lissajous(LissajousTrajectory),
    Waypoints(WaypointsTrajectory),
}

/// Through `points`, at rest at the first and the last, on the minimum-snap spline (the
/// piecewise degree-7 polynomial that minimises ∫ snap², continuous to its sixth derivative).
/// Each segment's duration is given in `durations`, or follows from `speed`: the segment's
/// length over it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WaypointsTrajectory {
    /// Payload positions in I, m (at least two).
    pub points: Vec<[f64; 3]>,
    /// Seconds from each point to the next (one fewer than the points).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub durations: Option<Vec<f64>>,
    /// Average speed along each segment, m/s, when `durations` is absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed: Option<f64>,
    /// Payload attitude held along the trajectory, roll–pitch–yaw (rad, yaw applied last);
    /// level when absent.
    #[serde(default, skip_serializing_if = "is_level")]
    pub attitude: [f64; 3],
}

impl WaypointsTrajectory {
    /// The times at the points, from 0 (s): the durations, or the segments' lengths over the
    /// speed; `None` when neither is given.
    #[must_use]
    pub fn times(&self) -> Option<Vec<f64>> {
        let durations: Vec<f64> = match (&self.durations, self.speed) {
            (Some(d), _) => d.clone(),
            (None, Some(v)) => self
                .points
                .windows(2)
                .map(|w| {
                    let d: f64 = (0..3).map(|i| (w[1][i] - w[0][i]).powi(2)).sum();
                    d.sqrt() / v
                })
                .collect(),
            (None, None) => return None,
        };
        let mut t = vec![0.0];
        for d in durations {
            t.push(t.last().copied().unwrap_or(0.0) + d);
        }
        Some(t)
    }
}

/// Hold the payload still at `position` for `duration` seconds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HoverTrajectory {
    /// Payload position in I, m.
    pub position: [f64; 3],
    /// s.
    pub duration: f64,
    /// Payload attitude held along the trajectory, roll–pitch–yaw (rad, yaw applied last);
    /// level when absent. It is reached during the transfer and left during the landing.
    #[serde(default, skip_serializing_if = "is_level")]
    pub attitude: [f64; 3],
}

/// (31) `[r cos(2πt/T), r sin(2πt/T), h]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CircleTrajectory {
    /// r, m.
    pub radius: f64,
    /// T, s.
    pub period: f64,
    /// h, m.
    pub height: f64,
    /// Number of periods flown.
    pub periods: f64,
    /// Payload attitude held along the trajectory, roll–pitch–yaw (rad, yaw applied last);
    /// level when absent. It is reached during the transfer and left during the landing.
    #[serde(default, skip_serializing_if = "is_level")]
    pub attitude: [f64; 3],
}

/// (32) `[A_x (1 − cos(2πt/T)), A_y sin(4πt/T), h]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LissajousTrajectory {
    /// A_x, m.
    pub ax: f64,
    /// A_y, m.
    pub ay: f64,
    /// T, s.
    pub period: f64,
    /// h, m.
    pub height: f64,
    /// Number of periods flown.
    pub periods: f64,
    /// Payload attitude held along the trajectory, roll–pitch–yaw (rad, yaw applied last);
    /// level when absent. It is reached during the transfer and left during the landing.
    #[serde(default, skip_serializing_if = "is_level")]
    pub attitude: [f64; 3],
}

fn is_level(attitude: &[f64; 3]) -> bool {
    *attitude == [0.0; 3]
}

impl Trajectory {
    /// The payload attitude held along the trajectory, roll–pitch–yaw (rad).
    #[must_use]
    pub fn attitude(&self) -> [f64; 3] {
        match self {
            Trajectory::Hover(t) => t.attitude,
            Trajectory::Circle(t) => t.attitude,
            Trajectory::Lissajous(t) => t.attitude,
            Trajectory::Waypoints(t) => t.attitude,
        }
    }

    /// The `kind` written in the scenario file.
    #[must_use]
    pub fn kind(&self) -> &'static str {
        match self {
            Trajectory::Hover(_) => "hover",
            Trajectory::Circle(_) => "circle",
            Trajectory::Lissajous(_) => "lissajous",
            Trajectory::Waypoints(_) => "waypoints",
        }
    }
}

/// The phases of a flight, in order (DESIGN: rest, take-off, calibrate, lift, transfer, fly,
/// land). Durations in s, speeds in m/s.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Phases {
    /// How far below taut each robot starts, m: robot k starts at rest `l_k − start_slack`
    /// above its attach point, its rotors holding its own weight, its cable slack.
    pub start_slack: f64,
    /// Time on the ground before the robots take off, s.
    pub rest: f64,
    /// Climb speed of the robots until their cables are taut, m/s.
    pub takeoff_speed: f64,
    /// Time spent with taut cables and the payload on the ground, to calibrate d_k0, s.
    pub calibration: f64,
    /// Duration of the lift from the ground to the trajectory's height, s.
    pub lift: f64,
    /// Duration of the transfer to the trajectory's start, s.
    pub transfer: f64,
    /// Whether the flight ends with a landing.
    pub land: bool,
    /// Duration of the descent to the ground, s.
    pub landing: f64,
}

fn default_true() -> bool {
    true
}

fn default_gust_time() -> f64 {
    1.0
}

//! The tuning of the on-board filters: the cable EKF (27)–(30), the payload pose (18)–(20) and
//! the payload ESKF (21)–(24).

/// What the robots' on-board filters assume: their tuning, not the truth.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct Estimation {
    /// How each agent computes the payload's pose from the shared attach points.
    #[cfg_attr(feature = "serde", serde(default))]
    pub pose: PoseMethodSpec,
    #[cfg_attr(feature = "serde", serde(default))]
    pub cable: CableFilter,
    #[cfg_attr(feature = "serde", serde(default))]
    pub payload: PayloadFilter,
    /// Whether each robot watches its rotors for one that gives less thrust than its speed
    /// says (`estimation::rotors`), allocates on what it gives and asks the team to land when
    /// it can no longer hold its yaw.
    #[cfg_attr(feature = "serde", serde(default = "watch_rotors"))]
    pub rotor_monitor: bool,
}

#[cfg(feature = "serde")]
fn watch_rotors() -> bool {
    true
}

impl Default for Estimation {
    fn default() -> Self {
        Self {
            pose: PoseMethodSpec::default(),
            cable: CableFilter::default(),
            payload: PayloadFilter::default(),
            rotor_monitor: true,
        }
    }
}

/// The payload pose from attach points: (18)–(20) or the Procrustes fit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "lowercase"))]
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

#[cfg(feature = "serde")]
impl serde::Serialize for Tuning {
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

#[cfg(feature = "serde")]
impl<'de> serde::Deserialize<'de> for Tuning {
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
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields, default))]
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
    /// With `process_noise = "auto"`: whether the density adapts to the innovations in flight
    /// (else it keeps the value derived from the team, the cable's length and the payload's
    /// fastest pendulum mode, as a fixed tuning would).
    pub adapt: bool,
    /// Whether a filter whose gate refuses a run of detections that agree with each other
    /// takes its covariance to be wrong, inflates it and fuses them (see
    /// `estimation::cable::RECOVERY_FRAMES`).
    pub recover: bool,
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
            adapt: true,
            recover: true,
        }
    }
}

/// How the payload ESKF predicts the payload's motion between measurements.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum PayloadModel {
    /// (22) as in the paper: constant linear and angular velocity.
    ConstantVelocity,
    /// The acceleration the robot's own payload controller commands, `F/m_L − g e3` and
    /// `J_L⁻¹ (M − Ω × J_L Ω)`: every robot knows the wrench the team is asked for.
    #[default]
    Commanded,
}

/// The payload ESKF (21)–(24) of every robot.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields, default))]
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
    /// Whether the filter carries the robots' VIO drift: the pose measurement's bias and the
    /// mean heading error as random walks grown from the assumed drift (else both stay 0 and
    /// the drift is left to the pose measurement's white noise, as in the paper).
    pub drift_states: bool,
    /// Whether each robot estimates the payload's vertical disturbance, the vertical
    /// acceleration no command explains (its weight other than believed: a mass error, a
    /// pick-up, a spill), from the filter's velocity averaged over four of the vertical loop's
    /// time constants, and the payload controller cancels it (and the team counts the weight
    /// it measures when it decides to land for robots lost). Off by default: it halves the
    /// tracking error of a payload 25 % off its believed mass, but raises the roll and pitch
    /// errors of a nominal flight by 5–12 % and, in `lissajous-real`, where it cancels the
    /// downwash's load on the payload too, asks one flight in twenty for more thrust than the
    /// rotors give.
    pub disturbance: bool,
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
            drift_states: true,
            disturbance: false,
        }
    }
}

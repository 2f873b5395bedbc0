//! The on-board stack of one robot, and the messages robots exchange.
//!
//! An [`Agent`] is built from what its robot is told, an [`AgentConfig`] (its airframe, the
//! cables, the attach points, the payload, gains, tuning and the noise it assumes of its
//! sensors; a simulated flight makes it from the scenario and its `[belief]`), and afterwards
//! sees only what its robot could see:
//! [`ImuReading`]s and [`Detection`]s of its own sensors, and the [`Message`]s other robots
//! send it. Its methods take nothing else, so no agent can read the plant's state. The one
//! exception is explicit: [`Agent::control`] accepts an [`Oracle`], the true state the
//! simulator offers when a scenario says `state = "truth"`, for developing controllers apart
//! from estimation; with `state = "estimated"` the world passes none.
//!
//! Each control step the agent
//! 1. moves its mission on (take-off until its cable is taut, calibration once every robot
//!    reports a taut cable, lift, transfer, the trajectory, landing);
//! 2. fuses its own attach point and those received into its payload ESKF (after the
//!    calibration of its VIO offset d_k0, EQUATIONS (17)), and tells from it how far the
//!    payload's acceleration departs from the last command (`estimation::unrealized`);
//! 3. runs the payload controller (6)–(8), the allocation (9)–(10), its cable controller
//!    (11)–(16), its attitude controller (13) and its rotor mixer;
//! 4. returns its rotor speeds and the message for the others: its time stamp, whether its
//!    cable is taut, and its attach point in I with covariance.
//!
//! The cable EKF runs its process update on every IMU reading and fuses detections as they
//! arrive, at their exposure time.

mod config;
mod cooperative;
mod inputs;
mod mission;
mod setdown;
mod taut;
mod team_control;

pub use config::{AgentConfig, AssumedNoise, AssumedPayload};
use cooperative::CooperativeEstimate;
pub(crate) use mission::climb_profile;
pub use mission::{
    planned_duration, trajectory_duration, Mission, Phase, PlannedReference, Task,
    EMERGENCY_TOUCHDOWN, SETDOWN_CREEP,
};
use setdown::{Found, SetDown, GROUND_NEAR};
use taut::{TautWatch, TAUT_SHARE};
use team_control::TeamControl;

use nalgebra::{Matrix3, Matrix6, Rotation3, UnitQuaternion, Vector3};

use crate::config::{Camera, Drag, Estimation, Gains, PayloadModel, Robot, StateSource};
use crate::control::mixer::Mixer;
use crate::control::robot::{attitude_for_thrust, attitude_moment, position_thrust, CableState};
use crate::control::FlatOutput;
use crate::error::{Error, Result};
use crate::estimation::cable::payload_mode_frequency;
use crate::estimation::rotors::RotorMonitor;
use crate::estimation::{
    attach_point_from_pixel, passes_range_gate, AttachMeasurement, CableEkf, CableInput,
    PayloadEskf, PayloadState, UnrealizedAcceleration, Update, VioOffset,
};
use crate::math::hat;
pub use inputs::{Detection, ImuReading, Input};

/// What one control step gives: the rotor speeds for the robot's speed controllers and the
/// message for the other robots.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Command {
    /// Rotor speed commands, rad/s (the X layout's order, see `control::mixer::YAW_SIGN`): within
    /// the rotors' speed range in flight, all zero once the robot has set itself down (rotors
    /// stopped).
    pub rotor_speeds: [f64; 4],
    /// What the robot tells the others.
    pub message: Message,
}

/// What one control step expects of the interval it starts, for the filters: their inputs
/// until the next step.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Expectation {
    /// The attach point's acceleration plus g e3 (the cable EKF's input): the command's a_k,c
    /// of (16) and the payload's unrealized acceleration.
    attach: Vector3<f64>,
    /// The payload's linear (m/s², I) and angular (rad/s², L) acceleration, the payload
    /// filter's input with the `commanded` model (zero with the constant-velocity model).
    payload: (Vector3<f64>, Vector3<f64>),
}

/// What the position or payload and cable controllers ask of the robot's attitude loop in one
/// control step.
#[derive(Debug, Clone, Copy, PartialEq)]
struct ThrustCommand {
    /// The thrust vector u, N in I.
    thrust: Vector3<f64>,
    /// In the payload phases, the feed-forward part of u̇ and ü from the trajectory (N/s,
    /// N/s², I): what Ω_des and Ω̇_des in (13) follow. `None` in the hover phases.
    rates: Option<(Vector3<f64>, Vector3<f64>)>,
}

/// What a robot tells the others, every control step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Message {
    /// The sender's index.
    pub robot: usize,
    /// The sender's clock when it was sent, s.
    pub stamp: f64,
    /// When the sender's cable became taut (its clock, s): its take-off is over. The team's
    /// calibration starts at the latest of these, a time every robot computes alike.
    pub taut_since: Option<f64>,
    /// The sender's attach point in I, once it has calibrated its VIO offset.
    pub attach: Option<SharedPoint>,
    /// Whether the sender saw its own tag in its last few camera frames: its attach point is
    /// measured, not the one the payload estimate implies (a robot without its tag flies on
    /// that estimate only while others that see theirs feed it).
    pub sees_tag: bool,
    /// Whether the sender is landing the payload early (a robot lost, a rotor weak): the
    /// others land with it.
    pub landing: bool,
}

/// A robot's attach point in I as it tells the others.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SharedPoint {
    /// `x_k + l ξ`, m, and its covariance, m².
    pub position: Vector3<f64>,
    pub position_covariance: Matrix3<f64>,
    /// `ẋ_k + l ξ̇`, m/s, and its covariance, (m/s)².
    pub velocity: Vector3<f64>,
    pub velocity_covariance: Matrix3<f64>,
    /// The cable EKF's share of those covariances, `l² P_ξ` and `l² P_ξ̇`: errors that change
    /// only when the sender's camera sees its tag (the rest, the VIO's noise, is white).
    pub cable_position_covariance: Matrix3<f64>,
    pub cable_velocity_covariance: Matrix3<f64>,
}

/// The true state of one robot's world, offered by the simulator when the scenario's controllers
/// read the truth (`state = "truth"`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Oracle {
    /// The robot: position (m, I), velocity (m/s, I), attitude, angular velocity (rad/s,
    /// body).
    pub position: Vector3<f64>,
    pub velocity: Vector3<f64>,
    pub attitude: Rotation3<f64>,
    pub angular_velocity: Vector3<f64>,
    /// Its cable.
    pub cable: CableState,
    /// The payload.
    pub payload: PayloadState,
}

/// Options that change the controllers, for measuring what each choice is worth.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct AgentOptions {
    /// ξ̇_des and ω̇_des fed forward from the trajectory's jerk and snap (else zero).
    pub cable_feedforward: bool,
    /// Ω_des and Ω̇_des in (13) from the trajectory's feed-forward of the thrust vector's rates
    /// (the flatness of the thrust direction, in the payload phases; else zero).
    pub attitude_rate_feedforward: bool,
    /// Ω̇_L in (16) from the payload controller's moment (else the desired one).
    pub implied_payload_alpha: bool,
}

impl Default for AgentOptions {
    fn default() -> Self {
        Self {
            cable_feedforward: true,
            attitude_rate_feedforward: true,
            implied_payload_alpha: false,
        }
    }
}

/// What an agent believes, for logs and analysis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimates {
    /// Its cable's direction ξ and rate ξ̇ (I).
    pub cable_direction: Vector3<f64>,
    pub cable_rate: Vector3<f64>,
    /// The payload, once its filter runs (after the calibration).
    pub payload: Option<PayloadState>,
    /// Its VIO offset d_k0, once calibrated.
    pub offset: Option<Vector3<f64>>,
    pub phase: Phase,
}

/// What became of the detections an agent received.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct DetectionCounts {
    /// Fused by the cable EKF.
    pub applied: usize,
    /// Outside the Mahalanobis gate.
    pub gated: usize,
    /// Failed the range check, or no attach point solves (26).
    pub invalid: usize,
    /// Older than the EKF's history.
    pub too_old: usize,
    /// Of the fused: taken after a run of refused ones, with the covariance inflated
    /// (`estimation::cable::RECOVERY_FRAMES`).
    pub recovered: usize,
}

/// The share of one robot's part of the payload's support (g/n of vertical acceleration) whose
/// loss, after a peer falls silent, shows the peer lost rather than its link: a quarter. The
/// unrealized acceleration settles near half the lost share (the feedback of the rest takes up
/// the other half, measured on hexagon6), and in flight without a fault it stays within a
/// tenth of g/6.
const SUPPORT_LOST: f64 = 0.25;

/// Without an accepted detection for this long in flight, the robot takes its cable from the
/// payload estimate the team shares (or, before there is one, lands as the real robots do), s.
const TAG_TIMEOUT: f64 = 1.0;

/// Camera frames without an accepted detection after which a robot whose payload filter runs
/// treats its tag as lost and takes its cable from the payload estimate: three frames is a
/// tenth of a second at 30 Hz, about the cable's swing over a tenth of its period, and no
/// gated outlier or single missed frame counts as a loss.
pub const BLIND_FRAMES: f64 = 3.0;

/// 1σ on the rate of a detected attach point beyond its pixels' share (the difference of two
/// frames stands for the rate at the later one), m/s.
const RATE_FLOOR: f64 = 0.02;

/// The on-board stack of one robot.
#[derive(Debug, Clone)]
pub struct Agent {
    id: usize,
    robot: Robot,
    gravity: f64,
    /// The robot's share of the payload's weight, N.
    share: f64,
    gains: Gains,
    estimation: Estimation,
    noise: AssumedNoise,
    camera_period: f64,
    oracle_mode: bool,
    options: AgentOptions,
    mission: Mission,
    cable: CableEkf,
    /// The payload from the team's attach points, from the lift on.
    payload: CooperativeEstimate,
    /// The VIO offset d_k0 (17): its samples, and the offset once fixed at the lift.
    offset: VioOffset,
    imu: Option<ImuReading>,
    /// The last accepted detection: stamp, p^B, covariance.
    last_detection: Option<(f64, Vector3<f64>, Matrix3<f64>)>,
    /// When its cable became taut in the take-off.
    taut: TautWatch,
    /// Hold position of the hover phases, in the agent's navigation frame.
    hold: Option<Vector3<f64>>,
    /// Its set-down beside the landed payload, from the set-down on: its cable no longer
    /// carries the payload, and its filters stop.
    setdown: Option<SetDown>,
    /// The set-down's duration, s, and the slack it keeps its cable at (the start's), m.
    setdown_time: f64,
    start_slack: f64,
    /// What the last control step expects of the interval it started: the filters' inputs.
    expected: Expectation,
    /// The payload's acceleration beyond its command, from the payload filter.
    unrealized: UnrealizedAcceleration,
    /// The payload's disturbance, the acceleration no command explains, of which the payload
    /// controller cancels the vertical part (when the filter tuning asks for it): the same
    /// estimate as `unrealized` against the whole command, averaged over four of the payload's
    /// vertical loop's time constants.
    disturbance: Option<UnrealizedAcceleration>,
    received: Vec<Option<Message>>,
    counts: DetectionCounts,
    /// Its share of the team's control in the payload phases.
    team: TeamControl,
    mixer: Mixer,
    /// The watch on its own rotors.
    rotors: RotorMonitor,
    /// Its VIO's height while it rested before its take-off, m: where the ground is in its own
    /// frame when it sets itself down.
    rest_vio_z: Option<f64>,
    last_time: f64,
    control_dt: f64,
    /// When the robot started to land early for want of detections (its clock, s).
    lost_tag_at: Option<f64>,
    /// Since when the robot has flown without its tag on the payload estimate (its clock, s),
    /// and when it last fused the cable that estimate implies.
    blind_since: Option<f64>,
    last_implied: f64,
    /// Which peers have been silent for longer than [`PEER_LOST_TIMEOUTS`] timeouts, and the
    /// payload's unrealized vertical acceleration when each peer was last heard (m/s²).
    silent: Vec<bool>,
    heard_support: Vec<f64>,
    /// When the robot decided to land the payload early for robots lost (its clock, s) and
    /// the share of its maximum thrust the team left would need to hover.
    landing_early: Option<(f64, f64)>,
    /// What the robot has noticed of faults, in order: when (its clock, s) and what.
    noticed: Vec<(f64, Noticed)>,
    /// The thrust ‖u‖ the controllers asked for at the last control step, N.
    thrust_demand: f64,
}

/// What a robot notices of a fault from its own sensors and messages.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Noticed {
    /// No accepted detection of its tag for [`BLIND_FRAMES`] frames: it flies its cable on the
    /// payload estimate.
    TagLost,
    /// Its tag seen again after a loss.
    TagBack,
    /// No message from robot `j` (index from 0) for [`PEER_LOST_TIMEOUTS`] of the payload
    /// filter's message timeouts.
    PeerSilent(usize),
    /// Robot `j`'s messages again.
    PeerBack(usize),
    /// Its rotor `i` (0–3) gives less thrust than its speed says (`estimation::rotors`): the
    /// mixer allocates on what it gives, and the team lands if the robot cannot hold its yaw.
    RotorWeak(usize),
}

/// A peer silent for this many of the payload filter's message timeouts in the payload phases
/// is taken as lost, and the team's wrench shared among the others (if they can apply every
/// wrench without it): at the 250 Hz control rate, 60 % message loss gives a link a silence of
/// 0.2 s with a chance of 10⁻¹¹ per window (none in a flight), while a robot that has fallen off
/// its cable must be left out before the payload sags far on the cables that are left. At 90 %
/// loss the chance is 5·10⁻³ per window, a few false losses per link in a 30 s flight: such a
/// network is taken for lost robots now and then (and the robots taken back when heard).
pub const PEER_LOST_TIMEOUTS: f64 = 2.0;

/// After losing robots, the team lands the payload early when any robot left would need more
/// than this share of its maximum thrust to hover with its part of the payload: the share
/// above which the plan check refuses a trajectory (`safety.max_thrust_fraction`'s default).
/// A team that needs more than that to hover has no thrust left for any trajectory; below it,
/// it flies on (the feasibility of the rest of the plan is not re-checked on board).
pub const LOST_HOVER_LIMIT: f64 = 0.97;

/// How many notices a robot keeps (the first of a flight; later ones are dropped, so that no
/// step allocates).
const MAX_NOTICES: usize = 64;

/// The navigation state of the robot itself.
#[derive(Debug, Clone, Copy)]
struct Own {
    position: Vector3<f64>,
    velocity: Vector3<f64>,
    attitude: Rotation3<f64>,
    angular_velocity: Vector3<f64>,
}

impl Agent {
    /// The stack of the robot `config` describes. It reads what the robot is told only
    /// (parameters, gains, filter tuning and the noise it assumes), never a state and never
    /// the world's parameters. Refused (`InvalidInput`) when the configuration is not that of
    /// one robot of a team ([`AgentConfig::check`]) or a filter refuses its tuning.
    pub fn new(config: &AgentConfig, options: AgentOptions) -> Result<Self> {
        config.check()?;
        let id = config.id;
        let robot = config.robot.clone();
        let n = config.team_size();
        let rho = config.attach_points.clone();
        let imu_dt = 1.0 / config.imu_rate;
        let gravity = config.gravity;
        let payload = &config.payload;
        let mut cable = CableEkf::new(
            robot.mass,
            robot.cable_length,
            &config.estimation.cable,
            imu_dt,
        )?;
        // The payload's fastest pendulum mode, which the cable EKF's gain must follow (it is
        // in no a_k,c), and how well one detection tells the cable's direction: the pixel
        // noise over the focal length (rad per px at the image's centre) and the floor over l.
        let mode = payload_mode_frequency(
            payload.mass,
            payload.inertia[(2, 2)],
            &rho,
            &config.cable_lengths,
            gravity,
        );
        let focal = robot.camera.fx.min(robot.camera.fy);
        let sigma_direction = (config.noise.pixel / focal)
            .hypot(config.estimation.cable.position_floor / robot.cable_length);
        cable.follow_mode(mode, sigma_direction, 1.0 / robot.camera.frame_rate)?;
        let unrealized = UnrealizedAcceleration::for_mode(mode)?;
        // Averaged over four of the payload's vertical position loop's time constants, 1/√K_p,z
        // (1.6 s at the paper's gains): a change of weight is taken up within a few seconds,
        // and the noise of a velocity's difference between control steps, averaged over four
        // hundred of them, leaves the attitude tracking as it was (over one time constant, the
        // cables' share of that noise raised the roll and pitch errors by half).
        let disturbance = if config.estimation.payload.disturbance {
            Some(UnrealizedAcceleration::new(
                4.0 / config.gains.payload.kp[2].sqrt(),
            )?)
        } else {
            None
        };
        let share = payload.mass * gravity / n as f64;
        Ok(Self {
            id,
            cable,
            mixer: Mixer::new(&robot),
            rotors: RotorMonitor::new(&robot),
            rest_vio_z: None,
            camera_period: 1.0 / robot.camera.frame_rate,
            share,
            gains: config.gains.clone(),
            estimation: config.estimation.clone(),
            noise: config.noise,
            oracle_mode: config.state == StateSource::Truth,
            options,
            mission: Mission::new(&config.phases, &config.trajectory),
            team: TeamControl::new(
                id,
                &robot,
                &rho,
                payload.mass,
                payload.inertia,
                payload.drag,
                &config.gains,
                gravity,
                config.control_rate,
            )?,
            payload: CooperativeEstimate::new(
                id,
                &rho,
                &config.camera_rates,
                config.control_rate,
                &config.estimation,
                config.noise,
            ),
            offset: VioOffset::new(),
            imu: None,
            last_detection: None,
            taut: TautWatch::new(robot.mass, gravity, share, 1.0 / config.control_rate),
            hold: None,
            setdown: None,
            setdown_time: config.phases.setdown,
            start_slack: config.phases.start_slack,
            expected: Expectation {
                attach: Vector3::z() * gravity,
                payload: (Vector3::zeros(), Vector3::zeros()),
            },
            unrealized,
            disturbance,
            received: vec![None; n],
            counts: DetectionCounts::default(),
            last_time: 0.0,
            control_dt: 1.0 / config.control_rate,
            lost_tag_at: None,
            blind_since: None,
            last_implied: f64::NEG_INFINITY,
            silent: vec![false; config.attach_points.len()],
            heard_support: vec![0.0; config.attach_points.len()],
            landing_early: None,
            noticed: Vec::with_capacity(MAX_NOTICES),
            thrust_demand: 0.0,
            gravity,
            robot,
        })
    }

    /// The control rate, Hz.
    #[must_use]
    pub fn control_rate(&self) -> f64 {
        1.0 / self.control_dt
    }

    /// The controllers' options.
    #[must_use]
    pub fn options(&self) -> AgentOptions {
        self.options
    }

    /// Changes the controllers' options (before the flight).
    pub fn set_options(&mut self, options: AgentOptions) {
        self.options = options;
    }

    /// The robot's index.
    #[must_use]
    pub fn id(&self) -> usize {
        self.id
    }

    /// The mission's phase.
    #[must_use]
    pub fn phase(&self) -> Phase {
        self.mission.phase()
    }

    /// Whether the robot has begun to set itself down beside the landed payload (its mission
    /// then ends on the ground, rotors stopped, unless it finds none).
    #[must_use]
    pub fn setting_down(&self) -> bool {
        self.setdown.is_some()
    }

    /// Whether the robot has set itself down and found the ground: its rotors are stopped.
    #[must_use]
    pub fn grounded(&self) -> bool {
        self.mission.grounded()
    }

    /// The payload's reference the mission last gave.
    #[must_use]
    pub fn reference(&self) -> &FlatOutput {
        self.mission.reference()
    }

    /// The payload's attitude reference the mission last gave.
    #[must_use]
    pub fn attitude_reference(&self) -> Rotation3<f64> {
        *self.mission.attitude_reference()
    }

    /// The cable EKF.
    #[must_use]
    pub fn cable_filter(&self) -> &CableEkf {
        &self.cable
    }

    /// The payload ESKF, once running.
    #[must_use]
    pub fn payload_filter(&self) -> Option<&PayloadEskf> {
        self.payload.filter()
    }

    /// The payload's unrealized acceleration as the agent estimates it (m/s² in I): what the
    /// cable EKF's input adds to the commanded attach-point acceleration.
    #[must_use]
    pub fn unrealized_acceleration(&self) -> Vector3<f64> {
        self.unrealized.value()
    }

    /// What the agent believes now.
    #[must_use]
    pub fn estimates(&self) -> Estimates {
        Estimates {
            cable_direction: self.cable.direction(),
            cable_rate: self.cable.direction_rate(),
            payload: self.payload.state().copied(),
            offset: self.offset.offset(),
            phase: self.mission.phase(),
        }
    }

    /// When the robot began to land early because it had not seen its tag for a second (its
    /// clock, s), if it did.
    #[must_use]
    pub fn lost_tag_at(&self) -> Option<f64> {
        self.lost_tag_at
    }

    /// When the robot decided to land the payload early, for robots lost, its own weak rotor or
    /// a peer landing early (its clock, s), and the share of its maximum thrust it would need
    /// at hover.
    #[must_use]
    pub fn landing_early(&self) -> Option<(f64, f64)> {
        self.landing_early
    }

    /// The rotor this robot found weak (0–3) and the share of its thrust it gives, as last
    /// measured (`estimation::rotors`).
    #[must_use]
    pub fn weak_rotor(&self) -> Option<(usize, f64)> {
        self.rotors.weak()
    }

    /// What the robot has noticed of faults so far, in order, with when (its clock, s).
    #[must_use]
    pub fn noticed(&self) -> &[(f64, Noticed)] {
        &self.noticed
    }

    /// Since when the robot has flown without its tag, its cable taken from the payload
    /// estimate (its clock, s), if it does now.
    #[must_use]
    pub fn blind_since(&self) -> Option<f64> {
        self.blind_since
    }

    /// Peers silent for [`PEER_LOST_TIMEOUTS`] message timeouts are left out of the team's
    /// allocation (and taken back when they are heard again); each change is noticed.
    fn watch_peers(&mut self, t: f64) {
        let silence = PEER_LOST_TIMEOUTS * self.estimation.payload.message_timeout;
        let (n, id) = (self.received.len(), self.id);
        let mut changed = false;
        for j in (0..n).filter(|&j| j != id) {
            let Some(m) = self.received[j] else {
                continue;
            };
            let silent = t - m.stamp > silence;
            if silent != self.silent[j] {
                self.silent[j] = silent;
                changed = true;
                self.notice(
                    t,
                    if silent {
                        Noticed::PeerSilent(j)
                    } else {
                        Noticed::PeerBack(j)
                    },
                );
            }
        }
        let pending = (0..n).any(|j| self.silent[j] && !self.team.excluded(j));
        if !changed && !pending {
            return;
        }
        // Most of the team silent at once is this robot's own link gone, not most of the team
        // lost: it goes on sharing the wrench with all of them (they fly on, and one robot's
        // radio does not change the team's plan).
        let heard = (0..n).filter(|&i| i != id && !self.silent[i]).count();
        let own_link = 2 * heard < n - 1;
        // A silent robot still pulling its cable (its link down, not the robot) leaves the
        // payload as it was; a lost one takes its share of the payload's support with it, about
        // g/n of the payload's vertical acceleration, which the payload filter sees as
        // acceleration no command explains. It is left out once SUPPORT_LOST of that is missing.
        let sharing = self.team.sharing_count().max(1) as f64;
        let deficit = SUPPORT_LOST * self.gravity / sharing;
        let now = self.unrealized.value().z;
        let mut left_out = false;
        for j in (0..n).filter(|&j| j != id) {
            let unsupported = now - self.heard_support[j] < -deficit;
            let out = self.silent[j] && !own_link && (self.team.excluded(j) || unsupported);
            // Left out only where the others can hold every wrench without it.
            left_out |= self.team.exclude(j, out);
        }
        if left_out && self.landing_early.is_none() {
            // The weight the team has been lifting, as far as it has measured it.
            let unexplained = self.disturbance.as_ref().map_or(0.0, |d| d.value().z);
            let share = self
                .team
                .hover_share(&self.robot, self.gravity, unexplained);
            if share > LOST_HOVER_LIMIT {
                self.landing_early = Some((t, share));
                self.mission.land_in_emergency();
            }
        }
    }

    /// The team lands early when one of its robots does (its messages say so), and a robot
    /// whose rotor is weak asks for it when it can no longer hold its yaw at hover: a rotor
    /// and the one opposite must then give the same thrust for no roll or pitch, and for no
    /// yaw the other pair the same again, so with yaw held the robot has four times its
    /// weakest rotor's thrust at most. It lands when its hover would take more than
    /// [`LOST_HOVER_LIMIT`] of that.
    fn watch_landing(&mut self, t: f64) {
        if self.landing_early.is_some() {
            return;
        }
        let asked = self
            .received
            .iter()
            .enumerate()
            .any(|(j, m)| j != self.id && m.is_some_and(|m| m.landing));
        let weakest = self.rotors.weak().map(|(_, share)| share);
        if !asked && weakest.is_none() {
            return;
        }
        let unexplained = self.disturbance.as_ref().map_or(0.0, |d| d.value().z);
        let hover = self
            .team
            .hover_share(&self.robot, self.gravity, unexplained);
        // At once: the rotor was noticed on a loss that held for ROTOR_CONFIRM, and every tenth
        // of a second more in the air short of thrust costs the landing height and attitude
        // (waiting another 0.1 s doubled the hard touch-downs of a robot at 70 % on circle).
        if asked || weakest.is_some_and(|share| hover > LOST_HOVER_LIMIT * share) {
            self.landing_early = Some((t, hover));
            self.mission.land_in_emergency();
        }
    }

    fn notice(&mut self, t: f64, what: Noticed) {
        if self.noticed.len() < MAX_NOTICES {
            self.noticed.push((t, what));
        }
    }

    /// The cable the payload estimate implies, as a measurement of the attach point in the
    /// body frame: `p^B = R_kᵀ (x_m + R_m ρ_k − x_k)` from the pose the filter expects the
    /// attach points to give (its estimate with the measurement's bias) and the robot's own
    /// position, with the covariance of the pose's error carried to the point (`J P Jᵀ`,
    /// `J = [I, −R_m ρ̂]` on `[δx + δβ_x, δΘ + δβ_Θ]`) and the VIO's noise. `None` while the
    /// payload filter does not run.
    fn implied_attach(&self, own: &Own, stamp: f64) -> Option<AttachMeasurement> {
        let filter = self.payload.filter()?;
        let s = filter.state();
        let bias = filter.measurement_bias();
        let attitude =
            s.attitude * UnitQuaternion::from_scaled_axis(bias.fixed_rows::<3>(3).into_owned());
        let r_m = attitude.to_rotation_matrix().into_inner();
        let rho = self.robot.attach_point;
        let point = s.position + bias.fixed_rows::<3>(0) + r_m * rho;
        let p = filter.covariance();
        // Pose and its bias enter the measured point alike: sum their blocks (and the cross
        // terms) into the 6 × 6 covariance of [δx + δβ_x, δΘ + δβ_Θ].
        let mut pose = Matrix6::zeros();
        for (a, b) in [(0, 0), (0, 12), (12, 0), (12, 12)] {
            pose += p.fixed_view::<6, 6>(a, b);
        }
        let mut j = nalgebra::Matrix3x6::zeros();
        j.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&Matrix3::identity());
        j.fixed_view_mut::<3, 3>(0, 3)
            .copy_from(&(-r_m * hat(&rho)));
        let world = j * pose * j.transpose()
            + Matrix3::identity() * self.noise.vio_position.powi(2)
            + self.position_floor();
        let r_k = own.attitude.matrix();
        let position = r_k.transpose() * (point - own.position);
        let covariance = r_k.transpose() * world * r_k;
        let covariance = (covariance + covariance.transpose()) * 0.5;
        Some(AttachMeasurement {
            stamp,
            position,
            position_covariance: covariance,
            rate: None,
        })
    }

    /// The thrust ‖u‖ its controllers asked for at the last control step, N (the rotors may
    /// give less).
    #[must_use]
    pub fn thrust_demand(&self) -> f64 {
        self.thrust_demand
    }

    /// The attach point this robot would share now (its VIO and cable EKF), once calibrated:
    /// for analysis of the payload filter's measurements.
    #[must_use]
    pub fn shared_point(&self) -> Option<SharedPoint> {
        self.attach_point(&self.own(None)?)
    }

    /// What became of the detections so far.
    #[must_use]
    pub fn detection_counts(&self) -> DetectionCounts {
        DetectionCounts {
            recovered: self.cable.recoveries(),
            ..self.counts
        }
    }

    /// The thrust vector (28) from measured rotor speeds, N in I.
    fn measured_thrust(&self, imu: &ImuReading) -> Vector3<f64> {
        let kf = self.robot.rotor.thrust_coefficient;
        let f: f64 = imu.rotor_speeds.iter().map(|w| kf * w * w).sum();
        imu.vio_attitude * Vector3::z() * f
    }

    /// Feeds one [`Input`]: a control step gives its [`Command`], the others `None`. A robot's
    /// inputs in the order they came, fed to a new agent of the same configuration and options,
    /// give the same commands to the bit.
    pub fn apply(&mut self, input: &Input) -> Result<Option<Command>> {
        match input {
            Input::Imu(reading) => self.on_imu(reading).map(|()| None),
            Input::Detection(detection) => self.on_detection(detection).map(|_| None),
            Input::Message(message) => {
                self.on_message(message);
                Ok(None)
            }
            Input::Control(time) => self.control(*time, None).map(Some),
        }
    }

    /// A reading of the robot's own IMU, VIO and rotor speeds: the cable EKF's process
    /// update (29). Refused when the reading is not finite; `Diverged` when the cable EKF
    /// cannot hold the step (the reading is not kept then).
    pub fn on_imu(&mut self, imu: &ImuReading) -> Result<()> {
        // (29) is the robot's own Newton equation, m ẍ = u − m g e3 + T ξ, and the air's drag
        // on the robot's body is a force on it like the thrust: left out, it is taken for a
        // pull of the cable (a cable-acceleration error of ‖drag‖ / (m l), which grows with the
        // square of the speed). The robot's own drag model (its configuration, at its VIO
        // velocity in still air) is subtracted from the thrust so that `u` is the net
        // non-cable, non-gravity force.
        let input = CableInput {
            thrust: self.measured_thrust(imu) - drag_force(&self.robot.drag, &imu.vio_velocity),
            acceleration: self.expected.attach,
            attitude: imu.vio_attitude.to_rotation_matrix(),
            angular_velocity: imu.gyro,
        };
        if !(imu
            .vio_position
            .iter()
            .chain(&imu.vio_velocity)
            .all(|v| v.is_finite()))
        {
            return Err(Error::InvalidInput(format!(
                "robot {}'s VIO reading at {} s is not finite",
                self.id + 1,
                imu.stamp
            )));
        }
        // Setting down, the robot's cable no longer holds the payload: (29) no longer describes
        // it, and nothing needs its estimate.
        if self.setdown.is_none() {
            self.cable.predict(imu.stamp, &input)?;
        }
        // Its rotors are watched while it flies the payload, clear of the ground.
        let flying = self.estimation.rotor_monitor
            && matches!(
                self.mission.phase(),
                Phase::Lift | Phase::Transfer | Phase::Fly | Phase::Land
            );
        if self.mission.phase() == Phase::Rest {
            self.rest_vio_z = Some(imu.vio_position.z);
        }
        if !flying {
            self.rotors.pause();
        } else if let Some(rotor) = self
            .rotors
            .update(imu.stamp, &imu.gyro, &imu.rotor_speeds)?
        {
            self.notice(imu.stamp, Noticed::RotorWeak(rotor));
        }
        let mut effectiveness = [1.0; 4];
        if let Some((rotor, share)) = self.rotors.weak() {
            effectiveness[rotor] = share;
        }
        self.mixer.set_effectiveness(effectiveness);
        self.imu = Some(*imu);
        Ok(())
    }

    /// A tag detection of the robot's camera, delivered after its processing latency. Returns
    /// what the cable EKF made of it (`Rejected` also for the range gate and for pixels
    /// without a valid attach point). `Diverged` when the cable EKF cannot hold the update.
    pub fn on_detection(&mut self, detection: &Detection) -> Result<Update> {
        if self.setdown.is_some() {
            // Its cable no longer estimated (see `on_imu`): neither fused nor counted.
            return Ok(Update::Rejected { nis: f64::NAN });
        }
        let outcome = self.fuse_detection(detection)?;
        match outcome {
            Update::Applied { .. } => self.counts.applied += 1,
            Update::Rejected { nis } if nis.is_nan() => self.counts.invalid += 1,
            Update::Rejected { .. } | Update::Singular => self.counts.gated += 1,
            Update::TooOld => self.counts.too_old += 1,
        }
        Ok(outcome)
    }

    fn fuse_detection(&mut self, detection: &Detection) -> Result<Update> {
        let camera = &self.robot.camera;
        let length = self.robot.cable_length;
        // The real robots' check: the range read from the tag's size must put the tag on the
        // cable's sphere.
        if !passes_range_gate(
            camera,
            detection.pixel,
            detection.range,
            length,
            self.estimation.cable.range_gate,
        ) {
            return Ok(Update::Rejected { nis: f64::NAN });
        }
        let Some(p) = attach_point_from_pixel(camera, detection.pixel, length) else {
            return Ok(Update::Rejected { nis: f64::NAN });
        };
        let cov = self.detection_covariance(camera, detection.pixel, &p);
        // ṗ^B of (30) from this detection and the previous one. Body-frame points are first
        // turned into I with the attitudes at their exposures, so that the robot's own rotation
        // between the frames does not pass for cable motion; the rate at this exposure is then
        // `R_iᵀ (R_i p_i − R_j p_j)/Δt − Ω_i × p_i`, whose rotation term (30) models exactly.
        let now = self.cable.input_at(detection.stamp);
        let rate = match (
            self.last_detection,
            self.estimation.cable.rate_measurement,
            now,
        ) {
            (Some((stamp, previous, previous_cov)), true, Some(now))
                if detection.stamp - stamp > 0.0
                    && detection.stamp - stamp < 1.5 * self.camera_period =>
            {
                self.cable.input_at(stamp).map(|then| {
                    let dt = detection.stamp - stamp;
                    let turn = (now.attitude.inverse() * then.attitude).into_inner();
                    let omega = hat(&now.angular_velocity);
                    let value = (p - turn * previous) / dt - omega * p;
                    let a = Matrix3::identity() / dt - omega;
                    let b = turn / dt;
                    let pixel_cov = cov - self.position_floor();
                    let previous_pixel = previous_cov - self.position_floor();
                    let floor = Matrix3::identity() * (RATE_FLOOR * RATE_FLOOR);
                    (
                        value,
                        a * pixel_cov * a.transpose() + b * previous_pixel * b.transpose() + floor,
                        pixel_cov * a.transpose(),
                    )
                })
            }
            _ => None,
        };
        let outcome = self.cable.update(&AttachMeasurement {
            stamp: detection.stamp,
            position: p,
            position_covariance: cov,
            rate,
        })?;
        if outcome.applied() {
            self.last_detection = Some((detection.stamp, p, cov));
        }
        Ok(outcome)
    }

    fn position_floor(&self) -> Matrix3<f64> {
        let f = self.estimation.cable.position_floor;
        Matrix3::identity() * (f * f)
    }

    /// Covariance of p^B from the pixel noise (through the Jacobian of (25)–(26), by central
    /// differences: the bearing of a fisheye has no closed form) plus the floor.
    fn detection_covariance(
        &self,
        camera: &Camera,
        pixel: [f64; 2],
        p: &Vector3<f64>,
    ) -> Matrix3<f64> {
        let h = 0.5;
        let length = self.robot.cable_length;
        let sigma = self.noise.pixel;
        let mut cov = self.position_floor();
        for axis in 0..2 {
            let (mut plus, mut minus) = (pixel, pixel);
            plus[axis] += h;
            minus[axis] -= h;
            let column = match (
                attach_point_from_pixel(camera, plus, length),
                attach_point_from_pixel(camera, minus, length),
            ) {
                (Some(a), Some(b)) => (a - b) / (2.0 * h),
                // At the edge of the cable's sphere: the one-sided difference.
                (Some(a), None) => (a - p) / h,
                (None, Some(b)) => (p - b) / h,
                (None, None) => Vector3::zeros(),
            };
            cov += column * column.transpose() * (sigma * sigma);
        }
        cov
    }

    /// A message from another robot, delivered by the network.
    pub fn on_message(&mut self, message: &Message) {
        if !message_is_finite(message) {
            return;
        }
        if let Some(slot) = self.received.get_mut(message.robot) {
            match slot {
                Some(old) if old.stamp >= message.stamp => {}
                _ => {
                    *slot = Some(*message);
                    self.heard_support[message.robot] = self.unrealized.value().z;
                }
            }
        }
    }

    fn own(&self, oracle: Option<&Oracle>) -> Option<Own> {
        if let Some(o) = oracle {
            return Some(Own {
                position: o.position,
                velocity: o.velocity,
                attitude: o.attitude,
                angular_velocity: o.angular_velocity,
            });
        }
        let imu = self.imu.as_ref()?;
        Some(Own {
            position: imu.vio_position + self.offset.offset().unwrap_or_else(Vector3::zeros),
            velocity: imu.vio_velocity,
            attitude: imu.vio_attitude.to_rotation_matrix(),
            angular_velocity: imu.gyro,
        })
    }

    /// One control step at `t` (s, the robot's clock): the rotor speeds to command and the
    /// message to send. `oracle` is the true state when the robot's configuration says its
    /// controllers read the truth (see the module documentation), else `None`.
    pub fn control(&mut self, t: f64, oracle: Option<&Oracle>) -> Result<Command> {
        if self.oracle_mode && oracle.is_none() {
            return Err(Error::InvalidInput(
                "this scenario's controllers read the true state (state = \"truth\"): pass the \
                 oracle"
                    .into(),
            ));
        }
        let oracle = if self.oracle_mode { oracle } else { None };
        // What the robot's own sensors say drives its estimation in both modes; the controllers
        // read the truth instead when the scenario says so, so that the filters' consistency
        // can be compared across modes.
        let (Some(sensed), Some(own)) = (self.own(None), self.own(oracle)) else {
            // No reading yet: hold the rotors at hover.
            let speeds = self
                .mixer
                .speeds(self.robot.mass * self.gravity, &Vector3::zeros());
            return Ok(Command {
                rotor_speeds: speeds,
                message: self.message(t, None),
            });
        };
        self.last_time = t;
        self.watch_tension(&own);
        // The team's calibration starts when the last cable became taut.
        let calibration_start = self
            .received
            .iter()
            .enumerate()
            .map(|(j, m)| {
                if j == self.id {
                    self.taut.since()
                } else {
                    m.and_then(|m| m.taut_since)
                }
            })
            .try_fold(f64::NEG_INFINITY, |latest, since| {
                since.map(|s| latest.max(s))
            });
        let lost = self
            .last_detection
            .is_none_or(|(stamp, _, _)| t - stamp > TAG_TIMEOUT);
        // Without its tag for a few frames while the payload filter runs, the robot flies its
        // cable on the payload estimate instead of landing alone (which would drop its corner
        // of the payload): at each camera period it fuses the cable that estimate implies.
        let unseen = self.last_detection.is_none_or(|(stamp, _, _)| {
            t - stamp > BLIND_FRAMES * self.camera_period + self.robot.camera.latency
        });
        // The estimate is fed while at least two others send attach points they measured (with
        // this robot's implied one, the three a pose needs).
        let timeout = self.estimation.payload.message_timeout;
        let seeing = self
            .received
            .iter()
            .enumerate()
            .filter(|(j, m)| {
                *j != self.id
                    && m.is_some_and(|m| m.sees_tag && m.attach.is_some() && t - m.stamp <= timeout)
            })
            .count();
        let payload_phase = self.payload.filter().is_some()
            && matches!(
                self.mission.phase(),
                Phase::Lift | Phase::Transfer | Phase::Fly | Phase::Land
            );
        if payload_phase {
            self.watch_peers(t);
            self.watch_landing(t);
        }
        let carried = oracle.is_none() && payload_phase && seeing >= 2;
        if unseen && carried {
            if self.blind_since.is_none() {
                self.blind_since = Some(t);
                self.notice(t, Noticed::TagLost);
            }
            if t - self.last_implied >= self.camera_period - 1e-9 {
                self.last_implied = t;
                if let Some(m) = self.implied_attach(&own, self.cable.time()) {
                    self.cable.update(&m)?;
                }
            }
        } else if self.blind_since.take().is_some() {
            // Its tag back, or the estimate no longer fed by others that see theirs (then the
            // tag's timeout below lands it, as a team blind together must).
            if !unseen {
                self.notice(t, Noticed::TagBack);
            }
        }
        let before = self.mission.phase();
        let abort = (lost && oracle.is_none() && self.blind_since.is_none())
            || self.landing_early.is_some();
        if self.mission.advance(t, calibration_start, abort) {
            if abort
                && self.landing_early.is_none()
                && before <= Phase::Fly
                && self.mission.phase() == Phase::Land
            {
                self.lost_tag_at.get_or_insert(t);
            }
            self.on_phase(&own, oracle)?;
        }
        if self.mission.phase() == Phase::Calibration {
            self.offset.sample(
                &self.robot.attach_point,
                &sensed.position,
                &self.cable.direction(),
                self.robot.cable_length,
            )?;
        }
        // The cable EKF's process noise adapts while (29) describes the cable: taut, from the
        // calibration until the landing (where the payload touches down and the cable slackens).
        let phase = self.mission.phase();
        self.cable.set_adapting(
            self.estimation.cable.adapt
                && self.taut.since().is_some()
                && phase >= Phase::Calibration
                && phase < Phase::Land,
        );
        if self.payload.state().is_some() && self.setdown.is_none() {
            let own_point = self.own_point(&sensed);
            let step = self
                .payload
                .step(t, own_point, &self.received, &self.expected.payload)?;
            if let Some(estimate) = step {
                self.unrealized.update(t, &estimate.velocity)?;
                if let Some(d) = &mut self.disturbance {
                    d.update(t, &estimate.velocity)?;
                }
            }
        }
        let (thrust, expected) = match self.mission.task(t) {
            Task::Stopped => {
                // On the ground: the rotors stop (a command of zero disarms a rotor).
                self.thrust_demand = 0.0;
                let attach = self.attach_point(&sensed);
                return Ok(Command {
                    rotor_speeds: [0.0; 4],
                    message: self.message(t, attach),
                });
            }
            Task::SetDown { since } => {
                let setdown = self.setdown.as_mut().expect("set on entering the set-down");
                let mut target = setdown.target(since);
                if setdown.held() {
                    target.position.x = own.position.x;
                    target.position.y = own.position.y;
                    target.velocity.x = 0.0;
                    target.velocity.y = 0.0;
                    target.acceleration.x = 0.0;
                    target.acceleration.y = 0.0;
                }
                let share = setdown.thrust_share(t);
                if let (Some(rest), Some(imu)) = (self.rest_vio_z, &self.imu) {
                    setdown.set_near_ground(imu.vio_position.z - rest < GROUND_NEAR);
                }
                match setdown.found(t, since, own.position.z, own.velocity.z, target.position.z) {
                    Found::Ground => self.mission.finish(t, true),
                    Found::NoGround => {
                        self.hold = Some(own.position);
                        self.mission.finish(t, false);
                    }
                    Found::Nothing => {}
                }
                let expected = Expectation {
                    attach: Vector3::z() * self.gravity,
                    ..self.expected
                };
                let thrust = ThrustCommand {
                    thrust: position_thrust(
                        &self.gains.cable,
                        self.robot.mass,
                        self.gravity,
                        &own.position,
                        &own.velocity,
                        &target,
                    ) * share,
                    rates: None,
                };
                (thrust, expected)
            }
            Task::Hover { climb, since } => {
                // The attach point is held (up to what the cable EKF's noise covers); the
                // payload filter, not yet running or landed, keeps its last input.
                let expected = Expectation {
                    attach: Vector3::z() * self.gravity,
                    ..self.expected
                };
                let thrust = ThrustCommand {
                    thrust: self.hover_thrust(&own, climb, since),
                    rates: None,
                };
                (thrust, expected)
            }
            Task::Payload {
                reference,
                attitude,
            } => {
                let payload = match oracle {
                    Some(o) => o.payload,
                    None => *self
                        .payload
                        .state()
                        .expect("the payload filter starts with the lift"),
                };
                let cable = match oracle {
                    Some(o) => o.cable,
                    None => CableState {
                        direction: self.cable.direction(),
                        angular_velocity: self.cable.angular_velocity(),
                    },
                };
                self.payload_thrust(&payload, &cable, &reference, attitude)
            }
        };
        self.expected = expected;
        let mut thrust = thrust;
        if self.landing_early.is_some() {
            // Short of thrust in an emergency landing, the robot asks at most what its rotors
            // give, along the direction its controllers want (its attitude kept, the magnitude
            // cut): the landing is then judged by how fast the payload touches down.
            let most = self.robot.max_thrust();
            let asked = thrust.thrust.norm();
            if asked > most {
                thrust.thrust *= most / asked;
            }
        }
        self.thrust_demand = thrust.thrust.norm();
        let speeds = self.rotor_speeds(&own, &thrust);
        if !speeds.iter().all(|w| w.is_finite()) {
            return Err(Error::NonFinite {
                body: format!("agent of robot {}", self.id + 1),
                quantity: "rotor command",
                time: t,
            });
        }
        let attach = self.attach_point(&sensed);
        Ok(Command {
            rotor_speeds: speeds,
            message: self.message(t, attach),
        })
    }

    fn message(&self, t: f64, attach: Option<SharedPoint>) -> Message {
        Message {
            robot: self.id,
            stamp: t,
            taut_since: self.taut.since(),
            attach,
            sees_tag: self.last_detection.is_some_and(|(stamp, _, _)| {
                t - stamp <= BLIND_FRAMES * self.camera_period + self.robot.camera.latency
            }),
            landing: self.landing_early.is_some(),
        }
    }

    /// The robot's attach point in I with its velocity and their covariances, once
    /// calibrated: `x_k + l ξ` and `ẋ_k + l ξ̇` from its VIO and its cable EKF.
    fn attach_point(&self, own: &Own) -> Option<SharedPoint> {
        self.offset.offset()?;
        Some(self.own_point(own))
    }

    fn own_point(&self, own: &Own) -> SharedPoint {
        let l = self.robot.cable_length;
        let p = self.cable.covariance();
        let n = &self.noise;
        let cable_position = p.fixed_view::<3, 3>(0, 0) * (l * l);
        let cable_velocity = p.fixed_view::<3, 3>(3, 3) * (l * l);
        SharedPoint {
            position: own.position + self.cable.direction() * l,
            position_covariance: cable_position + Matrix3::identity() * n.vio_position.powi(2),
            velocity: own.velocity + self.cable.direction_rate() * l,
            velocity_covariance: cable_velocity + Matrix3::identity() * n.vio_velocity.powi(2),
            cable_position_covariance: cable_position,
            cable_velocity_covariance: cable_velocity,
        }
    }

    /// The tension the rotors reveal: thrust beyond what the robot's own motion needs.
    fn watch_tension(&mut self, own: &Own) {
        let Some(imu) = &self.imu else { return };
        let thrust = self.measured_thrust(imu);
        let taking_off = self.mission.phase() == Phase::Takeoff;
        if self.taut.update(self.last_time, thrust.z, taking_off) {
            self.hold = Some(own.position);
        }
    }

    fn on_phase(&mut self, own: &Own, oracle: Option<&Oracle>) -> Result<()> {
        match self.mission.phase() {
            Phase::Lift => {
                self.team.reset();
                self.offset.fix();
                self.payload.start(self.last_time)?;
                self.unrealized.reset();
                if let Some(d) = &mut self.disturbance {
                    d.reset();
                }
            }
            // The payload down, the robot swings down beside it about its attach point: where
            // its cable estimate puts it, a cable's length away along the cable (beyond it by
            // the cable's slack at most). Relative to the robot, it holds in the robot's own
            // frame whatever that frame's error (a VIO reset in flight moves the frame, not the
            // cable). The payload's attitude estimate gives the direction out.
            Phase::Setdown => {
                let direction = oracle.map_or(self.cable.direction(), |o| o.cable.direction);
                let attach = own.position + direction * self.robot.cable_length;
                let payload = oracle.map(|o| o.payload).or(self.payload.state().copied());
                let centre =
                    payload.map_or(attach, |p| attach - p.attitude * self.robot.attach_point);
                let angle = std::f64::consts::TAU * self.id as f64 / self.received.len() as f64;
                self.setdown = Some(SetDown::new(
                    &own.position,
                    &attach,
                    &centre,
                    &Vector3::new(angle.cos(), angle.sin(), 0.0),
                    (self.robot.cable_length, self.start_slack),
                    self.setdown_time,
                ));
            }
            // The flight over without a landing: the robot holds where it is.
            Phase::Done => self.hold = Some(own.position),
            _ => {}
        }
        Ok(())
    }

    /// The robot's own position loop in the hover phases.
    fn hover_thrust(&mut self, own: &Own, climb: f64, since: f64) -> Vector3<f64> {
        let gains = &self.gains.cable;
        let hold = *self.hold.get_or_insert(own.position);
        let mut target = FlatOutput::rest(hold, 0.0);
        if self.mission.phase() == Phase::Takeoff && self.taut.since().is_none() {
            let (dz, vz, az, jz) = climb_profile(climb, since);
            target.position.z += dz;
            target.velocity.z = vz;
            target.acceleration.z = az;
            target.jerk.z = jz;
        } else if self.taut.since().is_some() && self.mission.phase() <= Phase::Calibration {
            // Taut, payload still down: lean on the cable with the take-off tension, holding
            // x and y but not z (the cable holds the height), so that the robot settles
            // against its cable instead of lifting a corner of the payload.
            target.position.z = own.position.z;
            target.acceleration.z = TAUT_SHARE * self.share / self.robot.mass;
        }
        position_thrust(
            gains,
            self.robot.mass,
            self.gravity,
            &own.position,
            &own.velocity,
            &target,
        )
    }

    /// The payload phases' step: this robot's share of the team's control (the thrust vector),
    /// and what the command expects of the next interval (the filters' inputs).
    fn payload_thrust(
        &mut self,
        payload: &PayloadState,
        cable: &CableState,
        reference: &FlatOutput,
        attitude: (Rotation3<f64>, Vector3<f64>, Vector3<f64>),
    ) -> (ThrustCommand, Expectation) {
        // Only its vertical part is cancelled: the payload's weight as the team lifts it (a
        // payload heavier or lighter than believed, a pick-up or a spill). A horizontal push
        // comes and goes with the air and the cables' swing, and is left to the feedback.
        let cancelled = self
            .disturbance
            .as_ref()
            .map_or(Vector3::zeros(), |d| Vector3::z() * d.value().z);
        let step = self.team.step(
            &self.options,
            payload,
            cable,
            reference,
            attitude,
            &cancelled,
        );
        // What the cable EKF integrates is the attach point's true acceleration: the command
        // and what the payload did beyond the last ones.
        self.unrealized.set_command(&step.payload_acceleration.0);
        // The disturbance estimate measures against what the cables were asked for, the
        // cancellation included: what is left over is the disturbance itself.
        if let Some(d) = &mut self.disturbance {
            d.set_command(&(step.payload_acceleration.0 - cancelled));
        }
        let payload_expected = if self.estimation.payload.model == PayloadModel::Commanded {
            // The command and what the payload has been doing beyond it (an external force
            // the model does not know, such as the rotors' downwash on it).
            (
                step.payload_acceleration.0 + self.unrealized.value(),
                step.payload_acceleration.1,
            )
        } else {
            self.expected.payload
        };
        let expected = Expectation {
            attach: step.attach_acceleration + self.unrealized.value(),
            payload: payload_expected,
        };
        (step.thrust, expected)
    }

    /// Thrust vector → desired attitude → moment (13) → rotor speeds.
    fn rotor_speeds(&mut self, own: &Own, command: &ThrustCommand) -> [f64; 4] {
        let u = &command.thrust;
        // A robot that found a rotor weak may not hold its heading (`control::mixer`): it
        // tracks the direction of its thrust alone, its heading the one it has, so that no
        // heading error it cannot correct enters its roll and pitch.
        let heading = if self.rotors.weak().is_some() {
            let r = own.attitude.matrix();
            r[(1, 0)].atan2(r[(0, 0)])
        } else {
            0.0
        };
        let target = attitude_for_thrust(u, heading);
        let thrust = u.dot(&(own.attitude * Vector3::z()));
        let (omega_des, omega_dot_des) =
            match (self.options.attitude_rate_feedforward, command.rates) {
                (true, Some((u_dot, u_ddot))) => {
                    desired_angular_velocity_and_acceleration(u, &u_dot, &u_ddot, &target)
                }
                _ => (Vector3::zeros(), Vector3::zeros()),
            };
        let moment = attitude_moment(
            &self.gains.robot,
            &self.robot.inertia,
            &own.attitude,
            &own.angular_velocity,
            &target,
            &omega_des,
            &omega_dot_des,
        );
        self.mixer.speeds(thrust, &moment)
    }
}

/// Ω_des and Ω̇_des of (13) (rad/s, rad/s², in R_des's frame) for the attitude `target`
/// (b3 = u/‖u‖, its heading held), from the thrust vector `u` and the feed-forward of its
/// derivatives: by the flatness of the thrust direction, ḃ3 = P u̇/‖u‖ with P = I − b3 b3ᵀ, and
/// ḃ3 = R_des (Ω × e3) gives Ω_x = −b2·ḃ3, Ω_y = b1·ḃ3; differentiating once more (with the
/// heading held, Ω_z = 0 and ḃ1·ḃ3 = ḃ2·ḃ3 = 0), Ω̇_x = −b2·b̈3, Ω̇_y = b1·b̈3 with
/// b̈3 = (P ü − (ḃ3 b3ᵀ + b3 ḃ3ᵀ) u̇)/‖u‖ − ḃ3 (b3·u̇)/‖u‖. Analytic rates, unlike differences
/// of R_des between control steps, carry none of the estimates' noise.
fn desired_angular_velocity_and_acceleration(
    u: &Vector3<f64>,
    u_dot: &Vector3<f64>,
    u_ddot: &Vector3<f64>,
    target: &Rotation3<f64>,
) -> (Vector3<f64>, Vector3<f64>) {
    let n = u.norm();
    if n.is_nan() || n <= 1e-9 {
        return (Vector3::zeros(), Vector3::zeros());
    }
    let m = target.matrix();
    let (b1, b2, b3) = (m.column(0), m.column(1), m.column(2));
    let p = Matrix3::identity() - b3 * b3.transpose();
    let b3_dot = p * u_dot / n;
    let b3_ddot = (p * u_ddot - (b3_dot * b3.transpose() + b3 * b3_dot.transpose()) * u_dot) / n
        - b3_dot * (b3.dot(u_dot) / n);
    (
        Vector3::new(-b2.dot(&b3_dot), b1.dot(&b3_dot), 0.0),
        Vector3::new(-b2.dot(&b3_ddot), b1.dot(&b3_ddot), 0.0),
    )
}

/// Whether every number of `m` is finite: a message that is not is dropped, as a lost one.
fn message_is_finite(m: &Message) -> bool {
    let point = m.attach.as_ref().is_none_or(|p| {
        [p.position, p.velocity]
            .iter()
            .all(|v| v.iter().all(|x| x.is_finite()))
            && [
                p.position_covariance,
                p.velocity_covariance,
                p.cable_position_covariance,
                p.cable_velocity_covariance,
            ]
            .iter()
            .all(|c| c.iter().all(|x| x.is_finite()))
    });
    m.stamp.is_finite() && m.taut_since.is_none_or(f64::is_finite) && point
}

/// The force (N, I) that overcomes air drag `drag` at velocity `v` in still air: the opposite
/// of the drag force, `(c₁ + c₂‖v‖) v`.
fn drag_force(drag: &Drag, v: &Vector3<f64>) -> Vector3<f64> {
    v * (drag.linear + drag.quadratic * v.norm())
}

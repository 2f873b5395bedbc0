//! The world loop: plant, sensors, agents and network, each at its own rate.
//!
//! Every tick of the loop falls on a physics step. In order, at each tick:
//! 1. IMU instants: every robot's IMU/VIO/rotor-speed reading goes to its agent (the cable
//!    EKF's process update);
//! 2. camera instants: every robot's camera takes its image; the detection is delivered after
//!    the camera's processing latency;
//! 3. detections and messages that are due are delivered;
//! 4. control instants: every agent computes its rotor speeds and sends its message; a row
//!    of the log is written;
//! 5. the plant runs to the next tick with those rotor speeds.
//!
//! With `state = "truth"` the world hands each agent the true state as an [`Oracle`] for its
//! controllers; with `state = "estimated"` the agents fly on what their sensors and messages
//! tell them.
//!
//! Every flight ends with an [`Outcome`]: completed when every robot has flown its mission to
//! the end, or aborted with its [`AbortReason`] and time: a robot's filter diverged, a robot
//! lost its tag, a robot's rotors could not give the thrust asked of them, two robots came
//! closer than `safety.min_robot_distance`, a robot or the payload touched the ground in
//! flight, the payload ended in the air or tilted, the trajectory was not flown to its end,
//! the plant could not go on (numerical failure), or the flight outlasted its
//! [`time_limit`]. A flight that ends early keeps its log up to that moment.

mod faults;
mod metrics;
mod outcome;

pub use crate::agent::Phase;
pub use faults::{Detector, FalseAlarm, FaultReport};
pub use metrics::{cable_angles, rpy, CableMetrics, Metrics, Stats};
pub use outcome::{AbortReason, Outcome, MAX_ROBOT_TOUCHDOWN};

/// Simulated seconds after which a flight of `scenario` that has not ended is stopped (the
/// `time_limit` outcome): half as long again as planned, and a minute more — a flight that
/// has not landed by then is stuck (hovering on, or waiting for a robot that never reports).
#[must_use]
pub fn time_limit(scenario: &Scenario) -> f64 {
    1.5 * crate::agent::planned_duration(&scenario.phases, &scenario.trajectory) + 60.0
}

/// A body within this of the ground touches it, m. Resting contacts sit within micrometres
/// of it; a flight never comes this close without contact.
pub const GROUND_TOUCH: f64 = 1.0e-3;

/// At the end the payload's contact points must lie within this of their heights at rest, m.
/// The robots set the payload down and hold their positions on taut cables for the last
/// second, so a landed payload lies within millimetres of its rest (a side lifted by the
/// cables' tension); a contact point 5 cm off is a payload left in the air, on an edge or
/// upside down.
const LANDED_TOLERANCE: f64 = 0.05;

use nalgebra::{UnitQuaternion, Vector3};

use crate::agent::{Agent, AgentOptions, Input, Message, Noticed, Oracle};
use crate::control::robot::CableState;
use crate::dynamics::BodyState;
use crate::error::{Error, Result};
use crate::estimation::PayloadState;
use crate::model::{Measurement, Scenario, StateSource};
use crate::sim::{AnalyticPlant, Detection, Links, Plant, Sensors};

/// One row per control step.
#[derive(Debug, Clone, Default)]
pub struct FlightLog {
    /// s
    pub time: Vec<f64>,
    /// Robot 1's phase.
    pub phase: Vec<Option<Phase>>,
    /// The payload's true state: m, unit quaternion, m/s (I), rad/s (L).
    pub payload_position: Vec<Vector3<f64>>,
    pub payload_attitude: Vec<UnitQuaternion<f64>>,
    pub payload_velocity: Vec<Vector3<f64>>,
    pub payload_angular_velocity: Vec<Vector3<f64>>,
    /// Robot 1's reference: position (m), velocity (m/s), attitude.
    pub payload_position_des: Vec<Vector3<f64>>,
    pub payload_velocity_des: Vec<Vector3<f64>>,
    pub payload_attitude_des: Vec<UnitQuaternion<f64>>,
    /// Robot 1's payload estimate (`None` before its filter starts).
    pub est_payload: Vec<Option<PayloadState>>,
    /// Per robot: true cable direction ξ and rate ξ̇, and the robot's estimates.
    pub cable_direction: Vec<Vec<Vector3<f64>>>,
    pub cable_rate: Vec<Vec<Vector3<f64>>>,
    pub est_cable_direction: Vec<Vec<Vector3<f64>>>,
    pub est_cable_rate: Vec<Vec<Vector3<f64>>>,
    /// Per robot: NEES of the cable EKF (4 degrees of freedom) against the truth.
    pub cable_nees: Vec<Vec<f64>>,
    /// Per robot: the cable EKF's 1σ of its direction (rad) and rate (1/s), per tangent axis.
    pub est_cable_std: Vec<Vec<(f64, f64)>>,
    /// NEES of robot 1's payload ESKF (12 degrees of freedom), once it runs.
    pub payload_nees: Vec<Option<f64>>,
    /// Standard deviations of robot 1's payload ESKF, `[δx, δΘ, δv, δΩ]` (m, rad, m/s, rad/s),
    /// once it runs.
    pub est_payload_std: Vec<Option<[f64; 12]>>,
    /// Per robot: position (m), cable tension (N), rotor speeds (rad/s), whether taut.
    pub robot_position: Vec<Vec<Vector3<f64>>>,
    pub cable_tension: Vec<Vec<f64>>,
    pub rotor_speed: Vec<Vec<[f64; 4]>>,
    pub cable_taut: Vec<Vec<bool>>,
    /// Whether any rotor of any robot was at its speed limit (within 0.1 %).
    pub rotor_at_limit: Vec<bool>,
    /// Smallest distance between two robots' centres, m.
    pub min_robot_distance: Vec<f64>,
    /// Lowest height of a robot's landing gear above the ground, m.
    pub min_gear_clearance: Vec<f64>,
    /// Largest angle of a cable from vertical, rad.
    pub max_cable_angle: Vec<f64>,
    /// How the flight ended, once it has.
    pub outcome: Option<Outcome>,
}

/// Tracking over the `Fly` phase, in short.
#[derive(Debug, Clone, PartialEq)]
pub struct FlightSummary {
    /// RMSE of x, y, z (m) and roll, pitch, yaw (rad).
    pub rmse: [f64; 6],
    /// Share of the window with a rotor at its speed limit (NaN without a window).
    pub saturated_fraction: f64,
    /// Whether every cable was taut at every step of the window (false without a window).
    pub all_taut: bool,
    /// Over the whole flight, closest approach of two robots (m); until the robots set
    /// themselves down, lowest gear clearance (m).
    pub min_robot_distance: f64,
    pub min_gear_clearance: f64,
    /// Largest cable angle from vertical in the window, rad (NaN without a window).
    pub max_cable_angle: f64,
    /// Largest distance of the payload from its reference in the window, m (NaN without a
    /// window).
    pub peak_error: f64,
    /// (start, end) of the window, s (NaN without a window).
    pub window: (f64, f64),
    /// The last phase robot 1 reached.
    pub last_phase: Phase,
    /// How the flight ended (`None` while it goes on).
    pub outcome: Option<Outcome>,
}

impl FlightLog {
    /// An empty log with room for the rows of `scenario`'s plan, one per control step, up to
    /// ten minutes of them (a flight that runs longer grows it): no column of a flight of
    /// usual length is reallocated and copied as it fills, and a very long plan reserves no
    /// more than a short one's memory up front.
    #[must_use]
    pub fn for_plan(scenario: &Scenario) -> Self {
        let planned = crate::agent::planned_duration(&scenario.phases, &scenario.trajectory);
        let seconds = planned.clamp(0.0, 600.0);
        Self::with_capacity((seconds * scenario.rates.control).ceil() as usize + 1)
    }

    /// An empty log with room for `rows` rows (its columns grow past that as any `Vec`).
    #[must_use]
    pub fn with_capacity(rows: usize) -> Self {
        Self {
            time: Vec::with_capacity(rows),
            phase: Vec::with_capacity(rows),
            payload_position: Vec::with_capacity(rows),
            payload_attitude: Vec::with_capacity(rows),
            payload_velocity: Vec::with_capacity(rows),
            payload_angular_velocity: Vec::with_capacity(rows),
            payload_position_des: Vec::with_capacity(rows),
            payload_velocity_des: Vec::with_capacity(rows),
            payload_attitude_des: Vec::with_capacity(rows),
            est_payload: Vec::with_capacity(rows),
            cable_direction: Vec::with_capacity(rows),
            cable_rate: Vec::with_capacity(rows),
            est_cable_direction: Vec::with_capacity(rows),
            est_cable_rate: Vec::with_capacity(rows),
            cable_nees: Vec::with_capacity(rows),
            est_cable_std: Vec::with_capacity(rows),
            payload_nees: Vec::with_capacity(rows),
            est_payload_std: Vec::with_capacity(rows),
            robot_position: Vec::with_capacity(rows),
            cable_tension: Vec::with_capacity(rows),
            rotor_speed: Vec::with_capacity(rows),
            cable_taut: Vec::with_capacity(rows),
            rotor_at_limit: Vec::with_capacity(rows),
            min_robot_distance: Vec::with_capacity(rows),
            min_gear_clearance: Vec::with_capacity(rows),
            max_cable_angle: Vec::with_capacity(rows),
            outcome: None,
        }
    }

    /// Indices of the rows in the `Fly` phase.
    #[must_use]
    pub fn window(&self) -> Vec<usize> {
        (0..self.time.len())
            .filter(|&i| self.phase[i] == Some(Phase::Fly))
            .collect()
    }

    /// The tracking summary over the `Fly` phase.
    #[must_use]
    pub fn summary(&self) -> FlightSummary {
        let fly = self.window();
        let metrics = self.metrics();
        let n = if fly.is_empty() {
            f64::NAN
        } else {
            fly.len() as f64
        };
        let t = &metrics.tracking;
        FlightSummary {
            rmse: [
                t[0].rmse, t[1].rmse, t[2].rmse, t[3].rmse, t[4].rmse, t[5].rmse,
            ],
            saturated_fraction: fly.iter().filter(|&&i| self.rotor_at_limit[i]).count() as f64 / n,
            all_taut: !fly.is_empty() && fly.iter().all(|&i| self.cable_taut[i].iter().all(|t| *t)),
            min_robot_distance: self
                .min_robot_distance
                .iter()
                .copied()
                .fold(f64::INFINITY, f64::min),
            // Until the robots set themselves down on the ground.
            min_gear_clearance: self
                .min_gear_clearance
                .iter()
                .zip(&self.phase)
                .filter(|(_, p)| p.is_none_or(|p| p < Phase::Setdown))
                .map(|(c, _)| *c)
                .fold(f64::INFINITY, f64::min),
            max_cable_angle: if fly.is_empty() {
                f64::NAN
            } else {
                fly.iter()
                    .map(|&i| self.max_cable_angle[i])
                    .fold(0.0, f64::max)
            },
            peak_error: if fly.is_empty() {
                f64::NAN
            } else {
                fly.iter()
                    .map(|&i| (self.payload_position[i] - self.payload_position_des[i]).norm())
                    .fold(0.0, f64::max)
            },
            window: metrics.window,
            last_phase: self
                .phase
                .iter()
                .rev()
                .find_map(|p| *p)
                .unwrap_or(Phase::Rest),
            outcome: self.outcome.clone(),
        }
    }
}

/// A camera instant in `images` mode: what robot `robot`'s camera sees is up to the caller,
/// who renders the image, finds the tag and hands the result to [`World::deliver`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Exposure {
    pub robot: usize,
    /// True time of the exposure, s.
    pub time: f64,
    /// The robot's and the payload's true state at the exposure.
    pub robot_state: BodyState,
    pub payload_state: BodyState,
}

/// Plant, sensors, network and one agent per robot. A clone is the flight saved where it
/// is: run on, it gives bit for bit what the original gives.
#[derive(Debug, Clone)]
pub struct World {
    scenario: Scenario,
    plant: AnalyticPlant,
    sensors: Sensors,
    links: Links<Message>,
    agents: Vec<Agent>,
    /// Detections on their way through the image processing: (delivery time, robot, it).
    detections: Vec<(f64, usize, Detection)>,
    commands: Vec<[f64; 4]>,
    /// Physics steps per IMU, control and camera period, and per loop tick.
    imu_steps: u64,
    control_steps: u64,
    camera_steps: u64,
    tick_steps: u64,
    step: u64,
    /// In `images` mode, the camera instants not yet handed out.
    exposures: Vec<Exposure>,
    /// How the flight ended, once it has.
    outcome: Option<Outcome>,
    /// Since when each robot's controllers have asked for more thrust than its rotors give.
    excess_since: Vec<Option<f64>>,
    /// How long a robot may ask for more than its whole thrust before the flight is stopped,
    /// s: the payload position loop's time constant `1/√k_p` (its slowest axis). Beyond it
    /// the loop has lost the authority to correct what the shortfall does.
    saturation_time: f64,
    /// Control steps robot 1 has spent in the `Fly` phase, and the trajectory's length, s.
    fly_steps: u64,
    trajectory_duration: f64,
    /// See [`time_limit`].
    time_limit: f64,
    /// Every robot's inputs and commands, when asked for ([`World::record_inputs`]).
    recordings: Option<Vec<AgentRecording>>,
    /// How fast the payload's lowest contact point came down on the ground in the landing,
    /// m/s, once it has.
    touchdown: Option<f64>,
    /// The lowest contact point's descent speed at the last control step of the landing, m/s.
    approach: f64,
    /// Per robot setting itself down: its descent speed at the last control step above the
    /// ground (m/s), and whether it has touched down.
    robot_approach: Vec<f64>,
    robot_down: Vec<bool>,
    /// The scenario's faults as they stand, when it has any; the time robot 1 (the first robot
    /// not lost) began the trajectory; the rotor shares last given to the plant; scratch for
    /// the events of one tick.
    faults: Option<Box<FaultRun>>,
}

/// The faults' state in a flight (see [`faults`]).
#[derive(Debug, Clone)]
struct FaultRun {
    state: faults::FaultState,
    fly_started: Option<f64>,
    rotor_factor: Vec<[f64; 4]>,
    events: Vec<faults::Event>,
}

/// What one robot's on-board stack was given and what it answered, in a flight's order: fed
/// `inputs` one by one ([`Agent::apply`]), an agent built from the same configuration gives
/// `commands` to the bit, one per [`Input::Control`].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct AgentRecording {
    pub inputs: Vec<Input>,
    pub commands: Vec<[f64; 4]>,
}

fn gcd(a: u64, b: u64) -> u64 {
    if b == 0 {
        a
    } else {
        gcd(b, a % b)
    }
}

impl World {
    /// The world of `scenario` at its start, with the controllers' default options.
    pub fn new(scenario: &Scenario) -> Result<Self> {
        Self::with_options(scenario, AgentOptions::default())
    }

    /// The world of `scenario` with every agent's controllers set by `options`.
    pub fn with_options(scenario: &Scenario, options: AgentOptions) -> Result<Self> {
        let plant = AnalyticPlant::new(scenario)?;
        let n = scenario.team.len();
        let steps = |rate: f64, what: &str| {
            scenario
                .steps_per_period(rate)
                .map(u64::from)
                .ok_or_else(|| {
                    Error::InvalidInput(format!("the {what} rate does not divide the physics rate"))
                })
        };
        let imu_steps = steps(scenario.rates.imu, "IMU")?;
        let control_steps = steps(scenario.rates.control, "control")?;
        let mut camera_steps = 0;
        for robot in &scenario.team.robots {
            let s = steps(robot.camera.frame_rate, "camera")?;
            if camera_steps != 0 && s != camera_steps {
                return Err(Error::InvalidInput(
                    "every robot's camera must run at the same rate".into(),
                ));
            }
            camera_steps = s;
        }
        let agents = (0..n)
            .map(|k| Agent::new(&scenario.agent_config(k)?, options))
            .collect::<Result<Vec<_>>>()?;
        Ok(Self {
            sensors: Sensors::new(scenario, plant.state()),
            links: Links::new(&scenario.network, n, scenario.seed),
            agents,
            detections: Vec::with_capacity(16 * n),
            commands: plant
                .state()
                .robots
                .iter()
                .map(|r| r.rotor_speeds)
                .collect(),
            tick_steps: gcd(gcd(imu_steps, control_steps), camera_steps),
            imu_steps,
            control_steps,
            camera_steps,
            step: 0,
            exposures: Vec::with_capacity(n),
            outcome: None,
            excess_since: vec![None; n],
            saturation_time: 1.0
                / scenario
                    .gains
                    .payload
                    .kp
                    .iter()
                    .copied()
                    .fold(f64::INFINITY, f64::min)
                    .sqrt(),
            fly_steps: 0,
            trajectory_duration: crate::agent::trajectory_duration(&scenario.trajectory),
            time_limit: time_limit(scenario),
            recordings: None,
            touchdown: None,
            robot_approach: vec![0.0; n],
            robot_down: vec![false; n],
            approach: 0.0,
            faults: (!scenario.faults.is_empty()).then(|| {
                Box::new(FaultRun {
                    state: faults::FaultState::new(&scenario.faults, n, scenario.seed),
                    fly_started: None,
                    rotor_factor: vec![[1.0; 4]; n],
                    events: Vec::with_capacity(8),
                })
            }),
            scenario: scenario.clone(),
            plant,
        })
    }

    fn with_agent_options(mut self, change: impl Fn(&mut AgentOptions)) -> Self {
        for agent in &mut self.agents {
            let mut options = agent.options();
            change(&mut options);
            agent.set_options(options);
        }
        self
    }

    /// The same flight with the desired cable rates ξ̇_des, ω̇_des set to zero instead of fed
    /// forward from the trajectory: the choice the paper leaves open, for measuring what the
    /// feed-forward is worth.
    #[must_use]
    pub fn without_cable_feedforward(self) -> Self {
        self.with_agent_options(|o| o.cable_feedforward = false)
    }

    /// The same flight with each robot's desired angular velocity and acceleration in (13) fed
    /// forward from the trajectory (the default).
    #[must_use]
    pub fn with_attitude_rate_feedforward(self) -> Self {
        self.with_agent_options(|o| o.attitude_rate_feedforward = true)
    }

    /// The same flight with each robot's desired angular velocity and acceleration in (13) set to
    /// zero, as the paper leaves them: for measuring what the feed-forward is worth.
    #[must_use]
    pub fn without_attitude_rate_feedforward(self) -> Self {
        self.with_agent_options(|o| o.attitude_rate_feedforward = false)
    }

    /// The same flight with Ω̇_L in (16) taken from the payload controller's moment,
    /// `J_L⁻¹ (M_des − Ω × J_L Ω)`, instead of the desired angular acceleration.
    #[must_use]
    pub fn with_implied_payload_angular_acceleration(self) -> Self {
        self.with_agent_options(|o| o.implied_payload_alpha = true)
    }

    /// The plant (its state, tensions).
    #[must_use]
    pub fn plant(&self) -> &AnalyticPlant {
        &self.plant
    }

    /// The agents, one per robot.
    #[must_use]
    pub fn agents(&self) -> &[Agent] {
        &self.agents
    }

    /// Every robot's notices of faults (its [`Agent::noticed`]), the robot's clock taken back
    /// to the plant's: when (s), who, what, in order of time.
    fn notices(&self) -> Vec<(f64, usize, Noticed)> {
        let mut all: Vec<_> = (0..self.agents.len())
            .flat_map(|k| {
                let offset = self.sensors.local_time(k, 0.0);
                self.agents[k]
                    .noticed()
                    .iter()
                    .map(move |&(t, what)| (t - offset, k, what))
            })
            .collect();
        all.sort_by(|a, b| a.0.total_cmp(&b.0));
        all
    }

    /// The scenario's faults, in its order, with when each started and when a robot first
    /// noticed it (empty without faults).
    #[must_use]
    pub fn fault_reports(&self) -> Vec<FaultReport> {
        let Some(run) = self.faults.as_deref() else {
            return Vec::new();
        };
        let notices = self.notices();
        run.state
            .faults()
            .map(|(fault, started)| {
                let kind = fault.effect.kind();
                let detected = started.and_then(|t0| {
                    notices
                        .iter()
                        .find(|&&(t, by, what)| {
                            faults::in_window(fault, t0, t) && faults::explains(fault, by, what)
                        })
                        .map(|&(t, by, _)| (t, by))
                });
                FaultReport {
                    kind,
                    robots: fault.robots.clone(),
                    started,
                    detector: Detector::of(kind),
                    detected,
                }
            })
            .collect()
    }

    /// The peers taken as silent (and so shut out of the team's allocation) that none of the
    /// scenario's faults explains: the team's false alarms, in order of time (on a lossy
    /// network, say). A tag lost is never one: the tag was not seen, whatever the cause.
    #[must_use]
    pub fn false_alarms(&self) -> Vec<FalseAlarm> {
        let faults: Vec<(&crate::model::faults::Fault, f64)> = self
            .faults
            .as_deref()
            .map(|run| {
                run.state
                    .faults()
                    .filter_map(|(f, started)| started.map(|t| (f, t)))
                    .collect()
            })
            .unwrap_or_default();
        self.notices()
            .into_iter()
            .filter(|&(_, _, what)| matches!(what, Noticed::PeerSilent(_) | Noticed::RotorWeak(_)))
            .filter(|&(t, by, what)| {
                !faults
                    .iter()
                    .any(|&(f, t0)| faults::in_window(f, t0, t) && faults::explains(f, by, what))
            })
            .map(|(time, robot, noticed)| FalseAlarm {
                time,
                robot,
                noticed,
            })
            .collect()
    }

    /// Records, from now on, every input of every robot's agent and the commands it gives
    /// ([`World::recording`]); a new agent of the same configuration and the same
    /// [`AgentOptions`] as this world's replays them to the bit. Only from the start of a flight (a recording must hold all an
    /// agent saw) and only on estimates: with `state = "truth"` the controllers read the
    /// simulator's state, which no recording of the robot's inputs holds.
    pub fn record_inputs(&mut self) -> Result<()> {
        if self.step != 0 {
            return Err(Error::InvalidInput(
                "inputs are recorded from a flight's start only".into(),
            ));
        }
        if self.scenario.state == StateSource::Truth {
            return Err(Error::InvalidInput(
                "a flight with state = \"truth\" cannot be recorded: its agents read the simulator's state".into(),
            ));
        }
        self.recordings = Some(vec![AgentRecording::default(); self.agents.len()]);
        Ok(())
    }

    /// Robot `robot`'s recorded inputs and commands (from 0), when [`World::record_inputs`]
    /// was asked for.
    #[must_use]
    pub fn recording(&self, robot: usize) -> Option<&AgentRecording> {
        self.recordings.as_ref()?.get(robot)
    }

    fn note(&mut self, robot: usize, input: Input) {
        if let Some(r) = &mut self.recordings {
            r[robot].inputs.push(input);
        }
    }

    /// Robot 1's phase (the first robot's not lost to a fault).
    #[must_use]
    pub fn phase(&self) -> Phase {
        self.agents[self.lead()].phase()
    }

    /// Whether robot `k` has been lost to a fault.
    #[must_use]
    pub fn lost(&self, k: usize) -> bool {
        self.faults.as_ref().is_some_and(|f| f.state.lost[k])
    }

    /// The first robot not lost: the one whose phase and references the log keeps.
    fn lead(&self) -> usize {
        (0..self.agents.len()).find(|&k| !self.lost(k)).unwrap_or(0)
    }

    /// The faults' state at time `t`, and their one-off effects on the sensors and the plant.
    fn apply_faults(&mut self, t: f64) -> Result<()> {
        let Some(run) = self.faults.as_deref_mut() else {
            return Ok(());
        };
        let tau = run.fly_started.map(|start| t - start);
        run.state.update(t, tau, &mut run.events);
        for event in run.events.drain(..) {
            match event {
                faults::Event::VioJump { robot, offset } => self.sensors.vio_jump(robot, &offset),
                faults::Event::VioReset { robot } => self.sensors.vio_reset(robot),
                faults::Event::RobotLost { robot } => {
                    run.state.lost[robot] = true;
                    run.state.rotor_factor[robot] = [0.0; 4];
                    self.plant.release_cable(robot)?;
                }
                faults::Event::PayloadMass { factor } => self.plant.scale_payload_mass(factor)?,
            }
        }
        for (k, shares) in run.state.rotor_factor.iter().enumerate() {
            for (rotor, share) in shares.iter().enumerate() {
                if run.rotor_factor[k][rotor] != *share {
                    run.rotor_factor[k][rotor] = *share;
                    self.plant.set_rotor_factor(k, rotor, *share)?;
                }
            }
            self.sensors.set_vio_drift(k, &run.state.vio_drift[k]);
        }
        if run.state.gust != Vector3::zeros() || self.plant.has_faults() {
            self.plant.set_gust(run.state.gust)?;
        }
        self.links.set_fault_loss(Some(&run.state.link_loss));
        Ok(())
    }

    /// What robot `k`'s camera reports of the exposure at `t` in the plant's state, after the
    /// faults on it: nothing while blind, now and then a false detection; and how much later
    /// than the camera's latency it arrives.
    fn faulty_detection(
        &mut self,
        k: usize,
        t: f64,
        seen: Option<Detection>,
    ) -> (Option<Detection>, f64) {
        let Some(run) = self.faults.as_deref_mut() else {
            return (seen, 0.0);
        };
        let s = &run.state;
        if s.lost[k] || s.blind[k] {
            return (None, 0.0);
        }
        let extra = s.latency[k];
        let Some((rate, pattern)) = s.false_detections[k] else {
            return (seen, extra);
        };
        if run.state.uniform() >= rate {
            return (seen, extra);
        }
        let state = self.plant.state();
        let stamp = self.sensors.detection_stamp(k, t);
        let length = self.scenario.team.robots[k].cable_length;
        let false_one = match pattern {
            crate::model::faults::FalsePattern::Random => {
                let (w, h) = self.sensors.image_size(k);
                let pixel = [w * run.state.uniform(), h * run.state.uniform()];
                // A range the robots' range gate could let through: the cable's length, ±20 %.
                let range = length * (0.8 + 0.4 * run.state.uniform());
                Some((pixel, range))
            }
            crate::model::faults::FalsePattern::SecondTag => {
                let point = state.payload.position + Vector3::new(0.6, 0.0, 0.0);
                self.sensors.sight(state, k, &point)
            }
            crate::model::faults::FalsePattern::Reflection => {
                seen.map(|d| ([d.pixel[0] + 25.0, d.pixel[1]], d.range))
            }
        };
        let detection = false_one.map(|(pixel, range)| Detection {
            stamp,
            pixel,
            range,
        });
        (detection.or(seen), extra)
    }

    /// Whether the flight has ended: every robot has landed, or it was aborted.
    #[must_use]
    pub fn done(&self) -> bool {
        self.outcome.is_some()
    }

    /// How the flight ended (`None` while it goes on).
    #[must_use]
    pub fn outcome(&self) -> Option<&Outcome> {
        self.outcome.as_ref()
    }

    fn end(&mut self, outcome: Outcome, log: &mut FlightLog) {
        log.outcome = Some(outcome.clone());
        self.outcome = Some(outcome);
    }

    /// In `images` mode: flies on to the next camera instant and returns its exposures, one
    /// per robot (empty once the flight is done). Each must be answered with
    /// [`World::deliver`] before the flight goes on; a robot's detection then reaches its
    /// agent after the camera's processing latency.
    pub fn next_exposures(&mut self, log: &mut FlightLog) -> Result<Vec<Exposure>> {
        if self.scenario.measurement != Measurement::Images {
            return Err(Error::InvalidInput(
                "exposures are handed out in measurement = \"images\" mode only".into(),
            ));
        }
        while self.exposures.is_empty() && !self.done() {
            self.tick(log)?;
        }
        Ok(std::mem::take(&mut self.exposures))
    }

    /// In `images` mode: what robot `robot`'s tag detector found in its image of the exposure
    /// at true time `time` (s): the tag centre's pixel and its range from the camera (m, from
    /// its apparent size), or `None` for no detection.
    pub fn deliver(
        &mut self,
        robot: usize,
        time: f64,
        found: Option<([f64; 2], f64)>,
    ) -> Result<()> {
        if robot >= self.agents.len() {
            return Err(Error::InvalidInput(format!(
                "no robot {robot} in a team of {}",
                self.agents.len()
            )));
        }
        let Some((pixel, range)) = found else {
            // No tag found: a false detection of the faults may still come.
            if self.faults.is_some() {
                let latency = self.scenario.team.robots[robot].camera.latency;
                if let (Some(d), extra) = self.faulty_detection(robot, time, None) {
                    self.detections.push((time + latency + extra, robot, d));
                }
            }
            return Ok(());
        };
        if !(pixel.iter().all(|v| v.is_finite()) && range.is_finite() && range > 0.0) {
            return Err(Error::InvalidInput(format!(
                "a detection needs a finite pixel and a positive range, got {pixel:?} at {range} m"
            )));
        }
        let latency = self.scenario.team.robots[robot].camera.latency;
        let detection = Detection {
            stamp: self.sensors.detection_stamp(robot, time),
            pixel,
            range,
        };
        let (seen, extra) = if self.faults.is_some() {
            self.faulty_detection(robot, time, Some(detection))
        } else {
            (Some(detection), 0.0)
        };
        if let Some(d) = seen {
            self.detections.push((time + latency + extra, robot, d));
        }
        Ok(())
    }

    /// Flies every phase and returns the log (one row per control step). In `images` mode the
    /// caller flies with [`World::next_exposures`] and [`World::deliver`] instead.
    pub fn run(&mut self) -> Result<FlightLog> {
        if self.scenario.measurement == Measurement::Images {
            return Err(Error::InvalidInput(
                "measurement = \"images\" needs images: fly it with next_exposures and deliver \
                 (in Python, cablelift.fly renders and detects them)"
                    .into(),
            ));
        }
        let mut log = FlightLog::for_plan(&self.scenario);
        while !self.done() {
            self.tick(&mut log)?;
        }
        Ok(log)
    }

    /// Flies until the plant's time reaches `t` (s) or the flight ends, appending to `log`:
    /// for inspecting a flight midway (the agents, the plant) and going on.
    pub fn run_until(&mut self, t: f64, log: &mut FlightLog) -> Result<()> {
        if self.scenario.measurement == Measurement::Images {
            return Err(Error::InvalidInput(
                "measurement = \"images\": fly with next_exposures and deliver".into(),
            ));
        }
        while self.plant.state().time < t && !self.done() {
            self.tick(log)?;
        }
        Ok(())
    }

    /// The sensors of the robots.
    #[must_use]
    pub fn sensors(&self) -> &Sensors {
        &self.sensors
    }

    /// One loop tick (see the module documentation), and the flight's end when every robot
    /// has landed, a filter diverged, the plant failed or the time limit passed. Errors that
    /// are not the flight's (a bad call) are returned.
    fn tick(&mut self, log: &mut FlightLog) -> Result<()> {
        let t = self.plant.state().time;
        if t > self.time_limit {
            let reason = AbortReason::TimeLimit {
                limit: self.time_limit,
                phase: self.phase(),
            };
            self.end(Outcome::Aborted { reason, time: t }, log);
            return Ok(());
        }
        match self.step_loops(log) {
            Ok(Some(reason)) => {
                self.end(Outcome::Aborted { reason, time: t }, log);
                Ok(())
            }
            Ok(None) => {
                if (0..self.agents.len())
                    .all(|k| self.lost(k) || self.agents[k].phase() == Phase::Done)
                {
                    let outcome = match self.judge_landing() {
                        None => Outcome::Completed,
                        Some(reason) => Outcome::Aborted {
                            reason,
                            time: self.plant.state().time,
                        },
                    };
                    self.end(outcome, log);
                }
                Ok(())
            }
            Err((error, robot)) => match AbortReason::from_error(&error, robot) {
                Some(reason) => {
                    self.end(Outcome::Aborted { reason, time: t }, log);
                    Ok(())
                }
                None => Err(error),
            },
        }
    }

    /// Share of the trajectory flown so far (robot 1's control steps in the `Fly` phase).
    #[must_use]
    pub fn trajectory_flown(&self) -> f64 {
        let flown = self.fly_steps as f64 / self.scenario.rates.control;
        if self.trajectory_duration > 0.0 {
            (flown / self.trajectory_duration).min(1.0)
        } else {
            1.0
        }
    }

    /// What ends the flight at a control step at time `t`, judged on the truth: a robot that
    /// lost its tag, a thrust the rotors cannot give for longer than the loop rides out,
    /// robots too close, a body on the ground where it must not be.
    fn judge(&mut self, t: f64) -> Option<AbortReason> {
        let st = self.plant.state();
        let team = &self.scenario.team;
        let ground = team.ground_height();
        for (k, agent) in self.agents.iter().enumerate() {
            if self.faults.as_ref().is_some_and(|f| f.state.lost[k]) {
                continue;
            }
            if agent.lost_tag_at().is_some() {
                return Some(AbortReason::LostTag { robot: k });
            }
            let demand = agent.thrust_demand() / team.robots[k].max_thrust();
            if demand > 1.0 {
                let since = *self.excess_since[k].get_or_insert(t);
                if t - since > self.saturation_time {
                    return Some(AbortReason::InfeasibleThrust {
                        robot: k,
                        demand,
                        lasted: t - since,
                    });
                }
            } else {
                self.excess_since[k] = None;
            }
        }
        let limit = self.scenario.safety.min_robot_distance;
        let lost = |k: usize| self.faults.as_ref().is_some_and(|f| f.state.lost[k]);
        for i in (0..st.robots.len()).filter(|&i| !lost(i)) {
            for j in (i + 1..st.robots.len()).filter(|&j| !lost(j)) {
                let distance = (st.robots[i].body.position - st.robots[j].body.position).norm();
                if distance < limit {
                    return Some(AbortReason::RobotsTooClose {
                        robots: (i, j),
                        distance,
                        limit,
                    });
                }
            }
        }
        if !self.scenario.physics.ground {
            return None;
        }
        for (k, (s, r)) in st.robots.iter().zip(&team.robots).enumerate() {
            if lost(k) {
                continue;
            }
            let down = s.body.position.z - r.gear_height - ground <= GROUND_TOUCH;
            // Only a robot setting itself down may touch the ground (one that ended its flight
            // without a landing, in Done, still may not).
            if !self.agents[k].setting_down() {
                if down {
                    return Some(AbortReason::RobotHitGround { robot: k });
                }
            } else if down && !self.robot_down[k] {
                self.robot_down[k] = true;
                let speed = self.robot_approach[k].max(0.0);
                if speed > MAX_ROBOT_TOUCHDOWN {
                    return Some(AbortReason::RobotLandedHard { robot: k, speed });
                }
            } else if !down {
                self.robot_approach[k] = -s.body.velocity.z;
            }
        }
        let phase = self.phase();
        if matches!(phase, Phase::Transfer | Phase::Fly) {
            let (lowest, _) = self.payload_contact_heights();
            if lowest <= GROUND_TOUCH {
                return Some(AbortReason::PayloadHitGround { phase });
            }
        }
        if self.touchdown.is_none() && phase >= Phase::Land {
            // The lowest contact point's height and vertical speed (v + ω × r in I): the speed
            // of the last control step above the ground is the touch-down's (at the step that
            // finds it down, the contact has already stopped it).
            let p = &self.plant.state().payload;
            let w = p.orientation * p.angular_velocity;
            let (height, speed) = team
                .payload
                .contact_points
                .iter()
                .map(|c| {
                    let r = p.orientation * c;
                    ((p.position + r).z - ground, -(p.velocity + w.cross(&r)).z)
                })
                .fold((f64::INFINITY, 0.0), |lowest, point| {
                    if point.0 < lowest.0 {
                        point
                    } else {
                        lowest
                    }
                });
            if height <= GROUND_TOUCH {
                self.touchdown = Some(self.approach.max(0.0));
            } else {
                self.approach = speed;
            }
        }
        None
    }

    /// The lowest of the payload's contact points above the ground, and the largest change
    /// of a contact point's height from the payload's rest at the start (level), m.
    fn payload_contact_heights(&self) -> (f64, f64) {
        let p = &self.plant.state().payload;
        let ground = self.scenario.team.ground_height();
        self.scenario
            .team
            .payload
            .contact_points
            .iter()
            .map(|c| {
                let z = (p.position + p.orientation * c).z;
                (z - ground, (z - c.z).abs())
            })
            .fold((f64::INFINITY, 0.0f64), |(lo, moved), (z, dz)| {
                (lo.min(z), moved.max(dz))
            })
    }

    /// What is wrong at the end of a flight whose robots all finished: the payload not on the
    /// ground, lying tilted, or the trajectory not flown to its end.
    fn judge_landing(&self) -> Option<AbortReason> {
        let flown = self.trajectory_flown();
        // One control step short is the sampling of the phase change, not a shorter flight.
        let step = 1.0 / (self.scenario.rates.control * self.trajectory_duration.max(1e-9));
        // A team that lost robots may land the payload early on purpose: that is judged as a
        // landing (on the ground, level), and named as early.
        let early = (0..self.agents.len())
            .filter(|&k| !self.lost(k))
            .filter_map(|k| self.agents[k].landing_early())
            .map(|(_, share)| share)
            .reduce(f64::max);
        let short = flown < 1.0 - 1.5 * step;
        if short && early.is_none() {
            return Some(AbortReason::TrajectoryNotFlown { flown });
        }
        if self.scenario.phases.land && self.scenario.physics.ground {
            let (lowest, moved) = self.payload_contact_heights();
            if lowest > LANDED_TOLERANCE {
                return Some(AbortReason::PayloadNotLanded { height: lowest });
            }
            if moved > LANDED_TOLERANCE {
                let up = self.plant.state().payload.orientation * Vector3::z();
                return Some(AbortReason::PayloadTilted {
                    tilt: up.z.clamp(-1.0, 1.0).acos(),
                    height: moved,
                });
            }
        }
        if self.scenario.physics.ground {
            // Every robot left set itself down after a landing: on the ground by its own
            // account (rotors stopped) and by the truth.
            let st = self.plant.state();
            let ground = self.scenario.team.ground_height();
            let airborne = (0..self.agents.len())
                .filter(|&k| !self.lost(k) && self.agents[k].setting_down())
                .map(|k| {
                    let gear = self.scenario.team.robots[k].gear_height;
                    (k, st.robots[k].body.position.z - gear - ground)
                })
                .find(|&(k, height)| height > LANDED_TOLERANCE || !self.agents[k].grounded());
            if let Some((robot, height)) = airborne {
                return Some(AbortReason::RobotNotLanded { robot, height });
            }
        }
        match early {
            Some(share) if short => Some(AbortReason::LandedEarly {
                flown,
                share,
                touchdown: self.touchdown.unwrap_or(f64::NAN),
            }),
            _ => None,
        }
    }

    /// The loops of one tick; an error comes with the robot whose agent raised it, and a
    /// reason to end the flight is returned.
    fn step_loops(
        &mut self,
        log: &mut FlightLog,
    ) -> Result<Option<AbortReason>, (Error, Option<usize>)> {
        let t = self.plant.state().time;
        let n = self.agents.len();
        if self.faults.is_some() {
            self.apply_faults(t).map_err(|e| (e, None))?;
        }
        if self.step.is_multiple_of(self.imu_steps) {
            for k in 0..n {
                if self.lost(k) {
                    continue;
                }
                let reading = self.sensors.imu(self.plant.state(), k);
                self.note(k, Input::Imu(reading));
                self.agents[k].on_imu(&reading).map_err(|e| (e, Some(k)))?;
            }
        }
        if self.step.is_multiple_of(self.camera_steps) {
            for k in 0..n {
                match self.scenario.measurement {
                    // A robot setting itself down no longer looks for its tag.
                    Measurement::Pixels if self.agents[k].setting_down() => {}
                    Measurement::Pixels => {
                        let seen = self.sensors.camera(self.plant.state(), k);
                        let (seen, extra) = if self.faults.is_some() {
                            self.faulty_detection(k, t, seen)
                        } else {
                            (seen, 0.0)
                        };
                        if let Some(d) = seen {
                            let latency = self.scenario.team.robots[k].camera.latency + extra;
                            self.detections.push((t + latency, k, d));
                        }
                    }
                    Measurement::Images if self.lost(k) || self.agents[k].setting_down() => {}
                    Measurement::Images => {
                        let state = self.plant.state();
                        self.exposures.push(Exposure {
                            robot: k,
                            time: t,
                            robot_state: state.robots[k].body,
                            payload_state: state.payload,
                        });
                    }
                }
            }
        }
        let mut i = 0;
        while i < self.detections.len() {
            if self.detections[i].0 <= t + 1e-9 {
                let (_, k, d) = self.detections.swap_remove(i);
                if self.lost(k) {
                    continue;
                }
                self.note(k, Input::Detection(d));
                self.agents[k].on_detection(&d).map_err(|e| (e, Some(k)))?;
            } else {
                i += 1;
            }
        }
        let agents = &mut self.agents;
        let recordings = &mut self.recordings;
        let lost = self.faults.as_ref().map(|f| &f.state.lost);
        self.links.deliver(t + 1e-9, |to, m| {
            if lost.is_some_and(|l| l[to]) {
                return;
            }
            if let Some(r) = recordings {
                r[to].inputs.push(Input::Message(Box::new(*m)));
            }
            agents[to].on_message(m);
        });
        if self.step.is_multiple_of(self.control_steps) {
            for k in 0..n {
                if self.lost(k) {
                    continue;
                }
                let oracle = (self.scenario.state == StateSource::Truth).then(|| self.oracle(k));
                let local = self.sensors.local_time(k, t);
                self.note(k, Input::Control(local));
                let command = self.agents[k]
                    .control(local, oracle.as_ref())
                    .map_err(|e| (e, Some(k)))?;
                if let Some(r) = &mut self.recordings {
                    r[k].commands.push(command.rotor_speeds);
                }
                self.commands[k] = command.rotor_speeds;
                self.links.send(t, k, command.message);
            }
            self.record(log);
            if self.phase() == Phase::Fly {
                self.fly_steps += 1;
                if let Some(run) = self.faults.as_deref_mut() {
                    // The first row of the trajectory in the log: faults count from it.
                    run.fly_started.get_or_insert(t);
                }
            }
            if let Some(reason) = self.judge(t) {
                return Ok(Some(reason));
            }
        }
        let steps = self.tick_steps;
        self.plant
            .step(&self.commands, steps as usize)
            .map_err(|e| (e, None))?;
        self.step += steps;
        Ok(None)
    }

    /// The true cable of robot `k`: direction (robot to attach point) and rate ξ̇.
    fn true_cable(&self, k: usize) -> (Vector3<f64>, Vector3<f64>) {
        let st = self.plant.state();
        let spec = &self.scenario.team.robots[k];
        let body = &st.robots[k].body;
        let q = &st.payload.orientation;
        let attach = st.payload.position + q * spec.attach_point;
        let attach_velocity =
            st.payload.velocity + q * st.payload.angular_velocity.cross(&spec.attach_point);
        let offset = attach - body.position;
        let xi = offset.normalize();
        let xi_dot =
            crate::math::project_tangent(&xi, &(attach_velocity - body.velocity)) / offset.norm();
        (xi, xi_dot)
    }

    fn true_payload(&self) -> PayloadState {
        let p = &self.plant.state().payload;
        PayloadState {
            position: p.position,
            attitude: p.orientation,
            velocity: p.velocity,
            angular_velocity: p.angular_velocity,
        }
    }

    /// The true state robot `k`'s controllers read with `state = "truth"`.
    fn oracle(&self, k: usize) -> Oracle {
        let body = &self.plant.state().robots[k].body;
        let (xi, xi_dot) = self.true_cable(k);
        Oracle {
            position: body.position,
            velocity: body.velocity,
            attitude: body.orientation.to_rotation_matrix(),
            angular_velocity: body.angular_velocity,
            cable: CableState {
                direction: xi,
                angular_velocity: xi.cross(&xi_dot),
            },
            payload: self.true_payload(),
        }
    }

    fn record(&self, log: &mut FlightLog) {
        let st = self.plant.state();
        let team = &self.scenario.team;
        let lead = &self.agents[self.lead()];
        log.time.push(st.time);
        log.phase.push(Some(lead.phase()));
        log.payload_position.push(st.payload.position);
        log.payload_attitude.push(st.payload.orientation);
        log.payload_velocity.push(st.payload.velocity);
        log.payload_angular_velocity
            .push(st.payload.angular_velocity);
        let reference = lead.reference();
        log.payload_position_des.push(reference.position);
        log.payload_velocity_des.push(reference.velocity);
        log.payload_attitude_des
            .push(UnitQuaternion::from_rotation_matrix(
                &lead.attitude_reference(),
            ));
        let truth = self.true_payload();
        log.est_payload
            .push(lead.payload_filter().map(|f| *f.state()));
        log.payload_nees
            .push(lead.payload_filter().map(|f| f.nees(&truth)));
        log.est_payload_std.push(lead.payload_filter().map(|f| {
            let p = f.covariance();
            std::array::from_fn(|i| p[(i, i)].max(0.0).sqrt())
        }));
        let cables: Vec<_> = (0..self.agents.len()).map(|k| self.true_cable(k)).collect();
        log.cable_nees.push(
            self.agents
                .iter()
                .zip(&cables)
                .map(|(a, (xi, rate))| a.cable_filter().nees(xi, rate))
                .collect(),
        );
        log.est_cable_std.push(
            self.agents
                .iter()
                .map(|a| a.cable_filter().sigmas())
                .collect(),
        );
        log.cable_direction
            .push(cables.iter().map(|c| c.0).collect());
        log.cable_rate.push(cables.iter().map(|c| c.1).collect());
        log.est_cable_direction.push(
            self.agents
                .iter()
                .map(|a| a.cable_filter().direction())
                .collect(),
        );
        log.est_cable_rate.push(
            self.agents
                .iter()
                .map(|a| a.cable_filter().direction_rate())
                .collect(),
        );
        log.robot_position
            .push(st.robots.iter().map(|r| r.body.position).collect());
        log.rotor_speed
            .push(st.robots.iter().map(|r| r.rotor_speeds).collect());
        log.cable_tension.push(self.plant.cable_tensions().to_vec());
        log.cable_taut.push(self.plant.cable_taut().to_vec());
        log.rotor_at_limit
            .push(st.robots.iter().zip(&team.robots).any(|(s, r)| {
                s.rotor_speeds
                    .iter()
                    .any(|&w| w >= r.rotor.speed_max * 0.999)
            }));
        let mut closest = f64::INFINITY;
        for i in (0..st.robots.len()).filter(|&i| !self.lost(i)) {
            for j in (i + 1..st.robots.len()).filter(|&j| !self.lost(j)) {
                closest =
                    closest.min((st.robots[i].body.position - st.robots[j].body.position).norm());
            }
        }
        log.min_robot_distance.push(closest);
        log.max_cable_angle.push(
            cables
                .iter()
                .map(|(xi, _)| (-xi).xy().norm().atan2(-xi.z))
                .fold(0.0, f64::max),
        );
        let ground = team.ground_height();
        log.min_gear_clearance.push(
            st.robots
                .iter()
                .zip(&team.robots)
                .enumerate()
                .filter(|(k, _)| !self.lost(*k))
                .map(|(_, (s, r))| s.body.position.z - r.gear_height - ground)
                .fold(f64::INFINITY, f64::min),
        );
    }
}

/// One robot's on-board step replayed in flight, for timing and allocation checks: the agent of
/// robot 1 taken `at` seconds into a flight of the scenario, fed each step its IMU reading at
/// the frozen true state, the other robots' messages re-stamped, and every tenth step its
/// camera detection exposed 32 ms before (the camera's latency: the EKF replays its history).
///
/// The world stands still while the agent's models expect the payload to go on moving, so
/// after a few seconds its payload filter gates every measurement and drifts away: a replay
/// stands for a flight only for a [`AgentReplay::WINDOW`] of steps from its snapshot. Timing
/// therefore runs windows, each from a fresh copy ([`AgentReplay::time`]).
#[derive(Debug, Clone)]
pub struct AgentReplay {
    agent: Agent,
    sensors: Sensors,
    state: crate::dynamics::TeamState,
    messages: Vec<Message>,
    detection: Detection,
    time: f64,
    steps: usize,
}

impl AgentReplay {
    /// The replay from `at` s into `scenario`'s flight (`pixels` mode; robot 1 must see its
    /// tag then).
    pub fn in_flight(scenario: &Scenario, at: f64) -> Result<Self> {
        let mut world = World::new(scenario)?;
        world.run_until(at, &mut FlightLog::default())?;
        let state = world.plant.state().clone();
        let time = state.time;
        let messages = world.agents[1..]
            .iter()
            .map(|a| a.clone().control(time, None).map(|c| c.message))
            .collect::<Result<Vec<_>>>()?;
        let mut sensors = world.sensors.clone();
        let detection = sensors.camera(&state, 0).ok_or_else(|| {
            Error::InvalidInput(format!(
                "robot 1 does not see its tag {at} s into the flight"
            ))
        })?;
        Ok(Self {
            agent: world.agents[0].clone(),
            sensors,
            state,
            messages,
            detection,
            time,
            steps: 0,
        })
    }

    /// One control period of the agent: returns its rotor speeds.
    pub fn step(&mut self) -> Result<[f64; 4]> {
        let period = 1.0 / self.agent.control_rate();
        self.time += period;
        self.steps += 1;
        let t = self.time;
        let mut reading = self.sensors.imu(&self.state, 0);
        reading.stamp = t;
        self.agent.on_imu(&reading)?;
        for m in &self.messages {
            self.agent.on_message(&Message { stamp: t, ..*m });
        }
        if self.steps.is_multiple_of(10) {
            self.agent.on_detection(&Detection {
                stamp: t - 0.032,
                ..self.detection
            })?;
        }
        Ok(self.agent.control(t, None)?.rotor_speeds)
    }

    /// Steps a replay stands for a flight from its snapshot (one second at 250 Hz): over them
    /// its payload filter's 1σ stays within twice its value in flight.
    pub const WINDOW: usize = 250;

    /// Wall time of `steps` steps, in windows of [`AgentReplay::WINDOW`] each run from a copy
    /// of this replay made before its clock starts.
    pub fn time(&self, steps: usize) -> Result<std::time::Duration> {
        let mut total = std::time::Duration::ZERO;
        let mut left = steps;
        while left > 0 {
            let n = left.min(Self::WINDOW);
            let mut copy = self.clone();
            let start = std::time::Instant::now();
            for _ in 0..n {
                std::hint::black_box(copy.step()?);
            }
            total += start.elapsed();
            left -= n;
        }
        Ok(total)
    }

    /// Whether the payload filter is still as sure of the payload as in flight: its position
    /// 1σ within twice the snapshot's (a check of a replay's window).
    #[must_use]
    pub fn healthy(&self, snapshot: &AgentReplay) -> bool {
        let sigma = |r: &AgentReplay| {
            r.agent
                .payload_filter()
                .map_or(f64::INFINITY, |f| f.covariance()[(0, 0)].sqrt())
        };
        sigma(self) <= 2.0 * sigma(snapshot)
    }

    /// The agent being replayed.
    #[must_use]
    pub fn agent(&self) -> &Agent {
        &self.agent
    }
}

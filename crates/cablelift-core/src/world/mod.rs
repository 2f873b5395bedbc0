//! The world loop: plant and controllers at their own rates, and the phases of a flight.
//!
//! The controllers read the plant's true state here (`state = "truth"`). Each robot's commands
//! come from its own controllers: a position loop while its cable is slack (rest, take-off,
//! calibration), then the payload controller (6)–(8), the allocation (9)–(10), the cable
//! controller (11)–(16), the attitude controller (13) and the rotor mixer.

use nalgebra::{Rotation3, Vector3};

use crate::control::mixer::Mixer;
use crate::control::robot::{
    attach_acceleration, attitude_for_thrust, attitude_moment, cable_thrust, position_thrust,
    CableState, CableTarget,
};
use crate::control::{
    Allocation, Circle, FlatOutput, Lissajous, MinSnapSegment, PayloadController, PayloadPose,
    PayloadTarget, Reference,
};
use crate::error::{Error, Result};
use crate::model::{Scenario, Trajectory};
use crate::sim::{AnalyticPlant, Plant};

/// The phases of a flight, in order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    /// Robots hold their start positions, cables slack.
    Rest,
    /// Robots climb until every cable is taut.
    Takeoff,
    /// Cables taut, payload still on the ground (VIO offsets are measured here on board).
    Calibration,
    /// The payload rises to the trajectory's height.
    Lift,
    /// The payload moves to the trajectory's start, arriving with its velocity.
    Transfer,
    /// The trajectory (the metrics window).
    Fly,
    /// Down to the ground.
    Land,
    /// Landed.
    Done,
}

/// The scenario's trajectory as a reference.
#[derive(Debug, Clone, Copy)]
enum Flight {
    Hold(FlatOutput, f64),
    Circle(Circle),
    Lissajous(Lissajous),
}

impl Flight {
    fn new(trajectory: &Trajectory) -> Self {
        match trajectory {
            Trajectory::Hover(h) => {
                Flight::Hold(FlatOutput::rest(Vector3::from(h.position), 0.0), h.duration)
            }
            Trajectory::Circle(c) => Flight::Circle(Circle {
                radius: c.radius,
                period: c.period,
                height: c.height,
                periods: c.periods,
            }),
            Trajectory::Lissajous(l) => Flight::Lissajous(Lissajous {
                ax: l.ax,
                ay: l.ay,
                period: l.period,
                height: l.height,
                periods: l.periods,
            }),
        }
    }
}

impl Reference for Flight {
    fn sample(&self, t: f64) -> FlatOutput {
        match self {
            Flight::Hold(p, _) => *p,
            Flight::Circle(c) => c.sample(t),
            Flight::Lissajous(l) => l.sample(t),
        }
    }

    fn duration(&self) -> f64 {
        match self {
            Flight::Hold(_, d) => *d,
            Flight::Circle(c) => c.duration(),
            Flight::Lissajous(l) => l.duration(),
        }
    }
}

/// Time the payload is held on the ground after the landing segment before the flight ends, s.
const SETTLE: f64 = 1.0;

/// How long the climb of the take-off takes to reach its speed, s.
const CLIMB_RAMP: f64 = 1.0;

/// Height gained, and its first three derivatives, `t` seconds into a climb that reaches
/// `speed` after [`CLIMB_RAMP`] seconds: the speed follows the smoothstep
/// S(x) = 35x⁴ − 84x⁵ + 70x⁶ − 20x⁷, whose first three derivatives vanish at both ends, so the
/// commanded position is continuous to the snap at the start and at the end of the ramp.
fn climb_profile(speed: f64, t: f64) -> (f64, f64, f64, f64) {
    let x = (t / CLIMB_RAMP).clamp(0.0, 1.0);
    let (s, ds, dds) = smoothstep(x);
    let (ds, dds) = (ds / CLIMB_RAMP, dds / (CLIMB_RAMP * CLIMB_RAMP));
    // ∫₀ˣ S = 7x⁵ − 14x⁶ + 10x⁷ − 2.5x⁸, which is ½ at x = 1.
    let integral = x.powi(5) * (7.0 - 14.0 * x + 10.0 * x * x - 2.5 * x.powi(3));
    let beyond = (t - CLIMB_RAMP).max(0.0);
    (
        speed * (CLIMB_RAMP * integral + beyond),
        speed * s,
        speed * ds,
        speed * dds,
    )
}

/// S(x) = 35x⁴ − 84x⁵ + 70x⁶ − 20x⁷ on [0, 1] and its first two derivatives: from 0 to 1 with
/// its first three derivatives zero at both ends.
fn smoothstep(x: f64) -> (f64, f64, f64) {
    let x = x.clamp(0.0, 1.0);
    (
        x.powi(4) * (35.0 - 84.0 * x + 70.0 * x * x - 20.0 * x.powi(3)),
        x.powi(3) * (140.0 - 420.0 * x + 420.0 * x * x - 140.0 * x.powi(3)),
        x * x * (420.0 - 1680.0 * x + 2100.0 * x * x - 840.0 * x.powi(3)),
    )
}

/// From `from` to `to` over `duration` s about one body axis, smoothstep in time: the
/// attitude `t` s in, with its body rate and rate derivative.
fn attitude_blend(
    from: &Rotation3<f64>,
    to: &Rotation3<f64>,
    t: f64,
    duration: f64,
) -> (Rotation3<f64>, Vector3<f64>, Vector3<f64>) {
    let axis = (from.inverse() * to).scaled_axis();
    let (s, ds, dds) = smoothstep(t / duration.max(1e-9));
    let d = duration.max(1e-9);
    (
        from * Rotation3::new(axis * s),
        axis * (ds / d),
        axis * (dds / (d * d)),
    )
}

/// One row per control step.
#[derive(Debug, Clone, Default)]
pub struct FlightLog {
    /// s
    pub time: Vec<f64>,
    pub phase: Vec<Option<Phase>>,
    /// m, in I
    pub payload_position: Vec<Vector3<f64>>,
    pub payload_position_des: Vec<Vector3<f64>>,
    /// roll, pitch, yaw (rad), and the reference's
    pub payload_rpy: Vec<Vector3<f64>>,
    pub payload_rpy_des: Vec<Vector3<f64>>,
    /// N, one per robot
    pub cable_tension: Vec<Vec<f64>>,
    pub cable_taut: Vec<Vec<bool>>,
    /// Whether any rotor of any robot was at its speed limit (within 0.1 %).
    pub rotor_at_limit: Vec<bool>,
    /// Smallest distance between two robots' centres, m.
    pub min_robot_distance: Vec<f64>,
    /// Lowest height of a robot's landing gear above the ground, m.
    pub min_gear_clearance: Vec<f64>,
    /// Largest angle of a cable from vertical, rad.
    pub max_cable_angle: Vec<f64>,
}

/// Tracking over the `Fly` phase.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlightSummary {
    /// RMSE of x, y, z (m) and roll, pitch, yaw (rad).
    pub rmse: [f64; 6],
    /// Share of the window with a rotor at its speed limit.
    pub saturated_fraction: f64,
    /// Whether every cable was taut at every step of the window.
    pub all_taut: bool,
    /// Over the whole flight: closest approach of two robots (m), lowest gear clearance (m).
    pub min_robot_distance: f64,
    pub min_gear_clearance: f64,
    /// Largest cable angle from vertical in the window, rad.
    pub max_cable_angle: f64,
    /// (start, end) of the window, s.
    pub window: (f64, f64),
    /// The last phase reached.
    pub last_phase: Phase,
}

impl FlightLog {
    /// The tracking summary over the `Fly` phase.
    #[must_use]
    pub fn summary(&self) -> FlightSummary {
        let fly: Vec<usize> = (0..self.time.len())
            .filter(|&i| self.phase[i] == Some(Phase::Fly))
            .collect();
        let n = fly.len().max(1) as f64;
        let mut sq = [0.0; 6];
        for &i in &fly {
            let e = self.payload_position_des[i] - self.payload_position[i];
            for a in 0..3 {
                sq[a] += e[a] * e[a];
                // Angle differences wrapped to (−π, π].
                let d = self.payload_rpy[i][a] - self.payload_rpy_des[i][a];
                let d = (d + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI)
                    - std::f64::consts::PI;
                sq[3 + a] += d * d;
            }
        }
        FlightSummary {
            rmse: sq.map(|s| (s / n).sqrt()),
            saturated_fraction: fly.iter().filter(|&&i| self.rotor_at_limit[i]).count() as f64 / n,
            all_taut: fly.iter().all(|&i| self.cable_taut[i].iter().all(|t| *t)),
            min_robot_distance: self
                .min_robot_distance
                .iter()
                .copied()
                .fold(f64::INFINITY, f64::min),
            min_gear_clearance: self
                .min_gear_clearance
                .iter()
                .copied()
                .fold(f64::INFINITY, f64::min),
            max_cable_angle: fly
                .iter()
                .map(|&i| self.max_cable_angle[i])
                .fold(0.0, f64::max),
            window: (
                fly.first().map_or(0.0, |&i| self.time[i]),
                fly.last().map_or(0.0, |&i| self.time[i]),
            ),
            last_phase: self
                .phase
                .iter()
                .rev()
                .find_map(|p| *p)
                .unwrap_or(Phase::Rest),
        }
    }
}

/// A robot's desired attitude at the last control step (none yet) and its rate, rad/s.
type DesiredAttitude = (Option<Rotation3<f64>>, Vector3<f64>);

/// Plant, controllers and the phase machine of one flight.
pub struct World {
    scenario: Scenario,
    plant: AnalyticPlant,
    mixers: Vec<Mixer>,
    allocation: Allocation,
    rho: Vec<Vector3<f64>>,
    payload_controller: PayloadController,
    flight: Flight,
    phase: Phase,
    phase_start: f64,
    segment: Option<MinSnapSegment>,
    hold: Vec<Vector3<f64>>,
    commands: Vec<[f64; 4]>,
    steps_per_control: usize,
    taut_streak: usize,
    mu: Vec<Vector3<f64>>,
    mu_dot: Vec<Vector3<f64>>,
    mu_ddot: Vec<Vector3<f64>>,
    work: Vec<Vector3<f64>>,
    /// Each robot's thrust vector for this control step, N in I.
    thrusts: Vec<Vector3<f64>>,
    /// Reference of the payload at the last control step.
    reference: FlatOutput,
    /// Whether ξ̇_des and ω̇_des are fed forward from the trajectory (else zero).
    cable_feedforward: bool,
    /// The payload's attitude along the trajectory, and its reference at the last step.
    flight_attitude: Rotation3<f64>,
    attitude_reference: Rotation3<f64>,
    /// Whether Ω̇_L in (16) is the one the payload controller asks for (else the desired).
    implied_payload_alpha: bool,
    /// With attitude-rate feed-forward: each robot's last desired attitude and rate.
    attitude_history: Option<Vec<DesiredAttitude>>,
}

impl World {
    pub fn new(scenario: &Scenario) -> Result<Self> {
        if scenario.state == crate::model::StateSource::Estimated {
            return Err(Error::InvalidInput(
                "state = \"estimated\" needs the robots' on-board estimators, which this version \
                 does not have yet: fly with state = \"truth\""
                    .into(),
            ));
        }
        let plant = AnalyticPlant::new(scenario)?;
        let team = &scenario.team;
        let rho: Vec<Vector3<f64>> = team.robots.iter().map(|r| r.attach_point).collect();
        let n = team.len();
        let steps_per_control = scenario
            .steps_per_period(scenario.rates.control)
            .ok_or_else(|| {
                Error::InvalidInput("the control rate does not divide the physics rate".into())
            })? as usize;
        let hold = plant
            .state()
            .robots
            .iter()
            .map(|r| r.body.position)
            .collect();
        let commands = plant
            .state()
            .robots
            .iter()
            .map(|r| r.rotor_speeds)
            .collect();
        Ok(Self {
            mixers: team.robots.iter().map(Mixer::new).collect(),
            allocation: Allocation::new(&rho)?,
            payload_controller: PayloadController::new(
                &scenario.gains.payload,
                team.payload.mass,
                team.payload.inertia,
                scenario.physics.gravity,
            ),
            flight: Flight::new(&scenario.trajectory),
            phase: Phase::Rest,
            phase_start: 0.0,
            segment: None,
            hold,
            commands,
            steps_per_control,
            taut_streak: 0,
            mu: vec![Vector3::zeros(); n],
            mu_dot: vec![Vector3::zeros(); n],
            mu_ddot: vec![Vector3::zeros(); n],
            work: vec![Vector3::zeros(); 3 * n],
            thrusts: vec![Vector3::zeros(); n],
            reference: FlatOutput::rest(Vector3::zeros(), 0.0),
            cable_feedforward: true,
            attitude_history: None,
            implied_payload_alpha: false,
            flight_attitude: {
                let [r, p, y] = scenario.trajectory.attitude();
                Rotation3::from_euler_angles(r, p, y)
            },
            attitude_reference: Rotation3::identity(),
            rho,
            scenario: scenario.clone(),
            plant,
        })
    }

    /// The same flight with the desired cable rates ξ̇_des, ω̇_des set to zero instead of fed
    /// forward from the trajectory: the choice the paper leaves open, for measuring what the
    /// feed-forward is worth.
    #[must_use]
    pub fn without_cable_feedforward(mut self) -> Self {
        self.cable_feedforward = false;
        self
    }

    /// The same flight with each robot's desired body rate and its derivative in (13) taken
    /// from the change of its desired attitude between control steps, instead of zero.
    #[must_use]
    pub fn with_attitude_rate_feedforward(mut self) -> Self {
        self.attitude_history = Some(vec![(None, Vector3::zeros()); self.scenario.team.len()]);
        self
    }

    /// The same flight with Ω̇_L in (16) taken from the payload controller's moment,
    /// `J_L⁻¹ (M_des − Ω × J_L Ω)`, instead of the desired angular acceleration.
    #[must_use]
    pub fn with_implied_payload_angular_acceleration(mut self) -> Self {
        self.implied_payload_alpha = true;
        self
    }

    /// The plant (its state, tensions).
    #[must_use]
    pub fn plant(&self) -> &AnalyticPlant {
        &self.plant
    }

    /// The current phase.
    #[must_use]
    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// Flies every phase and returns the log (one row per control step).
    pub fn run(&mut self) -> Result<FlightLog> {
        let mut log = FlightLog::default();
        let limit = 600.0; // s: a flight that never lands is stopped and reported
        while self.phase != Phase::Done {
            if self.plant.state().time > limit {
                return Err(Error::InvalidInput(format!(
                    "the flight did not finish within {limit} s (stuck in {:?})",
                    self.phase
                )));
            }
            self.control_step()?;
            self.plant.step(&self.commands, self.steps_per_control)?;
            self.record(&mut log);
        }
        Ok(log)
    }

    fn record(&self, log: &mut FlightLog) {
        let st = self.plant.state();
        let team = &self.scenario.team;
        log.time.push(st.time);
        log.phase.push(Some(self.phase));
        log.payload_position.push(st.payload.position);
        log.payload_position_des.push(self.reference.position);
        let (r, p, y) = st.payload.orientation.euler_angles();
        log.payload_rpy.push(Vector3::new(r, p, y));
        let (r, p, y) = self.attitude_reference.euler_angles();
        log.payload_rpy_des.push(Vector3::new(r, p, y));
        log.cable_tension.push(self.plant.cable_tensions().to_vec());
        log.cable_taut.push(self.plant.cable_taut().to_vec());
        log.rotor_at_limit
            .push(st.robots.iter().zip(&team.robots).any(|(s, r)| {
                s.rotor_speeds
                    .iter()
                    .any(|&w| w >= r.rotor.speed_max * 0.999)
            }));
        let mut closest = f64::INFINITY;
        for i in 0..st.robots.len() {
            for j in i + 1..st.robots.len() {
                closest =
                    closest.min((st.robots[i].body.position - st.robots[j].body.position).norm());
            }
        }
        log.min_robot_distance.push(closest);
        let r_l = st.payload.orientation;
        log.max_cable_angle.push(
            st.robots
                .iter()
                .zip(&team.robots)
                .map(|(s, r)| {
                    let up = s.body.position - (st.payload.position + r_l * r.attach_point);
                    up.xy().norm().atan2(up.z)
                })
                .fold(0.0, f64::max),
        );
        let ground = team.ground_height();
        log.min_gear_clearance.push(
            st.robots
                .iter()
                .zip(&team.robots)
                .map(|(s, r)| s.body.position.z - r.gear_height - ground)
                .fold(f64::INFINITY, f64::min),
        );
    }

    fn enter(&mut self, phase: Phase) {
        self.phase = phase;
        self.phase_start = self.plant.state().time;
        let st = self.plant.state();
        let payload_now = FlatOutput::rest(st.payload.position, 0.0);
        let phases = &self.scenario.phases;
        self.segment = match phase {
            Phase::Lift => {
                self.payload_controller.reset();
                let start = self.flight.sample(0.0);
                let top = Vector3::new(
                    st.payload.position.x,
                    st.payload.position.y,
                    start.position.z,
                );
                Some(MinSnapSegment::new(
                    &payload_now,
                    &FlatOutput::rest(top, 0.0),
                    phases.lift,
                ))
            }
            Phase::Transfer => {
                let from = FlatOutput::rest(self.reference.position, 0.0);
                Some(MinSnapSegment::new(
                    &from,
                    &self.flight.sample(0.0),
                    phases.transfer.max(1e-3),
                ))
            }
            Phase::Land => {
                let from = self.flight.sample(self.flight.duration());
                let mut down = from.position;
                down.z = 0.0;
                Some(MinSnapSegment::new(
                    &from,
                    &FlatOutput::rest(down, 0.0),
                    phases.landing,
                ))
            }
            _ => None,
        };
        if matches!(phase, Phase::Calibration) {
            self.hold = st.robots.iter().map(|r| r.body.position).collect();
        }
    }

    /// The phase machine and every robot's commands for the next control period.
    fn control_step(&mut self) -> Result<()> {
        let t = self.plant.state().time;
        let since = t - self.phase_start;
        let phases = self.scenario.phases.clone();
        let n = self.scenario.team.len();
        let share = self.scenario.team.payload.mass * self.scenario.physics.gravity / n as f64;
        // Taut: every cable carries at least a tenth of its share, for 5 control steps running.
        let taut = self.plant.cable_tensions().iter().all(|&t| t > 0.1 * share);
        self.taut_streak = if taut { self.taut_streak + 1 } else { 0 };
        match self.phase {
            Phase::Rest if since >= phases.rest => self.enter(Phase::Takeoff),
            Phase::Takeoff if self.taut_streak >= 5 => self.enter(Phase::Calibration),
            Phase::Calibration if since >= phases.calibration => self.enter(Phase::Lift),
            Phase::Lift if since >= phases.lift => self.enter(Phase::Transfer),
            Phase::Transfer if since >= phases.transfer => self.enter(Phase::Fly),
            Phase::Fly if since >= self.flight.duration() => {
                if phases.land {
                    self.enter(Phase::Land)
                } else {
                    self.enter(Phase::Done)
                }
            }
            Phase::Land if since >= phases.landing + SETTLE => self.enter(Phase::Done),
            _ => {}
        }
        let since = self.plant.state().time - self.phase_start;
        match self.phase {
            Phase::Rest | Phase::Takeoff | Phase::Calibration | Phase::Done => {
                let climb = if self.phase == Phase::Takeoff {
                    phases.takeoff_speed
                } else {
                    0.0
                };
                self.robots_hold(climb, since);
                self.reference = FlatOutput::rest(self.plant.state().payload.position, 0.0);
            }
            Phase::Lift | Phase::Transfer | Phase::Land => {
                let reference = self
                    .segment
                    .expect("set on entering the phase")
                    .sample(since);
                let level = Rotation3::identity();
                let attitude = match self.phase {
                    Phase::Transfer => {
                        attitude_blend(&level, &self.flight_attitude, since, phases.transfer)
                    }
                    Phase::Land => {
                        attitude_blend(&self.flight_attitude, &level, since, phases.landing)
                    }
                    _ => (level, Vector3::zeros(), Vector3::zeros()),
                };
                self.fly_payload(&reference, attitude);
            }
            Phase::Fly => {
                let reference = self.flight.sample(since);
                let attitude = (self.flight_attitude, Vector3::zeros(), Vector3::zeros());
                self.fly_payload(&reference, attitude);
            }
        }
        Ok(())
    }

    /// Each robot's own position loop: hold (rising at `climb` m/s).
    fn robots_hold(&mut self, climb: f64, since: f64) {
        let st = self.plant.state();
        let g = self.scenario.physics.gravity;
        let gains = &self.scenario.gains;
        for k in 0..st.robots.len() {
            let spec = &self.scenario.team.robots[k];
            let body = &st.robots[k].body;
            let mut target = FlatOutput::rest(self.hold[k], 0.0);
            let (dz, vz, az, jz) = climb_profile(climb, since);
            target.position.z += dz;
            target.velocity.z = vz;
            target.acceleration.z = az;
            target.jerk.z = jz;
            self.thrusts[k] = position_thrust(
                &gains.cable,
                spec.mass,
                g,
                &body.position,
                &body.velocity,
                &target,
            );
        }
        self.command_robots();
    }

    /// Every robot's rotor speeds from its thrust vector in `thrusts`.
    fn command_robots(&mut self) {
        for k in 0..self.thrusts.len() {
            let u = self.thrusts[k];
            self.commands[k] = self.robot_commands(k, &u);
        }
    }

    /// The payload controller, allocation and each robot's cable controller.
    fn fly_payload(
        &mut self,
        reference: &FlatOutput,
        attitude: (Rotation3<f64>, Vector3<f64>, Vector3<f64>),
    ) {
        self.reference = *reference;
        self.attitude_reference = attitude.0;
        let dt = 1.0 / self.scenario.rates.control;
        let st = self.plant.state().clone();
        let team = &self.scenario.team;
        let r_l = st.payload.orientation.to_rotation_matrix();
        let pose = PayloadPose {
            position: st.payload.position,
            velocity: st.payload.velocity,
            attitude: r_l,
            angular_velocity: st.payload.angular_velocity,
        };
        let target = PayloadTarget {
            position: reference.position,
            velocity: reference.velocity,
            acceleration: reference.acceleration,
            attitude: attitude.0,
            angular_velocity: attitude.1,
            angular_acceleration: attitude.2,
        };
        let cmd = self.payload_controller.update(&pose, &target, dt);
        let m_l = team.payload.mass;
        match self.scenario.gains.allocation.max_cable_angle {
            Some(angle) => {
                self.allocation.distribute_within_angle(
                    &self.rho,
                    &r_l,
                    &cmd.force,
                    &cmd.moment,
                    angle,
                    &mut self.mu,
                    &mut self.work,
                );
            }
            None => {
                self.allocation
                    .distribute(&self.rho, &r_l, &cmd.force, &cmd.moment, &mut self.mu)
            }
        }
        // Rates of μ_des from the trajectory: the allocation is linear in the force.
        let (jerk, snap) = if self.cable_feedforward {
            (reference.jerk * m_l, reference.snap * m_l)
        } else {
            (Vector3::zeros(), Vector3::zeros())
        };
        let none = Vector3::zeros();
        self.allocation
            .distribute(&self.rho, &r_l, &jerk, &none, &mut self.mu_dot);
        self.allocation
            .distribute(&self.rho, &r_l, &snap, &none, &mut self.mu_ddot);
        // Ω̇_L in (16): the desired one (zero for a level payload), or the one the payload
        // controller's moment asks for, J_L⁻¹ (M_des − Ω × J_L Ω).
        let alpha = if self.implied_payload_alpha {
            let w = &st.payload.angular_velocity;
            team.payload
                .inertia
                .try_inverse()
                .map_or(Vector3::zeros(), |inv| {
                    inv * (cmd.moment - w.cross(&(team.payload.inertia * w)))
                })
        } else {
            // The desired angular acceleration, in L.
            r_l.inverse() * (attitude.0 * attitude.2)
        };
        for k in 0..team.len() {
            let spec = &team.robots[k];
            let body = &st.robots[k].body;
            let attach = st.payload.position + r_l * spec.attach_point;
            let attach_velocity =
                st.payload.velocity + r_l * st.payload.angular_velocity.cross(&spec.attach_point);
            let offset = attach - body.position;
            let xi = offset.normalize();
            let xi_dot = crate::math::project_tangent(&xi, &(attach_velocity - body.velocity))
                / offset.norm();
            let cable = CableState {
                direction: xi,
                rate: xi.cross(&xi_dot),
            };
            let u = match CableTarget::new(self.mu[k], self.mu_dot[k], self.mu_ddot[k]) {
                Some(target) => {
                    let a_kc = attach_acceleration(
                        &cmd.acceleration,
                        &r_l,
                        &st.payload.angular_velocity,
                        &alpha,
                        &spec.attach_point,
                    );
                    cable_thrust(
                        &self.scenario.gains.cable,
                        spec.mass,
                        spec.cable_length,
                        &cable,
                        &target,
                        &a_kc,
                    )
                }
                None => Vector3::z() * spec.mass * self.scenario.physics.gravity,
            };
            self.thrusts[k] = u;
        }
        self.command_robots();
    }

    /// Thrust vector → desired attitude → moment → rotor speeds.
    fn robot_commands(&mut self, k: usize, u: &Vector3<f64>) -> [f64; 4] {
        let body = &self.plant.state().robots[k].body;
        let spec = &self.scenario.team.robots[k];
        let attitude = body.orientation.to_rotation_matrix();
        let target = attitude_for_thrust(u, 0.0);
        let thrust = u.dot(&(attitude * Vector3::z()));
        let (rate, rate_dot) = match (&mut self.attitude_history, self.steps_per_control) {
            (Some(history), steps) => {
                // Ω_des = log(R_prevᵀ R_des)^∨ / dt and its difference, both in R_des's frame.
                let dt = steps as f64 * self.scenario.physics_step();
                let (previous, previous_rate) = history[k];
                let rate = previous.map_or(Vector3::zeros(), |p: Rotation3<f64>| {
                    (p.inverse() * target).scaled_axis() / dt
                });
                let rate_dot = previous.map_or(Vector3::zeros(), |_| (rate - previous_rate) / dt);
                history[k] = (Some(target), rate);
                (rate, rate_dot)
            }
            (None, _) => (Vector3::zeros(), Vector3::zeros()),
        };
        let moment = attitude_moment(
            &self.scenario.gains.robot,
            &spec.inertia,
            &attitude,
            &body.angular_velocity,
            &target,
            &rate,
            &rate_dot,
        );
        self.mixers[k].speeds(thrust, &moment)
    }
}

#[cfg(test)]
mod tests {
    use super::climb_profile;

    #[test]
    fn the_climb_is_smooth_and_reaches_its_speed() {
        let v = 0.3;
        // Derivatives agree with finite differences; everything starts at zero.
        assert_eq!(climb_profile(v, 0.0), (0.0, 0.0, 0.0, 0.0));
        let h = 1e-6;
        for t in [0.2, 0.5, 0.9, 1.5] {
            let (z0, v0, a0, _) = climb_profile(v, t - h);
            let (z1, v1, a1, _) = climb_profile(v, t + h);
            let (_, vm, am, jm) = climb_profile(v, t);
            assert!(((z1 - z0) / (2.0 * h) - vm).abs() < 1e-8);
            assert!(((v1 - v0) / (2.0 * h) - am).abs() < 1e-7);
            assert!(((a1 - a0) / (2.0 * h) - jm).abs() < 1e-5);
        }
        // At full speed after the ramp, having climbed v·T/2 during it.
        let (z, speed, a, j) = climb_profile(v, 2.0);
        assert!((speed - v).abs() < 1e-12 && a.abs() < 1e-12 && j.abs() < 1e-12);
        assert!((z - (v * 0.5 + v * 1.0)).abs() < 1e-12);
    }
}

//! The analytic plant: the maximal-coordinate model stepped at the physics rate.
//!
//! One step (semi-implicit Euler with a velocity-level constraint solve):
//! 1. external forces at the start of the step (gravity, rotor thrust and moments, air drag in
//!    the wind) give free velocities `V*`; rotor speeds then follow their commands;
//! 2. every cable and contact that could close within the step becomes a row; the impulses
//!    `Λ ≥ 0` solve `K Λ + J V* + (g + ½ dt² J̇V)/dt ≥ 0 ⊥ Λ ≥ 0`, i.e. no constraint ends the
//!    step violated to second order. A cable that tautens while its ends separate is stopped
//!    by this impulse (inelastic), cables that tauten together are solved together, and a
//!    small drift is taken back in the next step, so length errors do not accumulate;
//! 3. positions move with the new velocities, attitudes by the exponential map on SO(3);
//!    each body's angular momentum in I is carried through the rotation unchanged, which makes
//!    the gyroscopic term exact and keeps total angular momentum conserved when no external
//!    torque acts.
//!
//! With `physics.cables = "elastic"` the cables are no rows: each pulls with its spring and
//! damper's tension (`dynamics::elastic`) as an external force in step 1, and only contacts
//! remain for step 2; the inextensible cables are that model's stiff limit.
//!
//! Cable tensions are the impulses over the step (elastic: the springs' tensions). Constraint impulses are internal, so linear
//! and angular momentum are conserved to rounding without gravity, rotors, drag and ground.
//! The ground is frictionless.

use std::sync::Arc;

use nalgebra::{Matrix2, Matrix3, UnitQuaternion, Vector2, Vector3};
use rand::{Rng, SeedableRng};
use rand_distr::StandardNormal;
use rand_xoshiro::Xoshiro256PlusPlus;

use crate::dynamics::aero::Aerodynamics;
use crate::dynamics::elastic::ElasticCables;
use crate::dynamics::lcp::Lcp;
use crate::dynamics::maximal::{
    cable_row, payload_contact_row, robot_contact_row, ConstraintKind, InverseMass, PayloadFrame,
    Row, NO_ROBOT,
};
use crate::dynamics::quadrotor::{
    commanded_speed, rotor_position, rotor_step, rotor_wrench, speed_for_thrust,
};
use crate::dynamics::{BodyState, RobotState, TeamState};
use crate::error::{Error, Result};
use crate::model::{CableModel, Drag, Scenario};

use super::wind::WindField;

/// Mixed into the seed for the rotors' thrust fluctuation ("thrustnz" in ASCII).
const THRUST_NOISE_STREAM: u64 = 0x7468_7275_7374_6e7a;

/// The constants of the analytic plant's constraint solver. The defaults are those every
/// scenario is simulated with; a study of the solver itself may change them
/// ([`AnalyticPlant::with_parameters`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolverParameters {
    /// A constraint whose predicted gap at the end of the step is below this joins the step's
    /// problem, m. Rows that stay open get no impulse, so a generous margin costs only time.
    pub speculative_margin: f64,
    /// Largest speed at which a violated constraint is pushed back, m/s. Drift in flight is of
    /// the order of 1e-9 m and is taken back in one step; a state set with a cable far beyond
    /// its length is brought back gradually instead of with an impulse that would throw the
    /// bodies.
    pub max_correction_speed: f64,
    /// A step whose impulses move a predicted gap by more than this (m) takes its second-order
    /// terms again: 1 % of the micrometre a taut cable may stretch, and well above what steady
    /// flight produces (a few nanometres), where the step stays a single solve.
    pub refinement_tolerance: f64,
    /// Most times the second-order terms are taken again within one step.
    pub max_refinements: usize,
    /// Relative diagonal regularisation of contact rows: four or more contact points on one
    /// flat payload are linearly dependent, which would make K singular.
    pub contact_regularization: f64,
}

impl Default for SolverParameters {
    fn default() -> Self {
        Self {
            speculative_margin: 1e-4,
            max_correction_speed: 0.05,
            refinement_tolerance: 1e-8,
            max_refinements: 2,
            contact_regularization: 1e-9,
        }
    }
}

impl SolverParameters {
    /// Refused (`InvalidInput`, naming the field) unless every length, speed and tolerance is
    /// positive and finite and the regularisation is in [0, 1).
    pub fn check(&self) -> Result<()> {
        for (name, v) in [
            ("speculative_margin", self.speculative_margin),
            ("max_correction_speed", self.max_correction_speed),
            ("refinement_tolerance", self.refinement_tolerance),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::InvalidInput(format!(
                    "solver parameter {name} must be positive and finite, got {v}"
                )));
            }
        }
        if !(0.0..1.0).contains(&self.contact_regularization) {
            return Err(Error::InvalidInput(format!(
                "solver parameter contact_regularization must be in [0, 1), got {}",
                self.contact_regularization
            )));
        }
        Ok(())
    }
}

/// What a plant offers whatever its physics.
pub trait Plant {
    /// The scenario it simulates.
    fn scenario(&self) -> &Scenario;
    /// The state now.
    fn state(&self) -> &TeamState;
    /// Replaces the state (validated: sizes, finite numbers, unit quaternions).
    fn set_state(&mut self, state: &TeamState) -> Result<()>;
    /// Runs `steps` physics steps with the same rotor speed commands (rad/s, one row of four
    /// per robot). On error the state is that before the call.
    fn step(&mut self, commands: &[[f64; 4]], steps: usize) -> Result<()>;
    /// Tension of each cable during the last step, N.
    fn cable_tensions(&self) -> &[f64];
    /// Whether each cable was taut (pulling) during the last step.
    fn cable_taut(&self) -> &[bool];
}

/// Counters of the last call to [`Plant::step`].
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct StepReport {
    /// Constraint rows solved in the last step.
    pub rows: usize,
    /// Pivots of the complementarity solver in the last step.
    pub pivots: usize,
}

/// Everything of a plant that evolves (MuJoCo's `mjData`; [`PlantModel`] holds what does
/// not): the bodies' state, the random stream of the gusts and the wind, and the solver's warm
/// start and last tensions. [`AnalyticPlant::restore`] of a copy continues bit for bit as the
/// plant it was taken from would have.
#[derive(Debug, Clone)]
pub struct PlantData {
    state: TeamState,
    rng: Xoshiro256PlusPlus,
    wind: WindField,
    warm: Vec<bool>,
    impulse: Vec<f64>,
    tensions: Vec<f64>,
    taut: Vec<bool>,
    max_stretch: f64,
    /// Each rotor's relative thrust fluctuation now (`[imperfections] thrust_noise`), and the
    /// stream it is drawn from (its own, so that turning it on moves no gust).
    thrust_noise: Vec<[f64; 4]>,
    noise_rng: Xoshiro256PlusPlus,
    /// The jets' pushes as last evaluated, and the steps since (see [`PlantModel`]'s
    /// `downwash_every`).
    downwash: HeldDownwash,
    /// What faults have done to the plant (see [`AnalyticPlant::set_rotor_factor`] and its
    /// neighbours); `None` while nothing has.
    faults: Option<PlantFaults>,
}

/// The plant's share of a flight's faults: each rotor's share of its thrust, the cables that
/// have come free, and a gust added to the wind.
#[derive(Debug, Clone, PartialEq)]
struct PlantFaults {
    rotor_factor: Vec<[f64; 4]>,
    released: Vec<bool>,
    gust: Vector3<f64>,
}

/// The jets' total push on the payload (force in I, moment about its centre of mass in L) and
/// on each robot (I), held between evaluations.
#[derive(Debug, Clone, PartialEq)]
struct HeldDownwash {
    payload_force: Vector3<f64>,
    payload_moment: Vector3<f64>,
    robot_force: Vec<Vector3<f64>>,
    /// Steps since the pushes were evaluated; `None` before the first (or after a new state).
    age: Option<usize>,
}

impl PlantData {
    /// The bodies' state.
    #[must_use]
    pub fn state(&self) -> &TeamState {
        &self.state
    }
}

/// What a plant simulates and never changes (MuJoCo's `mjModel`): the scenario, the step, the
/// constants derived from the team, and the solver's parameters. Shared by every copy of a
/// plant.
#[derive(Debug, Clone)]
pub struct PlantModel {
    scenario: Scenario,
    dt: f64,
    ground: Option<f64>,
    inv: InverseMass,
    rotor_decay: Vec<f64>,
    /// Largest distance of a payload contact point from the centre of mass, m.
    contact_reach: f64,
    payload_inertia: BodyInertia,
    robot_inertia: Vec<BodyInertia>,
    params: SolverParameters,
    /// `exp(−dt/τ)` of the thrust fluctuation and the 1σ of its innovation per step
    /// (`σ √(1 − a²)`, so that its stationary 1σ is the key's); no fluctuation when `None`.
    thrust_noise: Option<(f64, f64)>,
    /// `[imperfections] battery_sag`, 1/s.
    battery_sag: f64,
    /// The cables' springs when `physics.cables = "elastic"`; `None`: inextensible cables.
    elastic: Option<ElasticCables>,
    /// Downwash and ground effect, with `[physics.aerodynamics]`.
    aero: Option<Aerodynamics>,
    /// The jets' pushes are evaluated every this many steps, at the control rate, and held in
    /// between: the rotors' thrust changes no faster than the commands do (and lags them by
    /// their time constant, ~30 ms), and the air a rotor blows takes tens of milliseconds to
    /// cross a 0.5 m cable (its wake leaves at ~2 v_i ≈ 17 m/s and slows as it spreads), so a
    /// push updated every 4 ms follows the jet as closely as the jet follows its rotor, at a
    /// sixth of the cost of evaluating it at every 1500 Hz step.
    downwash_every: usize,
    /// Each robot's rotor positions in its body frame, m.
    rotor_offsets: Vec<[Vector3<f64>; 4]>,
}

impl PlantModel {
    /// The scenario simulated.
    #[must_use]
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// The physics step, s.
    #[must_use]
    pub fn step(&self) -> f64 {
        self.dt
    }

    /// The solver's parameters.
    #[must_use]
    pub fn parameters(&self) -> &SolverParameters {
        &self.params
    }
}

/// The analytic plant of the module documentation.
#[derive(Debug, Clone)]
pub struct AnalyticPlant {
    model: Arc<PlantModel>,
    data: PlantData,
    /// Scratch of one step, rebuilt by each (kept to allocate nothing per step): the state
    /// before it, the constraint rows, K and q of the complementarity problem, its active set,
    /// the solver's workspace and counters.
    backup: TeamState,
    rows: Vec<Row>,
    k: Vec<f64>,
    q: Vec<f64>,
    active: Vec<bool>,
    lcp: Lcp,
    report: StepReport,
    /// Robots' free velocities, kept while the second-order terms are taken again.
    saved_velocity: Vec<Vector3<f64>>,
    /// Each robot's jet this step (origin, axis, thrust) for the downwash.
    jets: Vec<(Vector3<f64>, Vector3<f64>, f64)>,
    /// Each elastic cable's direction this step (robot to attach point).
    pulls: Vec<Vector3<f64>>,
}

impl AnalyticPlant {
    /// The plant at the scenario's start: payload at rest on the ground at the origin with
    /// L = I, each robot at rest `l_k − start_slack` above its attach point with its rotors
    /// holding its own weight.
    pub fn new(scenario: &Scenario) -> Result<Self> {
        Self::with_parameters(scenario, SolverParameters::default())
    }

    /// [`AnalyticPlant::new`] with the solver's parameters `params` (refused, `InvalidInput`,
    /// when [`SolverParameters::check`] refuses them).
    pub fn with_parameters(scenario: &Scenario, params: SolverParameters) -> Result<Self> {
        params.check()?;
        let team = &scenario.team;
        let n = team.len();
        let dt = scenario.physics_step();
        let contacts = team.payload.contact_points.len();
        let capacity = 2 * n + contacts;
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(scenario.seed);
        let wind = WindField::new(&scenario.wind, dt, &mut rng);
        let state = Self::initial_state(scenario);
        let inv = InverseMass::new(team)?;
        let imperfections = &scenario.imperfections;
        let thrust_noise = (imperfections.thrust_noise > 0.0).then(|| {
            let a = (-dt / imperfections.thrust_noise_time_constant).exp();
            (a, imperfections.thrust_noise * (1.0 - a * a).sqrt())
        });
        let mut noise_rng = Xoshiro256PlusPlus::seed_from_u64(scenario.seed ^ THRUST_NOISE_STREAM);
        // The fluctuation starts in its stationary distribution.
        let start: Vec<[f64; 4]> = team
            .robots
            .iter()
            .map(|_| {
                std::array::from_fn(|_| match thrust_noise {
                    Some(_) => {
                        imperfections.thrust_noise * noise_rng.sample::<f64, _>(StandardNormal)
                    }
                    None => 0.0,
                })
            })
            .collect();
        let elastic = match scenario.physics.cables {
            CableModel::Inextensible => None,
            CableModel::Elastic => {
                let stiffness = scenario.physics.cable_stiffness.ok_or_else(|| {
                    Error::InvalidInput("elastic cables need physics.cable_stiffness".into())
                })?;
                Some(ElasticCables::new(
                    team,
                    stiffness,
                    scenario.physics.cable_damping.unwrap_or(0.0),
                ))
            }
        };
        let aero = scenario.physics.aerodynamics.as_ref().map(|a| {
            Aerodynamics::new(
                team,
                a.rotor_radius,
                a.spread,
                a.downwash,
                a.ground_effect,
                a.payload_drag_coefficient,
                a.robot_drag_coefficient,
            )
        });
        let rates = &scenario.rates;
        let downwash_every = ((rates.physics / rates.control).round() as usize).max(1);
        let model = PlantModel {
            aero,
            downwash_every,
            rotor_offsets: team
                .robots
                .iter()
                .map(|r| std::array::from_fn(|i| rotor_position(r.arm_length, i)))
                .collect(),
            elastic,
            thrust_noise,
            battery_sag: imperfections.battery_sag,
            payload_inertia: BodyInertia::new(&team.payload.inertia, &inv.payload_inertia),
            robot_inertia: team
                .robots
                .iter()
                .zip(&inv.robot_inertia)
                .map(|(r, i)| BodyInertia::new(&r.inertia, i))
                .collect(),
            scenario: scenario.clone(),
            dt,
            ground: scenario.physics.ground.then(|| team.ground_height()),
            inv,
            rotor_decay: team
                .robots
                .iter()
                .map(|r| (-dt / r.rotor.time_constant).exp())
                .collect(),
            contact_reach: team
                .payload
                .contact_points
                .iter()
                .map(|c| c.norm())
                .fold(0.0, f64::max),
            params,
        };
        Ok(Self {
            model: Arc::new(model),
            backup: state.clone(),
            data: PlantData {
                state,
                rng,
                wind,
                impulse: vec![0.0; capacity],
                warm: vec![false; capacity],
                tensions: vec![0.0; n],
                taut: vec![false; n],
                max_stretch: 0.0,
                thrust_noise: start,
                noise_rng,
                downwash: HeldDownwash {
                    payload_force: Vector3::zeros(),
                    payload_moment: Vector3::zeros(),
                    robot_force: vec![Vector3::zeros(); n],
                    age: None,
                },
                faults: None,
            },
            rows: Vec::with_capacity(capacity),
            k: vec![0.0; capacity * capacity],
            q: vec![0.0; capacity],
            active: vec![false; capacity],
            lcp: Lcp::with_capacity(capacity),
            saved_velocity: vec![Vector3::zeros(); n],
            jets: vec![(Vector3::zeros(), Vector3::zeros(), 0.0); n],
            pulls: vec![Vector3::zeros(); n],
            report: StepReport::default(),
        })
    }

    fn faults_mut(&mut self) -> &mut PlantFaults {
        let n = self.model.scenario.team.len();
        self.data.faults.get_or_insert_with(|| PlantFaults {
            rotor_factor: vec![[1.0; 4]; n],
            released: vec![false; n],
            gust: Vector3::zeros(),
        })
    }

    /// Rotor `rotor` of robot `k` gives `factor` of its thrust and drag moment from now on (a
    /// fault: 0 is a lost rotor, 1 a sound one). `InvalidInput` for no such rotor or a factor
    /// outside [0, 1].
    pub fn set_rotor_factor(&mut self, k: usize, rotor: usize, factor: f64) -> Result<()> {
        if k >= self.model.scenario.team.len() || rotor > 3 {
            return Err(Error::InvalidInput(format!(
                "no rotor {rotor} of robot {k}"
            )));
        }
        if !(0.0..=1.0).contains(&factor) {
            return Err(Error::InvalidInput(format!(
                "a rotor gives a share in [0, 1] of its thrust, not {factor}"
            )));
        }
        self.faults_mut().rotor_factor[k][rotor] = factor;
        Ok(())
    }

    /// Robot `k`'s cable comes free of the payload for the rest of the flight (a release or a
    /// cut): it pulls on neither body again.
    pub fn release_cable(&mut self, k: usize) -> Result<()> {
        if k >= self.model.scenario.team.len() {
            return Err(Error::InvalidInput(format!("no robot {k}")));
        }
        self.faults_mut().released[k] = true;
        self.data.tensions[k] = 0.0;
        self.data.taut[k] = false;
        Ok(())
    }

    /// Whether any fault has changed the plant.
    #[must_use]
    pub fn has_faults(&self) -> bool {
        self.data.faults.is_some()
    }

    /// A gust velocity (m/s, I) added to the wind from now on, until set again.
    pub fn set_gust(&mut self, gust: Vector3<f64>) -> Result<()> {
        if !gust.iter().all(|v| v.is_finite()) {
            return Err(Error::InvalidInput(format!(
                "a gust must be finite, not {gust:?}"
            )));
        }
        self.faults_mut().gust = gust;
        Ok(())
    }

    /// The payload's mass and inertia multiplied by `factor` from now on (a pick-up or a
    /// spill); its velocity is kept. `InvalidInput` for a factor that is not positive and
    /// finite. The plant's constants are its own from then on (the model is copied once).
    pub fn scale_payload_mass(&mut self, factor: f64) -> Result<()> {
        if !(factor.is_finite() && factor > 0.0) {
            return Err(Error::InvalidInput(format!(
                "the payload's mass changes by a positive factor, not {factor}"
            )));
        }
        let model = Arc::make_mut(&mut self.model);
        let payload = &mut model.scenario.team.payload;
        payload.mass *= factor;
        payload.inertia *= factor;
        model.inv = InverseMass::new(&model.scenario.team)?;
        model.payload_inertia = BodyInertia::new(
            &model.scenario.team.payload.inertia,
            &model.inv.payload_inertia,
        );
        Ok(())
    }

    /// What the plant simulates and never changes.
    #[must_use]
    pub fn model(&self) -> &PlantModel {
        &self.model
    }

    /// What evolves, as [`AnalyticPlant::snapshot`] copies it.
    #[must_use]
    pub fn data(&self) -> &PlantData {
        &self.data
    }

    /// The scenario's initial state (see [`AnalyticPlant::new`]).
    #[must_use]
    pub fn initial_state(scenario: &Scenario) -> TeamState {
        let g = scenario.physics.gravity;
        let robots = scenario
            .team
            .robots
            .iter()
            .map(|r| {
                let height = r.cable_length - scenario.phases.start_slack;
                RobotState {
                    body: BodyState::at_rest(r.attach_point + Vector3::z() * height),
                    rotor_speeds: [speed_for_thrust(&r.rotor, r.mass * g); 4],
                }
            })
            .collect();
        TeamState {
            time: 0.0,
            payload: BodyState::at_rest(Vector3::zeros()),
            robots,
        }
    }

    /// A state in the air: payload level and at rest at `height` (m) above the origin, every
    /// cable vertical and at its length, each robot level with its rotors carrying its own
    /// weight and an equal share of the payload's. That is an equilibrium when the payload's
    /// centre of mass lies below the centroid of its attach points, as in the built-in teams.
    #[must_use]
    pub fn hover_state(scenario: &Scenario, height: f64) -> TeamState {
        let g = scenario.physics.gravity;
        let team = &scenario.team;
        let share = team.payload.mass / team.len() as f64;
        let payload = BodyState::at_rest(Vector3::new(0.0, 0.0, height));
        let robots = team
            .robots
            .iter()
            .map(|r| RobotState {
                body: BodyState::at_rest(
                    payload.position + r.attach_point + Vector3::z() * r.cable_length,
                ),
                rotor_speeds: [speed_for_thrust(&r.rotor, (r.mass + share) * g); 4],
            })
            .collect();
        TeamState {
            time: 0.0,
            payload,
            robots,
        }
    }

    /// Largest stretch `‖x_k − p_k‖ − l_k` of a cable seen at the start of a step since the
    /// plant was made or its state set, m: the constraint drift that the solver takes back
    /// (inextensible cables; elastic cables are no constraints and leave it 0).
    #[must_use]
    pub fn max_cable_stretch(&self) -> f64 {
        self.data.max_stretch
    }

    /// Counters of the last physics step.
    #[must_use]
    pub fn report(&self) -> StepReport {
        self.report
    }

    /// Everything that evolves, to [`Self::restore`] later (see [`PlantData`]). The trait's
    /// [`Plant::set_state`] replaces the bodies' state only: the gusts then go on from where
    /// the plant's stream is, and the solver starts cold.
    #[must_use]
    pub fn snapshot(&self) -> PlantData {
        self.data.clone()
    }

    /// Puts back what [`Self::snapshot`] took, from this plant or another of the same
    /// scenario. Refused (`InvalidInput`), leaving the plant as it was, when the snapshot's
    /// state is not one of this team (sizes, finite numbers, unit quaternions) or its solver
    /// buffers are of another size. A snapshot of another scenario with a team of the same
    /// size is not told apart: it then continues under this plant's model.
    pub fn restore(&mut self, snapshot: &PlantData) -> Result<()> {
        let d = &self.data;
        if snapshot.warm.len() != d.warm.len()
            || snapshot.impulse.len() != d.impulse.len()
            || snapshot.tensions.len() != d.tensions.len()
            || snapshot.taut.len() != d.taut.len()
            || snapshot.thrust_noise.len() != d.thrust_noise.len()
        {
            return Err(Error::InvalidInput(
                "the snapshot is of a plant of another team".into(),
            ));
        }
        self.set_state(&snapshot.state)?;
        self.data.clone_from(snapshot);
        Ok(())
    }

    /// Wind velocity now, m/s in I.
    #[must_use]
    pub fn wind_velocity(&self) -> Vector3<f64> {
        let gust = self
            .data
            .faults
            .as_ref()
            .map_or(Vector3::zeros(), |f| f.gust);
        self.data.wind.velocity() + gust
    }

    fn check_commands(&self, commands: &[[f64; 4]]) -> Result<()> {
        let n = self.model.scenario.team.len();
        if commands.len() != n {
            return Err(Error::InvalidInput(format!(
                "rotor speed commands have {} rows, the team has {n} robots (shape (n, 4))",
                commands.len()
            )));
        }
        for (k, row) in commands.iter().enumerate() {
            for (i, &w) in row.iter().enumerate() {
                if !w.is_finite() || w < 0.0 {
                    return Err(Error::InvalidInput(format!(
                        "rotor speed command of robot {} rotor {i} is {w}: commands are finite \
                         speeds ≥ 0 rad/s",
                        k + 1
                    )));
                }
            }
        }
        Ok(())
    }

    /// The first body whose state is not finite, as an error (allocation-free when all is).
    /// A sum of every number is finite when they all are: one pass of additions decides the
    /// common case, and only a non-finite sum (or an overflow of huge finite values) looks
    /// body by body.
    fn check_finite(&self) -> Result<()> {
        // Three lanes summed side by side keep the chain of dependent additions short.
        let lanes = |b: &BodyState| {
            b.position
                + b.velocity
                + b.angular_velocity
                + b.orientation.coords.xyz()
                + Vector3::repeat(b.orientation.w)
        };
        let total = self
            .data
            .state
            .robots
            .iter()
            .fold(lanes(&self.data.state.payload), |acc, r| {
                acc + lanes(&r.body)
            });
        if total.sum().is_finite() {
            return Ok(());
        }
        let error = |body: String, quantity| Error::NonFinite {
            body,
            quantity,
            time: self.data.state.time,
        };
        if let Some(quantity) = self.data.state.payload.non_finite() {
            return Err(error("payload".to_owned(), quantity));
        }
        for (k, robot) in self.data.state.robots.iter().enumerate() {
            if let Some(quantity) = robot.body.non_finite() {
                return Err(error(format!("robot {}", k + 1), quantity));
            }
        }
        Ok(())
    }

    /// Whether the impulses just solved move some row's second-order term ½dt² J̇V by more
    /// than `tolerance` (m). J̇V is about s²/L for the relative speed s of the row's points
    /// across the row's direction and its lever L, so a change δ of that crossing speed moves
    /// it by about (2s + δ)δ/L. A robot's own cable pulls it along the cable, which changes
    /// nothing across it; what crosses comes from the payload's change of velocity and rate.
    /// Squared bounds throughout: no square root on the path of every step.
    #[inline]
    fn second_order_shift_exceeds(&self, m: usize, dt: f64, tolerance: f64) -> bool {
        let mut dv_payload = Vector3::zeros();
        let mut dw_payload = Vector3::zeros();
        for (row, &lambda) in self.rows[..m].iter().zip(&self.data.impulse) {
            dv_payload += row.payload_linear * (lambda * self.model.inv.payload_mass);
            dw_payload += row.payload_angular_response * lambda;
        }
        let dw_sq = dw_payload.norm_squared();
        self.rows[..m].iter().any(|row| {
            // The row's direction: ξ for a cable, e3 for a contact.
            let n = if row.robot == NO_ROBOT {
                row.payload_linear
            } else {
                row.robot_linear
            };
            let along = n.dot(&dv_payload);
            let across_sq = (dv_payload.norm_squared() - along * along).max(0.0);
            let l = row.curvature_length;
            // δ² ≤ 2(across² + |ΔΩ|² L²); (2sδ + δ²)/L·½dt² > tol needs 4s²δ² or δ⁴ above
            // (tol L / dt²)², up to a factor of 2 in the estimate.
            let delta_sq = 2.0 * (across_sq + dw_sq * l * l);
            let threshold = tolerance * l / (dt * dt);
            delta_sq > threshold || 4.0 * row.curvature_speed_sq * delta_sq > threshold * threshold
        })
    }

    fn step_once(&mut self, commands: &[[f64; 4]]) -> Result<()> {
        let dt = self.model.dt;
        let team = &self.model.scenario.team;
        let gravity = Vector3::z() * self.model.scenario.physics.gravity;
        let mut wind = self.data.wind.velocity();
        if let Some(f) = &self.data.faults {
            wind += f.gust;
        }
        let drag = |d: &Drag, v: &Vector3<f64>| {
            let rel = v - wind;
            -rel * (d.linear + d.quadratic * rel.norm())
        };

        // 1. Free velocities; elastic cables pull with the tension of their stretch now.
        if let Some(cables) = &self.model.elastic {
            // Every pull from the state at the step's start, then applied: no cable's pull
            // sees another's.
            let state = &mut self.data.state;
            for (k, (tension, direction)) in self
                .data
                .tensions
                .iter_mut()
                .zip(self.pulls.iter_mut())
                .enumerate()
            {
                let pull = cables.pull(team, k, &state.payload, &state.robots[k].body);
                let released = self.data.faults.as_ref().is_some_and(|f| f.released[k]);
                *tension = if released { 0.0 } else { pull.tension };
                *direction = pull.direction;
            }
            for (k, (tension, direction)) in self.data.tensions.iter().zip(&self.pulls).enumerate()
            {
                if *tension == 0.0 {
                    continue;
                }
                let force = direction * *tension;
                state.robots[k].body.velocity += force * (self.model.inv.robot_mass[k] * dt);
                let payload = &mut state.payload;
                payload.velocity -= force * (self.model.inv.payload_mass * dt);
                let torque = team.robots[k]
                    .attach_point
                    .cross(&(payload.orientation.inverse() * -force));
                payload.angular_velocity += self.model.payload_inertia.apply_inverse(&torque) * dt;
            }
        }
        let payload = &mut self.data.state.payload;
        let f_drag = drag(&team.payload.drag, &payload.velocity);
        payload.velocity += (f_drag * self.model.inv.payload_mass - gravity) * dt;
        let sag = (-self.model.battery_sag * self.data.state.time).exp();
        for (k, robot) in self.data.state.robots.iter_mut().enumerate() {
            let spec = &team.robots[k];
            // Thrust and moment go with ω²: a factor f on a rotor's is a speed √f.
            let mut effective = robot.rotor_speeds;
            if let Some((a, innovation)) = self.model.thrust_noise {
                let noise = &mut self.data.thrust_noise[k];
                for (w, e) in effective.iter_mut().zip(noise.iter_mut()) {
                    *w *= (1.0 + *e).max(0.0).sqrt();
                    *e = a * *e + innovation * self.data.noise_rng.sample::<f64, _>(StandardNormal);
                }
            }
            if let (Some(aero), Some(ground)) = (&self.model.aero, self.model.ground) {
                if aero.ground_effect {
                    // Each rotor's height: the body's plus the third row of R times its offset.
                    let q = &robot.body.orientation;
                    let row = Vector3::new(
                        2.0 * (q.i * q.k - q.w * q.j),
                        2.0 * (q.j * q.k + q.w * q.i),
                        1.0 - 2.0 * (q.i * q.i + q.j * q.j),
                    );
                    for (w, offset) in effective.iter_mut().zip(&self.model.rotor_offsets[k]) {
                        let height = robot.body.position.z + row.dot(offset) - ground;
                        *w *= aero.ground_factor(height).sqrt();
                    }
                }
            }
            if let Some(f) = &self.data.faults {
                for (w, share) in effective.iter_mut().zip(&f.rotor_factor[k]) {
                    *w *= share.sqrt();
                }
            }
            let (thrust, moment) = rotor_wrench(spec, &effective);
            // Thrust along the body z axis: the third column of R, from the quaternion.
            let q = &robot.body.orientation;
            let b3 = Vector3::new(
                2.0 * (q.i * q.k + q.w * q.j),
                2.0 * (q.j * q.k - q.w * q.i),
                1.0 - 2.0 * (q.i * q.i + q.j * q.j),
            );
            self.jets[k] = (robot.body.position, -b3, thrust);
            let u = b3 * thrust;
            let f = u + drag(&spec.drag, &robot.body.velocity);
            robot.body.velocity += (f * self.model.inv.robot_mass[k] - gravity) * dt;
            robot.body.angular_velocity += self.model.robot_inertia[k].apply_inverse(&moment) * dt;
            // A sagging battery: the speed a command settles at, and the largest, fall alike.
            let command = if sag < 1.0 {
                commands[k].map(|c| commanded_speed(&spec.rotor, c) * sag)
            } else {
                commands[k]
            };
            rotor_step(
                &spec.rotor,
                &mut robot.rotor_speeds,
                &command,
                self.model.rotor_decay[k],
            );
        }

        if let Some(aero) = self.model.aero.as_ref().filter(|a| a.downwash) {
            let held = &mut self.data.downwash;
            let due = held
                .age
                .is_none_or(|age| age + 1 >= self.model.downwash_every);
            if due {
                evaluate_downwash(aero, &self.data.state, &self.jets, held);
            } else {
                held.age = held.age.map(|age| age + 1);
            }
            apply_downwash(held, &mut self.data.state, &self.model, dt);
        }

        // 2. Rows that could close within the step, and their impulses.
        self.rows.clear();
        let frame = PayloadFrame::new(&self.data.state.payload, &self.model.inv);
        let predicted = |row: &Row| row.gap + dt * row.rate + 0.5 * dt * dt * row.velocity_term;
        let cable_rows = if self.model.elastic.is_some() {
            0
        } else {
            team.len()
        };
        for k in 0..cable_rows {
            if self.data.faults.as_ref().is_some_and(|f| f.released[k]) {
                continue;
            }
            let row = cable_row(
                team,
                k,
                &self.data.state.payload,
                &frame,
                &self.data.state.robots[k].body,
            );
            self.data.max_stretch = self.data.max_stretch.max(-row.gap);
            if predicted(&row) <= self.model.params.speculative_margin {
                self.rows.push(row);
            }
        }
        if let Some(ground) = self.model.ground {
            // No contact point can be lower than the centre of mass less the farthest point's
            // distance; while that is well clear of the ground, no contact row is made.
            let p = &self.data.state.payload;
            let reach = self.model.contact_reach;
            let lowest = p.position.z
                - reach
                - dt * (p.velocity.z.abs() + p.angular_velocity.norm() * reach);
            if lowest - ground <= self.model.params.speculative_margin {
                for i in 0..team.payload.contact_points.len() {
                    let row = payload_contact_row(team, i, p, &frame, ground);
                    if predicted(&row) <= self.model.params.speculative_margin {
                        self.rows.push(row);
                    }
                }
            }
            for k in 0..team.len() {
                let body = &self.data.state.robots[k].body;
                let gap = body.position.z - team.robots[k].gear_height - ground;
                if gap + dt * body.velocity.z <= self.model.params.speculative_margin {
                    self.rows.push(robot_contact_row(team, k, body, ground));
                }
            }
        }
        let m = self.rows.len();
        for i in 0..m {
            let row = &self.rows[i];
            // ġ⁺ ≥ −(g + ½dt² J̇V)/dt; only the drift part, g < 0, is limited in speed.
            self.q[i] = row.rate
                + 0.5 * dt * row.velocity_term
                + (row.gap / dt).max(-self.model.params.max_correction_speed);
            for j in 0..m {
                self.k[i * m + j] = self.model.inv.coupling(row, &self.rows[j]);
            }
            if !matches!(row.kind, ConstraintKind::Cable(_)) {
                self.k[i * m + i] *= 1.0 + self.model.params.contact_regularization;
            }
        }
        for i in 0..m {
            self.active[i] = self.data.warm[slot(self.rows[i].kind, team)];
        }
        self.data.warm.fill(false);
        let time = self.data.state.time;
        let solver_error = |failure| Error::Solver {
            reason: format!("{failure:?} with {m} constraint rows"),
            time,
        };
        let mut pivots = self
            .lcp
            .solve(
                &self.k,
                m,
                &self.q,
                &mut self.data.impulse,
                &mut self.active,
            )
            .map_err(solver_error)?;
        // The second-order term ½dt² J̇V was taken at the free velocities; the impulses change
        // them. Where that moves a predicted gap by more than the refinement tolerance (hard
        // catches, fast swings) the term is taken again at the new velocities and the problem
        // solved again.
        let mut refinements = 0;
        while refinements < self.model.params.max_refinements
            && self.second_order_shift_exceeds(m, dt, self.model.params.refinement_tolerance)
        {
            refinements += 1;
            let saved_payload = self.data.state.payload;
            for (v, r) in self.saved_velocity.iter_mut().zip(&self.data.state.robots) {
                *v = r.body.velocity;
            }
            apply_impulses(
                &mut self.data.state,
                &self.rows[..m],
                &self.data.impulse,
                &self.model.inv,
            );
            let frame = PayloadFrame::new(&self.data.state.payload, &self.model.inv);
            for i in 0..m {
                let row = &mut self.rows[i];
                row.velocity_term = match row.kind {
                    ConstraintKind::Cable(k) => {
                        cable_row(
                            team,
                            k,
                            &self.data.state.payload,
                            &frame,
                            &self.data.state.robots[k].body,
                        )
                        .velocity_term
                    }
                    ConstraintKind::PayloadContact(c) => {
                        let ground = self.model.ground.unwrap_or(0.0);
                        payload_contact_row(team, c, &self.data.state.payload, &frame, ground)
                            .velocity_term
                    }
                    ConstraintKind::RobotContact(_) => 0.0,
                };
                self.q[i] = row.rate
                    + 0.5 * dt * row.velocity_term
                    + (row.gap / dt).max(-self.model.params.max_correction_speed);
            }
            self.data.state.payload = saved_payload;
            for (r, v) in self.data.state.robots.iter_mut().zip(&self.saved_velocity) {
                r.body.velocity = *v;
            }
            pivots += self
                .lcp
                .solve(
                    &self.k,
                    m,
                    &self.q,
                    &mut self.data.impulse,
                    &mut self.active,
                )
                .map_err(solver_error)?;
        }
        self.report = StepReport { rows: m, pivots };

        // Apply the impulses.
        apply_impulses(
            &mut self.data.state,
            &self.rows[..m],
            &self.data.impulse,
            &self.model.inv,
        );
        let mu = self.model.scenario.physics.ground_friction;
        if mu > 0.0 {
            ground_friction(&self.model, &mut self.data, &self.rows[..m], mu);
        }
        if self.model.elastic.is_some() {
            for (taut, t) in self.data.taut.iter_mut().zip(&self.data.tensions) {
                *taut = *t > 0.0;
            }
        } else {
            self.data.tensions.fill(0.0);
            self.data.taut.fill(false);
        }
        for (i, row) in self.rows[..m].iter().enumerate() {
            self.data.warm[slot(row.kind, team)] = self.active[i];
            if let ConstraintKind::Cable(k) = row.kind {
                if self.data.impulse[i] > 0.0 {
                    self.data.tensions[k] = self.data.impulse[i] / dt;
                    self.data.taut[k] = true;
                }
            }
        }

        // 3. Positions and attitudes.
        advance(
            &mut self.data.state.payload,
            &self.model.payload_inertia,
            dt,
        );
        for (robot, inertia) in self
            .data
            .state
            .robots
            .iter_mut()
            .zip(&self.model.robot_inertia)
        {
            advance(&mut robot.body, inertia, dt);
        }
        self.data.state.time += dt;
        self.data.wind.step(&mut self.data.rng);
        Ok(())
    }
}

/// Coulomb friction at the payload's contacts that carry a normal impulse this step (of
/// `rows`): sequential impulses (Gauss–Seidel sweeps over the contacts), each
/// contact's two tangential impulses set to stop its sliding and the pair held within the
/// cone `‖f‖ ≤ μ λ_n`, pointing against the contact's sliding when it slides; sweeps until no impulse moves by more than a millionth of the
/// largest normal one. A complementarity solver of its own for the friction cone is what no
/// crate at hand provides for this plant's rows; the sweeps converge to the same
/// stick–slip split for the few contacts of a resting payload.
fn ground_friction(model: &PlantModel, data: &mut PlantData, rows: &[Row], mu: f64) {
    let team = &model.scenario.team;
    let mut contacts = [(0usize, 0.0f64); MAX_FRICTION_CONTACTS];
    let mut count = 0;
    for (i, row) in rows.iter().enumerate() {
        if let ConstraintKind::PayloadContact(c) = row.kind {
            let normal = data.impulse[i];
            if normal > 0.0 && count < MAX_FRICTION_CONTACTS {
                contacts[count] = (c, normal);
                count += 1;
            }
        }
    }
    if count == 0 {
        return;
    }
    let mut friction = [Vector2::zeros(); MAX_FRICTION_CONTACTS];
    let largest = contacts[..count].iter().map(|c| c.1).fold(0.0, f64::max);
    for _ in 0..FRICTION_SWEEPS {
        let mut moved = 0.0f64;
        for (j, &(c, normal)) in contacts[..count].iter().enumerate() {
            let frame = PayloadFrame::new(&data.state.payload, &model.inv);
            let p = &data.state.payload;
            let point = &team.payload.contact_points[c];
            let rows = [Vector3::x(), Vector3::y()].map(|d| {
                let along = frame.rotation.transpose() * d;
                let angular = point.cross(&along);
                Row {
                    kind: ConstraintKind::PayloadContact(c),
                    payload_linear: d,
                    payload_angular: angular,
                    payload_angular_response: frame.inv_inertia * angular,
                    robot: NO_ROBOT,
                    robot_linear: Vector3::zeros(),
                    gap: 0.0,
                    rate: d.dot(&p.velocity) + angular.dot(&p.angular_velocity),
                    velocity_term: 0.0,
                    curvature_speed_sq: 0.0,
                    curvature_length: 1.0,
                }
            });
            // The contact's velocity without its own friction, v − K f (K the 2 × 2 map of its
            // tangential impulses to its tangential velocity): stopped if that takes at most μ λ
            // (sticking), else friction of μ λ against it (sliding).
            let k = Matrix2::new(
                model.inv.coupling(&rows[0], &rows[0]),
                model.inv.coupling(&rows[0], &rows[1]),
                model.inv.coupling(&rows[1], &rows[0]),
                model.inv.coupling(&rows[1], &rows[1]),
            );
            let free = Vector2::new(rows[0].rate, rows[1].rate) - k * friction[j];
            let limit = mu * normal;
            let stick = k.try_inverse().map(|inv| -(inv * free));
            let target = match stick {
                Some(f) if f.norm() <= limit => f,
                _ if free.norm() > 0.0 => -free * (limit / free.norm()),
                _ => Vector2::zeros(),
            };
            let change = target - friction[j];
            friction[j] = target;
            moved = moved.max(change.norm());
            apply_impulses(&mut data.state, &rows, &[change.x, change.y], &model.inv);
        }
        if moved <= 1e-6 * largest {
            break;
        }
    }
}

/// The most payload contact points a scenario with ground friction may have (a payload rests on
/// a few; more are refused when the scenario loads).
pub const MAX_FRICTION_CONTACTS: usize = 16;

/// Gauss–Seidel sweeps of the ground friction at most in one step.
const FRICTION_SWEEPS: usize = 30;

/// Each robot's jet (this step's thrust, from its position and attitude at the step's start)
/// pushing on the payload and on the other robots: the totals, held from now on.
fn evaluate_downwash(
    aero: &Aerodynamics,
    state: &TeamState,
    jets: &[(Vector3<f64>, Vector3<f64>, f64)],
    held: &mut HeldDownwash,
) {
    held.payload_force = Vector3::zeros();
    held.payload_moment = Vector3::zeros();
    held.robot_force.fill(Vector3::zeros());
    for (k, (origin, axis, thrust)) in jets.iter().enumerate() {
        if let Some(push) = aero.on_payload(origin, axis, *thrust, &state.payload) {
            held.payload_force += push.force;
            held.payload_moment += push.moment;
        }
        for (j, force) in held.robot_force.iter_mut().enumerate() {
            if j != k {
                *force += aero.on_robot(origin, axis, *thrust, j, &state.robots[j].body.position);
            }
        }
    }
    held.age = Some(0);
}

/// The held pushes added to the free velocities of one step.
fn apply_downwash(held: &HeldDownwash, state: &mut TeamState, model: &PlantModel, dt: f64) {
    state.payload.velocity += held.payload_force * (model.inv.payload_mass * dt);
    state.payload.angular_velocity +=
        model.payload_inertia.apply_inverse(&held.payload_moment) * dt;
    for (robot, (force, inv_mass)) in state
        .robots
        .iter_mut()
        .zip(held.robot_force.iter().zip(&model.inv.robot_mass))
    {
        robot.body.velocity += force * (inv_mass * dt);
    }
}

/// Adds each row's impulse to the velocities of the bodies it ties.
#[inline]
fn apply_impulses(state: &mut TeamState, rows: &[Row], impulse: &[f64], inv: &InverseMass) {
    for (row, &lambda) in rows.iter().zip(impulse) {
        if lambda == 0.0 {
            continue;
        }
        state.payload.velocity += row.payload_linear * (lambda * inv.payload_mass);
        state.payload.angular_velocity += row.payload_angular_response * lambda;
        if row.robot != NO_ROBOT {
            state.robots[row.robot].body.velocity +=
                row.robot_linear * (lambda * inv.robot_mass[row.robot]);
        }
    }
}

/// Index of a constraint in the warm-start memory: cables, payload contacts, robot contacts.
#[inline]
fn slot(kind: ConstraintKind, team: &crate::model::Team) -> usize {
    match kind {
        ConstraintKind::Cable(k) => k,
        ConstraintKind::PayloadContact(c) => team.len() + c,
        ConstraintKind::RobotContact(k) => team.len() + team.payload.contact_points.len() + k,
    }
}

/// A body's inertia and its inverse; a diagonal one (principal axes along the body axes, the
/// common case) is applied element by element.
#[derive(Debug, Clone, Copy)]
enum BodyInertia {
    Diagonal { j: Vector3<f64>, inv: Vector3<f64> },
    Full { j: Matrix3<f64>, inv: Matrix3<f64> },
}

impl BodyInertia {
    fn new(j: &Matrix3<f64>, inv: &Matrix3<f64>) -> Self {
        let off_diagonal = (0..3).any(|r| (0..3).any(|c| r != c && j[(r, c)] != 0.0));
        if !off_diagonal {
            Self::Diagonal {
                j: j.diagonal(),
                inv: inv.diagonal(),
            }
        } else {
            Self::Full { j: *j, inv: *inv }
        }
    }

    #[inline]
    fn apply(&self, v: &Vector3<f64>) -> Vector3<f64> {
        match self {
            Self::Diagonal { j, .. } => j.component_mul(v),
            Self::Full { j, .. } => j * v,
        }
    }

    #[inline]
    fn apply_inverse(&self, v: &Vector3<f64>) -> Vector3<f64> {
        match self {
            Self::Diagonal { inv, .. } => inv.component_mul(v),
            Self::Full { inv, .. } => inv * v,
        }
    }
}

/// `x += dt v`, `R ← R exp(dt Ω)`, and Ω re-expressed so that `R J Ω` (the angular momentum in
/// I) is unchanged by the rotation: `J Ω⁺ = Qᵀ J Ω` with `Q = exp(dt Ω)`.
#[inline]
fn advance(body: &mut BodyState, inertia: &BodyInertia, dt: f64) {
    body.position += body.velocity * dt;
    let q = exp_so3(&(body.angular_velocity * dt));
    let momentum = inertia.apply(&body.angular_velocity);
    // Qᵀ m for the unit quaternion q = (w, u): m − w t + u × t with t = 2 u × m.
    let u = q.imag();
    let t = u.cross(&momentum) * 2.0;
    let rotated = momentum - t * q.w + u.cross(&t);
    body.angular_velocity = inertia.apply_inverse(&rotated);
    // The product of two unit quaternions is unit to rounding; one Newton step for 1/‖q‖
    // (q (3 − ‖q‖²)/2) removes that rounding without a square root or a division.
    let product = (body.orientation * q).into_inner();
    let correction = 1.5 - 0.5 * product.norm_squared();
    body.orientation = UnitQuaternion::new_unchecked(product * correction);
}

/// The unit quaternion of the rotation vector `theta` (rad). For the small angles of one
/// physics step the half-angle cosine and sinc come from their Taylor series, exact to rounding
/// for |θ|/2 < 0.02 (the first omitted term is below 1e-18); larger angles use the trigonometric
/// functions, as nalgebra's `from_scaled_axis` does. This is the step's only exponential map,
/// run once per body per step, where the trigonometric calls are a measurable share.
#[inline]
fn exp_so3(theta: &Vector3<f64>) -> UnitQuaternion<f64> {
    let x2 = 0.25 * theta.norm_squared(); // (|θ|/2)²
    let (w, s) = if x2 < 4e-4 {
        (
            1.0 - x2 / 2.0 + x2 * x2 / 24.0 - x2 * x2 * x2 / 720.0,
            0.5 * (1.0 - x2 / 6.0 + x2 * x2 / 120.0 - x2 * x2 * x2 / 5040.0),
        )
    } else {
        let half = x2.sqrt();
        (half.cos(), 0.5 * half.sin() / half)
    };
    UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(
        w,
        s * theta.x,
        s * theta.y,
        s * theta.z,
    ))
}

impl Plant for AnalyticPlant {
    fn scenario(&self) -> &Scenario {
        &self.model.scenario
    }

    fn state(&self) -> &TeamState {
        &self.data.state
    }

    fn set_state(&mut self, state: &TeamState) -> Result<()> {
        let n = self.model.scenario.team.len();
        if state.robots.len() != n {
            return Err(Error::InvalidInput(format!(
                "a state of {} robots for a team of {n}",
                state.robots.len()
            )));
        }
        let bodies = std::iter::once(("payload".to_owned(), &state.payload)).chain(
            state
                .robots
                .iter()
                .enumerate()
                .map(|(k, r)| (format!("robot {}", k + 1), &r.body)),
        );
        for (name, body) in bodies {
            if let Some(quantity) = body.non_finite() {
                return Err(Error::InvalidInput(format!(
                    "the {quantity} of the {name} is not finite"
                )));
            }
        }
        if !state.time.is_finite() {
            return Err(Error::InvalidInput("the time is not finite".into()));
        }
        for (k, r) in state.robots.iter().enumerate() {
            let limit = self.model.scenario.team.robots[k].rotor.speed_max;
            if r.rotor_speeds
                .iter()
                .any(|w| !w.is_finite() || *w < 0.0 || *w > limit)
            {
                return Err(Error::InvalidInput(format!(
                    "rotor speeds of robot {} must lie in [0, {limit}] rad/s, got {:?}",
                    k + 1,
                    r.rotor_speeds
                )));
            }
        }
        self.data.state.clone_from(state);
        self.data.warm.fill(false);
        self.data.tensions.fill(0.0);
        self.data.taut.fill(false);
        self.data.max_stretch = 0.0;
        self.data.downwash.age = None;
        Ok(())
    }

    fn step(&mut self, commands: &[[f64; 4]], steps: usize) -> Result<()> {
        self.check_commands(commands)?;
        self.backup.clone_from(&self.data.state);
        let (rng, wind) = (self.data.rng.clone(), self.data.wind.clone());
        for _ in 0..steps {
            let result = self.step_once(commands).and_then(|()| self.check_finite());
            if let Err(e) = result {
                // Everything that evolves goes back, so the same call gives the same result.
                self.data.state.clone_from(&self.backup);
                self.data.rng = rng;
                self.data.wind = wind;
                return Err(e);
            }
        }
        Ok(())
    }

    fn cable_tensions(&self) -> &[f64] {
        &self.data.tensions
    }

    fn cable_taut(&self) -> &[bool] {
        &self.data.taut
    }
}

#[cfg(test)]
mod tests {
    use super::exp_so3;
    use nalgebra::{UnitQuaternion, Vector3};
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn exp_matches_nalgebra(dir in prop::array::uniform3(-1.0f64..1.0), scale in -8.0f64..0.5) {
            // Angles from 1e-8 to 3 rad, on both sides of the series' range.
            let theta = Vector3::from(dir) * 10f64.powf(scale);
            let reference = UnitQuaternion::from_scaled_axis(theta);
            let q = exp_so3(&theta);
            prop_assert!((q.coords - reference.coords).norm() < 2e-16 * 4.0, "{:?}", q.coords - reference.coords);
            prop_assert!((q.norm() - 1.0).abs() < 4e-16);
        }
    }
}

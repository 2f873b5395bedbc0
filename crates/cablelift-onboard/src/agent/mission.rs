//! A robot's mission: the phases of a flight and the reference of each, on the robot's own
//! clock. Every agent runs its own copy; they agree because they share the plan (the scenario)
//! and the one event that is not on a timetable, every cable being taut, travels in their
//! messages.

use nalgebra::{Rotation3, Vector3};

use crate::config::{Phases, Trajectory};
use crate::control::{Circle, FlatOutput, Lissajous, MinSnapPath, MinSnapSegment, Reference};

/// The phases of a flight, in order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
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
    /// The payload down, each robot swings down beside it on its slack cable and stops its
    /// rotors on the ground.
    Setdown,
    /// Landed, rotors stopped (without a landing: holding the trajectory's last point).
    Done,
}

impl Phase {
    /// The phase's name in lower case, as logs and reports write it (`"takeoff"`, `"fly"`).
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Phase::Rest => "rest",
            Phase::Takeoff => "takeoff",
            Phase::Calibration => "calibration",
            Phase::Lift => "lift",
            Phase::Transfer => "transfer",
            Phase::Fly => "fly",
            Phase::Land => "land",
            Phase::Setdown => "setdown",
            Phase::Done => "done",
        }
    }

    /// Every phase, in the order a flight goes through them.
    pub const ALL: [Phase; 9] = [
        Phase::Rest,
        Phase::Takeoff,
        Phase::Calibration,
        Phase::Lift,
        Phase::Transfer,
        Phase::Fly,
        Phase::Land,
        Phase::Setdown,
        Phase::Done,
    ];

    /// The phase of a [`Phase::name`].
    #[must_use]
    pub fn from_name(name: &str) -> Option<Phase> {
        Phase::ALL.into_iter().find(|p| p.name() == name)
    }
}

/// The scenario's trajectory as a reference.
#[derive(Debug, Clone)]
pub(crate) enum Flight {
    Hold(FlatOutput, f64),
    Circle(Circle),
    Lissajous(Lissajous),
    Path(MinSnapPath),
}

impl Flight {
    pub(crate) fn new(trajectory: &Trajectory) -> Self {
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
            Trajectory::Waypoints(w) => {
                let points: Vec<Vector3<f64>> =
                    w.points.iter().map(|p| Vector3::from(*p)).collect();
                let times = w.times().unwrap_or_default();
                let yaws = vec![0.0; points.len()];
                // A validated scenario's points and times always make a path.
                MinSnapPath::through(&points, &yaws, &times).map_or_else(
                    || Flight::Hold(FlatOutput::rest(points[0], 0.0), 0.0),
                    Flight::Path,
                )
            }
        }
    }
}

impl Reference for Flight {
    fn sample(&self, t: f64) -> FlatOutput {
        match self {
            Flight::Hold(p, _) => *p,
            Flight::Circle(c) => c.sample(t),
            Flight::Lissajous(l) => l.sample(t),
            Flight::Path(p) => p.sample(t),
        }
    }

    fn duration(&self) -> f64 {
        match self {
            Flight::Hold(_, d) => *d,
            Flight::Circle(c) => c.duration(),
            Flight::Lissajous(l) => l.duration(),
            Flight::Path(p) => p.duration(),
        }
    }
}

/// The flight's length as planned, s: rest, the climb of `start_slack` at `takeoff_speed` after
/// its ramp (the take-off ends when the cables come taut, so this is an estimate), calibration,
/// lift, transfer, the trajectory, and the landing with its settling and the robots' set-down
/// (its creep to the ground an estimate too).
#[must_use]
pub fn planned_duration(phases: &Phases, trajectory: &Trajectory) -> f64 {
    let climb = CLIMB_RAMP + phases.start_slack / phases.takeoff_speed.max(1e-9);
    let setdown = if phases.floor {
        phases.setdown + SETDOWN_CREEP_ESTIMATE
    } else {
        0.0
    };
    let landing = if phases.land {
        phases.landing + SETTLE + setdown
    } else {
        0.0
    };
    phases.rest
        + climb
        + phases.calibration
        + phases.lift
        + phases.transfer
        + trajectory_duration(trajectory)
        + landing
}

/// How long the payload flies `trajectory` (the `Fly` phase), s.
#[must_use]
pub fn trajectory_duration(trajectory: &Trajectory) -> f64 {
    Flight::new(trajectory).duration()
}

/// Time the payload is held on the ground after the landing segment, before the robots set
/// down, s.
pub const SETTLE: f64 = 1.0;

/// What the plan counts for a robot's creep from level with its attach point to the ground,
/// s: a payload's attach points 0.3 m up at [`SETDOWN_CREEP`] (the flight's end waits for
/// the real one).
const SETDOWN_CREEP_ESTIMATE: f64 = 1.0;

/// Speed of a robot's creep to the ground after its swing, m/s: it touches down at this speed
/// (slower than the 0.5 m/s a landing may take, and than the 0.7 m/s common flight stacks
/// land at).
pub const SETDOWN_CREEP: f64 = 0.3;

/// How long the climb of the take-off takes to reach its speed, s.
const CLIMB_RAMP: f64 = 1.0;

/// Height gained, and its first three derivatives, `t` seconds into a climb that reaches
/// `speed` after [`CLIMB_RAMP`] seconds: the speed follows the smoothstep
/// S(x) = 35x⁴ − 84x⁵ + 70x⁶ − 20x⁷, whose first three derivatives vanish at both ends, so the
/// commanded position is continuous to the snap at the start and at the end of the ramp.
pub fn climb_profile(speed: f64, t: f64) -> (f64, f64, f64, f64) {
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
pub(crate) fn smoothstep(x: f64) -> (f64, f64, f64) {
    let x = x.clamp(0.0, 1.0);
    (
        x.powi(4) * (35.0 - 84.0 * x + 70.0 * x * x - 20.0 * x.powi(3)),
        x.powi(3) * (140.0 - 420.0 * x + 420.0 * x * x - 140.0 * x.powi(3)),
        x * x * (420.0 - 1680.0 * x + 2100.0 * x * x - 840.0 * x.powi(3)),
    )
}

/// From `from` to `to` over `duration` s about one body axis, smoothstep in time: the
/// attitude `t` s in, with its angular velocity and acceleration.
pub fn attitude_blend(
    from: &Rotation3<f64>,
    to: &Rotation3<f64>,
    t: f64,
    duration: f64,
) -> (Rotation3<f64>, Vector3<f64>, Vector3<f64>) {
    let axis = nalgebra::UnitQuaternion::from_rotation_matrix(&(from.inverse() * to)).scaled_axis();
    let (s, ds, dds) = smoothstep(t / duration.max(1e-9));
    let d = duration.max(1e-9);
    (
        from * Rotation3::new(axis * s),
        axis * (ds / d),
        axis * (dds / (d * d)),
    )
}

/// What the mission asks of the robot now.
#[derive(Debug, Clone, Copy, PartialEq)]
#[allow(clippy::large_enum_variant)] // made and matched once per control step, never stored
pub enum Task {
    /// Fly the robot on its own position loop, holding its position, climbing at this speed
    /// (m/s) for the `since` s spent in the phase.
    Hover { climb: f64, since: f64 },
    /// Fly the payload: its reference and its attitude reference (attitude, angular velocity
    /// and acceleration).
    Payload {
        reference: FlatOutput,
        attitude: (Rotation3<f64>, Vector3<f64>, Vector3<f64>),
    },
    /// Set the robot down beside the landed payload (`since` s into the set-down).
    SetDown { since: f64 },
    /// Landed: rotors stopped.
    Stopped,
}

/// One instant of the payload's planned references (see [`Mission::planned`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlannedReference {
    pub phase: Phase,
    /// Time since the lift began, s.
    pub time: f64,
    pub reference: FlatOutput,
    /// Attitude, angular velocity and angular acceleration (the desired frame).
    pub attitude: (Rotation3<f64>, Vector3<f64>, Vector3<f64>),
}

/// The phase machine of one robot.
#[derive(Debug, Clone)]
pub struct Mission {
    phases: Phases,
    flight: Flight,
    flight_attitude: Rotation3<f64>,
    phase: Phase,
    phase_start: f64,
    segment: Option<MinSnapSegment>,
    /// The payload's reference at the last call.
    reference: FlatOutput,
    /// Where the payload rests at the start (the plan's origin), m.
    start: Vector3<f64>,
    /// The payload's attitude reference at the last call.
    attitude: Rotation3<f64>,
    /// Whether the next landing is an emergency one (see [`Mission::land_in_emergency`]), and
    /// the landing segment's length, s.
    emergency: bool,
    landing: f64,
    /// Whether the robot has set itself down (its mission ended on the ground).
    set_down: bool,
}

/// How fast an emergency landing sets the payload down, m/s: the speed of a fall from 4.6 mm
/// (v²/2g), which the payload's contact points take without a bounce, and well below the
/// 0.5 m/s taken as the most a safe landing may touch down with.
pub const EMERGENCY_TOUCHDOWN: f64 = 0.3;

/// The shortest emergency landing segment, s: a payload already near the ground is still set
/// down over a few of the payload loop's time constants (1/√K_p ≈ 0.4 s in the paper's gains).
const EMERGENCY_MIN_TIME: f64 = 1.0;

impl Mission {
    /// Makes the next landing (the one an abort starts) an emergency one: the payload goes down
    /// to the ground without slowing to rest above it, reaching it at [`EMERGENCY_TOUCHDOWN`]
    /// after `2 h / v` s for a height h (its mean speed half the touch-down speed), so that
    /// robots short of thrust are never asked to brake the payload's descent: every part of
    /// it asks less thrust than hovering does, but for the smooth start from the reference's
    /// own motion.
    pub fn land_in_emergency(&mut self) {
        self.emergency = true;
    }

    /// Whether the robot set itself down and found the ground (its rotors stopped).
    #[must_use]
    pub fn grounded(&self) -> bool {
        self.set_down
    }

    /// The landing segment's length, s (the plan's, or an emergency landing's).
    #[must_use]
    pub fn landing_time(&self) -> f64 {
        self.landing
    }

    /// The plan of `phases` and `trajectory`, starting at rest at time 0.
    #[must_use]
    pub fn new(phases: &Phases, trajectory: &Trajectory) -> Self {
        let [r, p, y] = trajectory.attitude();
        Self {
            phases: phases.clone(),
            flight: Flight::new(trajectory),
            flight_attitude: Rotation3::from_euler_angles(r, p, y),
            phase: Phase::Rest,
            phase_start: 0.0,
            segment: None,
            reference: FlatOutput::rest(Vector3::zeros(), 0.0),
            start: Vector3::zeros(),
            attitude: Rotation3::identity(),
            emergency: false,
            landing: phases.landing,
            set_down: false,
        }
    }

    /// The payload's references of a flight flown as planned, from the start of the lift to
    /// the end of the landing, every `dt` s: what the mission asks of the payload when no
    /// robot has to land early, up to `horizon` s: every `dt`, and at fifty points at least
    /// over each of the lift, transfer and landing. Empty for a non-positive `dt`.
    #[must_use]
    pub fn planned(
        phases: &Phases,
        trajectory: &Trajectory,
        dt: f64,
        horizon: f64,
    ) -> Vec<PlannedReference> {
        let mut mission = Self::new(phases, trajectory);
        let mut out = Vec::new();
        if !(dt > 0.0 && horizon >= 0.0) {
            return out;
        }
        mission.enter(Phase::Lift, 0.0);
        let mut t = 0.0;
        while t <= horizon {
            mission.advance(t, Some(0.0), false);
            if let Task::Payload {
                reference,
                attitude,
            } = mission.task(t)
            {
                out.push(PlannedReference {
                    phase: mission.phase(),
                    time: t,
                    reference,
                    attitude,
                });
            } else {
                break; // done, or (without a landing) holding after the flight
            }
            // A segment is sampled at fifty points at least, however short it is (a checked
            // scenario's segments last a control period at least; the floor keeps any other
            // from stalling the loop).
            let segment = match mission.phase() {
                Phase::Lift => phases.lift,
                Phase::Transfer => phases.transfer.max(1e-3),
                Phase::Land => phases.landing + SETTLE,
                _ => f64::INFINITY,
            };
            t += dt.min(segment / 50.0).max(1e-6);
        }
        out
    }

    /// The payload's attitude reference at the last call of [`Mission::task`].
    #[must_use]
    pub fn attitude_reference(&self) -> &Rotation3<f64> {
        &self.attitude
    }

    /// The current phase.
    #[must_use]
    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// The payload's reference at the last call of [`Mission::task`] (its start position in
    /// the phases before the lift).
    #[must_use]
    pub fn reference(&self) -> &FlatOutput {
        &self.reference
    }

    /// When the current phase began, s on the robot's clock.
    #[must_use]
    pub fn phase_start(&self) -> f64 {
        self.phase_start
    }

    fn enter(&mut self, phase: Phase, t: f64) {
        self.phase = phase;
        self.phase_start = t;
        let phases = &self.phases;
        self.segment = match phase {
            Phase::Lift => {
                let mut top = self.start;
                top.z = self.flight.sample(0.0).position.z;
                Some(MinSnapSegment::new(
                    &FlatOutput::rest(self.start, 0.0),
                    &FlatOutput::rest(top, 0.0),
                    phases.lift,
                ))
            }
            Phase::Transfer => Some(MinSnapSegment::new(
                &FlatOutput::rest(self.reference.position, 0.0),
                &self.flight.sample(0.0),
                phases.transfer.max(1e-3),
            )),
            Phase::Land => {
                // From the last reference, with its velocity: continuous whether the flight
                // ended or was cut short.
                let from = self.reference;
                let mut down = from.position;
                down.z = self.start.z;
                if self.emergency {
                    let height = (from.position.z - self.start.z).max(0.0);
                    self.landing = (2.0 * height / EMERGENCY_TOUCHDOWN).max(EMERGENCY_MIN_TIME);
                    // Near the ground the segment's floor on its length sets the speed: the
                    // touch-down's is twice the mean (2 h / T), never more than its cap.
                    let mut end = FlatOutput::rest(down, 0.0);
                    end.velocity.z = -(2.0 * height / self.landing).min(EMERGENCY_TOUCHDOWN);
                    Some(MinSnapSegment::new(&from, &end, self.landing))
                } else {
                    Some(MinSnapSegment::new(
                        &from,
                        &FlatOutput::rest(down, 0.0),
                        phases.landing,
                    ))
                }
            }
            _ => None,
        };
    }

    /// Ends the set-down at time `t` (s, the robot's clock): the robot is on the ground
    /// (`grounded`; its rotors stop) or found none (it hovers on). Does nothing in another
    /// phase.
    pub fn finish(&mut self, t: f64, grounded: bool) {
        if self.phase == Phase::Setdown {
            self.set_down = grounded;
            self.enter(Phase::Done, t);
        }
    }

    /// Moves on to the next phase when its time has come: at time `t` (s, the robot's
    /// clock), with `calibration_start` the time every robot's cable was taut (once known)
    /// and `abort`
    /// whether the robot must land now (its cable estimate has lost the tag). Returns whether
    /// the phase changed.
    pub fn advance(&mut self, t: f64, calibration_start: Option<f64>, abort: bool) -> bool {
        let since = t - self.phase_start;
        let mut entered = false;
        let p = self.phases.clone();
        let next = match self.phase {
            Phase::Rest if since >= p.rest => Some(Phase::Takeoff),
            Phase::Takeoff => calibration_start.map(|start| {
                // The calibration counts from the common start, already past.
                self.enter(Phase::Calibration, start.min(t));
                entered = true;
                Phase::Calibration
            }),
            Phase::Calibration if since >= p.calibration => Some(Phase::Lift),
            Phase::Lift | Phase::Transfer | Phase::Fly if abort => Some(Phase::Land),
            Phase::Lift if since >= p.lift => Some(Phase::Transfer),
            Phase::Transfer if since >= p.transfer => Some(Phase::Fly),
            Phase::Fly if since >= self.flight.duration() => {
                Some(if p.land { Phase::Land } else { Phase::Done })
            }
            Phase::Land if since >= self.landing + SETTLE => {
                Some(if p.floor { Phase::Setdown } else { Phase::Done })
            }
            _ => None,
        };
        if let (Some(phase), false) = (next, entered) {
            self.enter(phase, t);
        }
        next.is_some()
    }

    /// The task at time `t` (s, the robot's clock) in the current phase.
    pub fn task(&mut self, t: f64) -> Task {
        let since = t - self.phase_start;
        let level = Rotation3::identity();
        match self.phase {
            Phase::Setdown => Task::SetDown { since },
            Phase::Done if self.set_down => Task::Stopped,
            Phase::Rest | Phase::Takeoff | Phase::Calibration | Phase::Done => {
                if self.phase != Phase::Done {
                    self.reference = FlatOutput::rest(self.start, 0.0);
                    self.attitude = level;
                }
                let climb = if self.phase == Phase::Takeoff {
                    self.phases.takeoff_speed
                } else {
                    0.0
                };
                Task::Hover { climb, since }
            }
            Phase::Lift | Phase::Transfer | Phase::Land => {
                let mut reference = self
                    .segment
                    .expect("set on entering the phase")
                    .sample(since);
                if self.phase == Phase::Land && since > self.landing {
                    // Settling on the ground, the reference sinks by the start's slack in the
                    // first half of the settling time and stays there: a payload held a little
                    // tilted by its attitude estimate's error (0.1 rad lifts a corner 3 cm at
                    // 0.3 m) still comes down on every contact point, and the cables end slack
                    // as they began. The payload rests on the ground meanwhile, so only the
                    // setpoint moves (no velocity or acceleration is fed forward for a motion
                    // the ground stops).
                    let (s, _, _) = smoothstep(2.0 * (since - self.landing) / SETTLE);
                    reference.position.z -= self.phases.start_slack * s;
                    if self.emergency {
                        // The emergency segment ends moving: on the ground, the payload stops.
                        reference.velocity = Vector3::zeros();
                        reference.acceleration = Vector3::zeros();
                        reference.jerk = Vector3::zeros();
                        reference.snap = Vector3::zeros();
                    }
                }
                let attitude = match self.phase {
                    Phase::Transfer => {
                        attitude_blend(&level, &self.flight_attitude, since, self.phases.transfer)
                    }
                    Phase::Land => {
                        attitude_blend(&self.flight_attitude, &level, since, self.landing)
                    }
                    _ => (level, Vector3::zeros(), Vector3::zeros()),
                };
                self.reference = reference;
                self.attitude = attitude.0;
                Task::Payload {
                    reference,
                    attitude,
                }
            }
            Phase::Fly => {
                let reference = self.flight.sample(since);
                self.reference = reference;
                self.attitude = self.flight_attitude;
                Task::Payload {
                    reference,
                    attitude: (self.flight_attitude, Vector3::zeros(), Vector3::zeros()),
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::HoverTrajectory;

    fn phases() -> Phases {
        Phases {
            start_slack: 0.1,
            rest: 0.5,
            takeoff_speed: 0.3,
            calibration: 1.0,
            lift: 2.0,
            transfer: 1.0,
            land: true,
            landing: 4.0,
            setdown: 5.0,
            floor: true,
        }
    }

    #[test]
    fn an_emergency_landing_never_brakes_and_touches_down_at_its_speed() {
        // Hovering 0.3 m up, the mission aborts into an emergency landing: from rest the
        // payload's reference only ever accelerates downwards (no robot short of thrust is
        // asked to brake it), and it reaches the ground after 2 h / v at −v.
        let hover = Trajectory::Hover(HoverTrajectory {
            position: [0.0, 0.0, 0.3],
            duration: 20.0,
            attitude: [0.0; 3],
        });
        let mut mission = Mission::new(&phases(), &hover);
        let mut t = 0.0;
        while mission.phase() != Phase::Fly {
            t += 0.004;
            mission.advance(t, Some(0.6), false);
            mission.task(t);
        }
        for _ in 0..250 {
            t += 0.004;
            mission.advance(t, Some(0.6), false);
            mission.task(t);
        }
        mission.land_in_emergency();
        assert!(mission.advance(t, Some(0.6), true));
        assert_eq!(mission.phase(), Phase::Land);
        let start = t;
        let expected = 2.0 * 0.3 / EMERGENCY_TOUCHDOWN;
        assert!((mission.landing_time() - expected).abs() < 1e-9);
        let mut last_z = f64::INFINITY;
        while t - start < expected {
            t += 0.004;
            mission.advance(t, Some(0.6), false);
            let Task::Payload { reference, .. } = mission.task(t) else {
                panic!("landing the payload");
            };
            assert!(reference.acceleration.z <= 1e-9, "braking at {}", t - start);
            assert!(reference.position.z <= last_z + 1e-12);
            last_z = reference.position.z;
        }
        let Task::Payload { reference, .. } = mission.task(start + expected - 1e-9) else {
            panic!("landing the payload");
        };
        assert!(reference.position.z.abs() < 1e-6);
        assert!((reference.velocity.z + EMERGENCY_TOUCHDOWN).abs() < 1e-6);
        // On the ground the reference stops (and sinks by the start's slack, as any landing).
        let Task::Payload { reference, .. } = mission.task(start + expected + 2.0) else {
            panic!("settling");
        };
        assert_eq!(reference.velocity, Vector3::zeros());
        assert!(reference.position.z < 0.0);
    }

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

//! One robot's share of the team's control in the payload phases: the payload controller
//! (6)–(8) on the robot's own payload estimate, the allocation (9)–(10) of the payload's wrench
//! among the cables, and the robot's cable controller (11)–(16) for its own cable. Every robot
//! computes the whole team's allocation and keeps its own share.

use nalgebra::{Matrix3, Rotation3, Vector3};

use super::taut::TAUT_SHARE;
use super::{drag_force, AgentOptions, ThrustCommand};
use crate::config::{Drag, Gains, Robot};
use crate::control::robot::{attach_acceleration, cable_thrust, CableState, CableTarget};
use crate::control::{Allocation, FlatOutput, PayloadController, PayloadPose, PayloadTarget};
use crate::error::Result;
use crate::estimation::PayloadState;

/// What one payload-phase control step asks and expects.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct TeamStep {
    /// The robot's thrust vector and the feed-forward of its rates.
    pub thrust: ThrustCommand,
    /// a_k,c of (16): the robot's attach point's commanded acceleration plus g e3, m/s² in I.
    pub attach_acceleration: Vector3<f64>,
    /// The payload's commanded acceleration: linear (m/s², I) and angular (rad/s², L).
    pub payload_acceleration: (Vector3<f64>, Vector3<f64>),
}

/// One robot's share of the team's control (see the module documentation).
#[derive(Debug, Clone)]
pub(super) struct TeamControl {
    id: usize,
    robot: Robot,
    gravity: f64,
    control_dt: f64,
    payload_mass: f64,
    payload_inertia: Matrix3<f64>,
    payload_drag: Drag,
    gains: Gains,
    controller: PayloadController,
    sharing: Sharing,
    /// μ_j,des and its first two derivatives for every robot (N, N/s, N/s², I), kept to
    /// allocate nothing per step.
    mu: Vec<Vector3<f64>>,
    mu_dot: Vec<Vector3<f64>>,
    mu_ddot: Vec<Vector3<f64>>,
    /// The least a cable is asked to pull while robots are left out, N.
    min_pull: f64,
}

/// The allocation (9) of the team's wrench among the robots not left out, with its workspace.
#[derive(Debug, Clone)]
struct Sharing {
    /// Every robot's attach point ρ_j (L, m) and the whole team's allocation.
    rho: Vec<Vector3<f64>>,
    allocation: Allocation,
    /// The robots left out (lost ones), and, while some are, the allocation over the others
    /// with their attach points, indices and forces; the allocation's workspace.
    excluded: Vec<bool>,
    /// The robots whose leaving out was refused (the rest could not hold every wrench).
    refused: Vec<bool>,
    reduced: Option<Allocation>,
    kept_rho: Vec<Vector3<f64>>,
    kept: Vec<usize>,
    kept_mu: Vec<Vector3<f64>>,
    work: Vec<Vector3<f64>>,
}

impl Sharing {
    /// (9) over the robots the wrench is shared among, one force per robot into `mu` (zero
    /// for those left out); `limit` keeps the cables within that angle of vertical.
    fn share(
        &mut self,
        r_l: &Rotation3<f64>,
        force: &Vector3<f64>,
        moment: &Vector3<f64>,
        limit: Option<f64>,
        mu: &mut [Vector3<f64>],
    ) {
        let (a, points, out): (&Allocation, &[Vector3<f64>], &mut [Vector3<f64>]) =
            match &self.reduced {
                Some(r) => (r, &self.kept_rho, &mut self.kept_mu[..self.kept.len()]),
                None => (&self.allocation, &self.rho, &mut *mu),
            };
        match limit {
            Some(angle) => {
                a.distribute_within_angle(points, r_l, force, moment, angle, out, &mut self.work);
            }
            None => a.distribute(points, r_l, force, moment, out),
        }
        if self.reduced.is_some() {
            mu.fill(Vector3::zeros());
            for (i, &k) in self.kept.iter().enumerate() {
                mu[k] = self.kept_mu[i];
            }
        }
    }

    /// The allocation over the robots not left out; `false` (and nothing changed but the lists)
    /// when their attach points cannot apply every wrench.
    fn rebuild(&mut self) -> bool {
        self.kept.clear();
        self.kept_rho.clear();
        for (k, r) in self.rho.iter().enumerate() {
            if !self.excluded[k] {
                self.kept.push(k);
                self.kept_rho.push(*r);
            }
        }
        if self.kept.len() == self.rho.len() {
            self.reduced = None;
            return true;
        }
        match Allocation::new(&self.kept_rho) {
            Ok(a) => {
                self.reduced = Some(a);
                true
            }
            Err(_) => false,
        }
    }
}

impl TeamControl {
    /// For robot `id` (its airframe `robot`) of the team with attach points `rho`, carrying a
    /// payload of `mass` (kg), `inertia` (kg m², L) and `drag`, with `gains`, under `gravity`
    /// (m/s²), stepped at `control_rate` (Hz). Refused when the attach points cannot apply
    /// every wrench (rank(P) < 6).
    #[allow(clippy::too_many_arguments)]
    pub(super) fn new(
        id: usize,
        robot: &Robot,
        rho: &[Vector3<f64>],
        mass: f64,
        inertia: Matrix3<f64>,
        drag: Drag,
        gains: &Gains,
        gravity: f64,
        control_rate: f64,
    ) -> Result<Self> {
        let n = rho.len();
        Ok(Self {
            id,
            robot: robot.clone(),
            gravity,
            control_dt: 1.0 / control_rate,
            payload_mass: mass,
            payload_inertia: inertia,
            payload_drag: drag,
            gains: gains.clone(),
            controller: PayloadController::new(&gains.payload, mass, inertia, gravity),
            sharing: Sharing {
                rho: rho.to_vec(),
                allocation: Allocation::new(rho)?,
                excluded: vec![false; n],
                refused: vec![false; n],
                reduced: None,
                kept_rho: Vec::with_capacity(n),
                kept: Vec::with_capacity(n),
                kept_mu: vec![Vector3::zeros(); n],
                work: vec![Vector3::zeros(); 3 * n],
            },
            mu: vec![Vector3::zeros(); n],
            mu_dot: vec![Vector3::zeros(); n],
            mu_ddot: vec![Vector3::zeros(); n],
            min_pull: TAUT_SHARE * mass * gravity / n as f64,
        })
    }

    /// Whether robot `j` is left out of the wrench's sharing.
    pub(super) fn excluded(&self, j: usize) -> bool {
        self.sharing.excluded.get(j).copied().unwrap_or(false)
    }

    /// How many robots the wrench is shared among.
    pub(super) fn sharing_count(&self) -> usize {
        self.sharing.excluded.iter().filter(|out| !**out).count()
    }

    /// Leaves robot `j` out of the allocation (`out`) or takes it back: the wrench is shared
    /// among the others, whose attach points must still apply every wrench (rank(P) = 6, three
    /// or more non-collinear points). Returns whether the allocation now leaves `j` out; when
    /// the others cannot apply every wrench, nobody is left out (the full team's allocation
    /// stays, the best there is), and asking again changes nothing (nor costs a rebuild) until
    /// the sharing changes or `j` is taken back. Never leaves the robot itself out.
    pub(super) fn exclude(&mut self, j: usize, out: bool) -> bool {
        let sharing = &mut self.sharing;
        if j == self.id || j >= sharing.excluded.len() {
            return false;
        }
        if !out {
            sharing.refused[j] = false;
        }
        if sharing.excluded[j] == out || (out && sharing.refused[j]) {
            return sharing.excluded[j];
        }
        sharing.excluded[j] = out;
        if sharing.rebuild() {
            // Another sharing: what the others could not hold before they may hold now.
            sharing.refused.fill(false);
        } else {
            // The others cannot hold every wrench: `j` stays in.
            sharing.excluded[j] = !out;
            sharing.rebuild();
            sharing.refused[j] = out;
        }
        sharing.excluded[j]
    }

    /// The largest share of its maximum thrust any robot the wrench is shared among needs to
    /// hover, the payload level and still: its part of the payload's weight (the allocation of
    /// `m_L g e3`) plus its own weight. Every robot is taken with `robot`'s airframe (each is
    /// told only of its own), so that every robot of a uniform team reaches the same answer.
    /// `unexplained` is the payload's vertical acceleration no command explains (m/s²; its
    /// weight heavier than believed when negative): the weight hovering asks for is
    /// `m_L (g − unexplained)`.
    pub(super) fn hover_share(&mut self, robot: &Robot, gravity: f64, unexplained: f64) -> f64 {
        let weight = Vector3::z() * (self.payload_mass * (gravity - unexplained));
        // μ̇ is scratch here: the next control step writes it again.
        self.sharing.share(
            &Rotation3::identity(),
            &weight,
            &Vector3::zeros(),
            None,
            &mut self.mu_dot,
        );
        let own = Vector3::z() * (robot.mass * gravity);
        self.mu_dot
            .iter()
            .zip(&self.sharing.excluded)
            .filter(|(_, out)| !**out)
            .map(|(m, _)| (m + own).norm() / robot.max_thrust())
            .fold(0.0, f64::max)
    }

    /// Starts the payload controller's integral again (at the lift).
    pub(super) fn reset(&mut self) {
        self.controller.reset();
    }

    /// One control step on the payload estimate `payload` and the cable's state `cable`, for
    /// the payload's `reference` and its attitude target `attitude` (attitude, angular velocity
    /// and acceleration) under the controllers' `options`, `disturbance` the payload's
    /// acceleration that no command explains (m/s² in I; zero when not estimated).
    pub(super) fn step(
        &mut self,
        options: &AgentOptions,
        payload: &PayloadState,
        cable: &CableState,
        reference: &FlatOutput,
        attitude: (Rotation3<f64>, Vector3<f64>, Vector3<f64>),
        disturbance: &Vector3<f64>,
    ) -> TeamStep {
        let r_l = payload.attitude.to_rotation_matrix();
        let pose = PayloadPose {
            position: payload.position,
            velocity: payload.velocity,
            attitude: r_l,
            angular_velocity: payload.angular_velocity,
        };
        let target = PayloadTarget {
            position: reference.position,
            velocity: reference.velocity,
            acceleration: reference.acceleration,
            attitude: attitude.0,
            angular_velocity: attitude.1,
            angular_acceleration: attitude.2,
        };
        let mut cmd = self.controller.update(&pose, &target, self.control_dt);
        // The air drag the payload meets at its desired velocity (still air), which the cables'
        // force must overcome: fed forward from the plan, as the payload's mass is. It is a
        // force, not an acceleration: the payload's motion (a_L,c in (16), the robots' own
        // share m_k a_k,c, the filters' inputs) stays the commanded one.
        cmd.force += drag_force(&self.payload_drag, &reference.velocity);
        let m_l = self.payload_mass;
        // What the plan's model leaves out (a payload heavier than believed), as the
        // disturbance estimate has measured it, is cancelled the same way: a force.
        cmd.force -= disturbance * m_l;
        self.sharing.share(
            &r_l,
            &cmd.force,
            &cmd.moment,
            self.gains.allocation.max_cable_angle,
            &mut self.mu,
        );
        // Rates of μ_des from the trajectory: the allocation is linear in the force.
        let (jerk, snap) = if options.cable_feedforward {
            (reference.jerk * m_l, reference.snap * m_l)
        } else {
            (Vector3::zeros(), Vector3::zeros())
        };
        let none = Vector3::zeros();
        self.sharing
            .share(&r_l, &jerk, &none, None, &mut self.mu_dot);
        self.sharing
            .share(&r_l, &snap, &none, None, &mut self.mu_ddot);
        // Ω̇_L in (16): the desired one, or the one the payload controller's moment asks for,
        // J_L⁻¹ (M_des − Ω × J_L Ω).
        let alpha = if options.implied_payload_alpha {
            let w = &payload.angular_velocity;
            self.payload_inertia
                .try_inverse()
                .map_or(Vector3::zeros(), |inv| {
                    inv * (cmd.moment - w.cross(&(self.payload_inertia * w)))
                })
        } else {
            r_l.inverse() * (attitude.0 * attitude.2)
        };
        let k = self.id;
        // With robots left out, the rest may ask next to nothing of a cable (three corners of a
        // square carry the payload on the diagonal): a cable with no force to aim has no
        // direction to hold, and slack it breaks the cable filter's model and the attach point
        // the others fit the pose to. Below the pull that ends a take-off, the robot pulls that
        // much straight up instead (the payload controller's feedback takes the difference).
        let floor = self.min_pull;
        if self.sharing.reduced.is_some() && self.mu[k].norm() < floor {
            self.mu[k] = Vector3::z() * floor;
            self.mu_dot[k] = Vector3::zeros();
            self.mu_ddot[k] = Vector3::zeros();
        }
        let a_kc = attach_acceleration(
            &cmd.acceleration,
            &r_l,
            &payload.angular_velocity,
            &alpha,
            &self.robot.attach_point,
        );
        // The payload's commanded motion: F/m_L − g e3 and J_L⁻¹ (M − Ω × J_L Ω).
        let w = &payload.angular_velocity;
        let angular = self
            .payload_inertia
            .try_inverse()
            .map_or(Vector3::zeros(), |inv| {
                inv * (cmd.moment - w.cross(&(self.payload_inertia * w)))
            });
        let payload_acceleration = (cmd.acceleration - Vector3::z() * self.gravity, angular);
        // The robot's thrust is its cable's pull plus what moves the robot itself,
        // u ≈ μ_k + m_k (ẍ + g e3); the robot moves with the payload, so the trajectory gives
        // the feed-forward of its rates: u̇ = μ̇_k + m_k x⃛_des, ü = μ̈_k + m_k x⃜_des.
        let m = self.robot.mass;
        let rates = Some((
            self.mu_dot[k] + jerk / m_l * m,
            self.mu_ddot[k] + snap / m_l * m,
        ));
        // The robot's own drag at the payload's desired velocity, which its thrust overcomes.
        let own_drag = drag_force(&self.robot.drag, &reference.velocity);
        let thrust = match CableTarget::new(self.mu[k], self.mu_dot[k], self.mu_ddot[k]) {
            Some(target) => {
                cable_thrust(
                    &self.gains.cable,
                    self.robot.mass,
                    self.robot.cable_length,
                    cable,
                    &target,
                    &a_kc,
                ) + own_drag
            }
            None => Vector3::z() * self.robot.mass * self.gravity,
        };
        TeamStep {
            thrust: ThrustCommand { thrust, rates },
            attach_acceleration: a_kc,
            payload_acceleration,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fixtures::{attach_points, gains, payload_mass_inertia, robot};
    use approx::assert_relative_eq;
    use nalgebra::UnitQuaternion;

    const G: f64 = 9.81;

    fn control(k: usize) -> TeamControl {
        let (mass, inertia) = payload_mass_inertia();
        let drag = Drag::default();
        TeamControl::new(
            k,
            &robot(k),
            &attach_points(),
            mass,
            inertia,
            drag,
            &gains(),
            G,
            250.0,
        )
        .unwrap()
    }

    /// The payload at rest on its reference at `x`, level.
    fn at_rest(x: Vector3<f64>) -> (PayloadState, FlatOutput) {
        let payload = PayloadState {
            position: x,
            attitude: UnitQuaternion::identity(),
            velocity: Vector3::zeros(),
            angular_velocity: Vector3::zeros(),
        };
        (payload, FlatOutput::rest(x, 0.0))
    }

    #[test]
    fn on_target_at_rest_each_robot_carries_its_share_on_a_cable_along_its_force() {
        // With the estimate on the reference, the team's forces hold the payload's weight
        // exactly (the allocation's wrench), and each robot's thrust is its own weight plus
        // its cable's pull, the cable on the direction of that pull.
        let (payload, reference) = at_rest(Vector3::new(0.1, -0.2, 1.0));
        let still = (Rotation3::identity(), Vector3::zeros(), Vector3::zeros());
        let (m_l, _) = payload_mass_inertia();
        let mut pulls = Vector3::zeros();
        for k in 0..3 {
            let mut c = control(k);
            let m = robot(k).mass;
            // First the cable along the allocated force, then the step on it.
            let first = c.step(
                &AgentOptions::default(),
                &payload,
                &CableState {
                    direction: -Vector3::z(),
                    angular_velocity: Vector3::zeros(),
                },
                &reference,
                still,
                &Vector3::zeros(),
            );
            let mu = c.mu[k];
            let cable = CableState {
                direction: -mu.normalize(),
                angular_velocity: Vector3::zeros(),
            };
            let mut c = control(k);
            let s = c.step(
                &AgentOptions::default(),
                &payload,
                &cable,
                &reference,
                still,
                &Vector3::zeros(),
            );
            assert_relative_eq!(
                s.thrust.thrust,
                mu + Vector3::z() * (m * G),
                epsilon = 1e-12
            );
            assert_relative_eq!(s.attach_acceleration, Vector3::z() * G, epsilon = 1e-12);
            assert_relative_eq!(s.payload_acceleration.0, Vector3::zeros(), epsilon = 1e-12);
            assert_relative_eq!(s.payload_acceleration.1, Vector3::zeros(), epsilon = 1e-12);
            let (rate, rate_dot) = s.thrust.rates.unwrap();
            assert!(rate.norm() < 1e-12 && rate_dot.norm() < 1e-12);
            assert_eq!(first.payload_acceleration, s.payload_acceleration);
            pulls += mu;
        }
        assert_relative_eq!(pulls, Vector3::z() * (m_l * G), epsilon = 1e-12);
    }

    #[test]
    fn a_robot_left_out_carries_nothing_and_the_others_hold_the_whole_wrench() {
        // A square team of four: with robot 4 left out, the other three apply the payload's
        // weight and no moment (their forces sum to it, their moments about the centre of mass
        // vanish), robot 4's share is zero, and taking it back restores the full allocation.
        let rho = vec![
            Vector3::new(-0.25, 0.25, 0.011),
            Vector3::new(0.25, 0.25, 0.011),
            Vector3::new(0.25, -0.25, 0.011),
            Vector3::new(-0.25, -0.25, 0.011),
        ];
        let (mass, inertia) = payload_mass_inertia();
        let mut c = TeamControl::new(
            0,
            &robot(0),
            &rho,
            mass,
            inertia,
            Drag::default(),
            &gains(),
            G,
            250.0,
        )
        .unwrap();
        let weight = Vector3::z() * (mass * G);
        let full: Vec<Vector3<f64>> = {
            let mut mu = vec![Vector3::zeros(); 4];
            c.sharing.allocation.distribute(
                &rho,
                &Rotation3::identity(),
                &weight,
                &Vector3::zeros(),
                &mut mu,
            );
            mu
        };
        assert!(c.exclude(3, true));
        let mut mu = vec![Vector3::zeros(); 4];
        c.sharing.share(
            &Rotation3::identity(),
            &weight,
            &Vector3::zeros(),
            None,
            &mut mu,
        );
        assert_eq!(mu[3], Vector3::zeros());
        let total: Vector3<f64> = mu.iter().sum();
        assert_relative_eq!(total, weight, epsilon = 1e-12);
        let moment: Vector3<f64> = mu.iter().zip(&rho).map(|(m, r)| r.cross(m)).sum();
        assert_relative_eq!(moment, Vector3::zeros(), epsilon = 1e-12);
        // The corner between the two left on the diagonal carries (next to) nothing, the two on
        // the diagonal half the weight each: the statics of three corners of a square.
        assert!(mu[1].norm() < 1e-9, "{:?}", mu[1]);
        assert_relative_eq!(mu[0].z, 0.5 * mass * G, epsilon = 1e-9);
        // Each would need (m_k g + m_L g / 2) / T_max of its thrust to hover.
        let share = c.hover_share(&robot(0), G, 0.0);
        let expected = (robot(0).mass * G + 0.5 * mass * G) / robot(0).max_thrust();
        assert_relative_eq!(share, expected, epsilon = 1e-9);
        assert!(!c.exclude(3, false));
        let mut back = vec![Vector3::zeros(); 4];
        c.sharing.allocation.distribute(
            &rho,
            &Rotation3::identity(),
            &weight,
            &Vector3::zeros(),
            &mut back,
        );
        assert_eq!(back, full);
        assert!(c.sharing.reduced.is_none());
        // Three robots cannot lose one: the allocation keeps everybody.
        let mut three = control(0);
        assert!(!three.exclude(2, true));
        assert!(three.sharing.reduced.is_none());
        // Asked again, it is refused at once (remembered until taken back), and nothing moved.
        assert!(three.sharing.refused[2]);
        assert!(!three.exclude(2, true));
        assert!(!three.excluded(2) && three.sharing_count() == 3);
        assert!(!three.exclude(2, false));
        assert!(!three.sharing.refused[2]);
        // Nor can a robot leave itself out.
        assert!(!c.exclude(0, true));
    }

    #[test]
    fn a_payload_below_its_reference_is_asked_up_with_the_position_gain() {
        let (payload, mut reference) = at_rest(Vector3::new(0.0, 0.0, 1.0));
        reference.position.z += 0.1;
        let still = (Rotation3::identity(), Vector3::zeros(), Vector3::zeros());
        let cable = CableState {
            direction: -Vector3::z(),
            angular_velocity: Vector3::zeros(),
        };
        let s = control(0).step(
            &AgentOptions::default(),
            &payload,
            &cable,
            &reference,
            still,
            &Vector3::zeros(),
        );
        // (6): K_p,z e_z + K_i,z ∫e_z over the first step.
        let kz = gains().payload.kp[2];
        let iz = gains().payload.ki[2];
        assert_relative_eq!(
            s.payload_acceleration.0.z,
            kz * 0.1 + iz * 0.1 * 0.004,
            epsilon = 1e-12
        );
    }
}

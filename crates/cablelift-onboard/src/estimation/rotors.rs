//! A robot's watch on its own rotors: which one gives less thrust than its speed says, and how
//! much less, from its gyro and its measured rotor speeds.
//!
//! Euler's equation for the robot's body, `J Ω̇ + Ω × J Ω = M + d`, with `M` the moment its
//! rotors give at their measured speeds on the nominal coefficients (the X layout of
//! [`crate::control::mixer::YAW_SIGN`]), leaves a residual `d` that in sound flight is the
//! gyro's noise differentiated and what small moments the model lacks. A rotor i that gives
//! only a share η of its thrust (a chipped propeller; a motor whose speed is measured but whose
//! thrust is not) adds `(η − 1) t_i c_i`, `t_i = k_f ω_i²` its nominal thrust and `c_i` its
//! column of the mixer: `a (s_x, s_y)` in roll and pitch with the signs of its quadrant, and its
//! yaw moment ratio. The four quadrants point four different ways, so the roll and pitch part
//! of the residual tells the rotor (the one whose diagonal it lies along, with the sign of a
//! loss) and its size the share lost: `δ_i = d · (s_x, s_y) / (2 a t_i)`.
//!
//! The residual is low-passed over [`ROTOR_WINDOW`] (the mean of Ω̇ over a window is the gyro's
//! change over it, so the noise falls as the window's length); a rotor is noticed once its
//! fit, at least [`ROTOR_LOSS`] lost and explaining most of the residual, holds for
//! [`ROTOR_CONFIRM`]. From then on its share is the fit averaged over that time, which the
//! mixer allocates on; a rotor whose share comes back above half that loss for as long (a
//! fault that passes) is sound again.
//! The yaw part of the residual is left out: a rotor's yaw moment is k_m/k_f ≈ 0.016 m of its
//! thrust against a roll and pitch arm of 0.076 m, and a yaw loop at its limit would pass for it.
//! The watch runs while the robot flies on its rotors (its caller pauses it on the ground).

use nalgebra::{Matrix3, Vector2, Vector3};

use super::checks;
use crate::config::Robot;
use crate::error::{Error, Result};

/// Time constant of the residual's low-pass, s: ten periods of a 100 Hz attitude loop, a tenth
/// of the time a robot at hover takes to fall its own height when a rotor gives out.
pub const ROTOR_WINDOW: f64 = 0.05;

/// The least share of its thrust a rotor must have lost to be noticed: well outside what the
/// build spreads of rotors give (a few per cent of k_f; 5 % is a poorly matched set) and what
/// the rotors' own turbulent thrust noise averages to over the window.
pub const ROTOR_LOSS: f64 = 0.15;

/// How long the fit must hold before the rotor is noticed, s: two windows.
pub const ROTOR_CONFIRM: f64 = 0.1;

/// The share of the residual's roll and pitch part that the fitted rotor must explain: the
/// rest (across its diagonal) at most half of it.
const EXPLAINED: f64 = 0.5;

/// The watch of the module documentation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RotorMonitor {
    inertia: Matrix3<f64>,
    /// `a = arm / √2`, m, and k_f.
    arm: f64,
    kf: f64,
    /// The last reading: stamp (s) and angular velocity (rad/s, body).
    last: Option<(f64, Vector3<f64>)>,
    /// Low-passed residual moment, N m (body), and nominal rotor thrusts, N.
    residual: Vector3<f64>,
    thrusts: [f64; 4],
    /// The rotor the fit points at and since when (s).
    suspect: Option<(usize, f64)>,
    /// The rotor noticed, and its share of thrust (the fit, averaged over [`ROTOR_CONFIRM`]).
    weak: Option<(usize, f64)>,
    /// Since when a noticed rotor's share has been back above half the loss that notices it.
    healed: Option<f64>,
}

/// The signs of each rotor's roll and pitch moment (the mixer's X layout).
const QUADRANT: [(f64, f64); 4] = [(1.0, -1.0), (1.0, 1.0), (-1.0, 1.0), (-1.0, -1.0)];

impl RotorMonitor {
    #[must_use]
    pub fn new(robot: &Robot) -> Self {
        Self {
            inertia: robot.inertia,
            arm: robot.arm_length * std::f64::consts::FRAC_1_SQRT_2,
            kf: robot.rotor.thrust_coefficient,
            last: None,
            residual: Vector3::zeros(),
            thrusts: [0.0; 4],
            suspect: None,
            weak: None,
            healed: None,
        }
    }

    /// One IMU reading: gyro (rad/s, body) and measured rotor speeds (rad/s). Returns the rotor
    /// when this reading makes it noticed. Refused (`InvalidInput`) when not finite.
    pub fn update(
        &mut self,
        stamp: f64,
        gyro: &Vector3<f64>,
        speeds: &[f64; 4],
    ) -> Result<Option<usize>> {
        checks::time("stamp", stamp)?;
        checks::vector("gyro", gyro)?;
        if !speeds.iter().all(|w| w.is_finite()) {
            return Err(Error::InvalidInput(format!(
                "rotor speeds must be finite, got {speeds:?}"
            )));
        }
        let Some((before, omega)) = self.last.replace((stamp, *gyro)) else {
            return Ok(None);
        };
        let dt = stamp - before;
        if dt <= 0.0 {
            return Ok(None);
        }
        let t = speeds.map(|w| self.kf * w * w);
        if self.thrusts == [0.0; 4] {
            // The first reading after a start or a pause: the thrusts are what they are.
            self.thrusts = t;
        }
        let a = self.arm;
        let moment = Vector3::new(
            a * (t[0] + t[1] - t[2] - t[3]),
            a * (-t[0] + t[1] + t[2] - t[3]),
            0.0,
        );
        // The mean of Ω̇ over the step is exact from the gyro; the gyroscopic term at its middle.
        let mid = (omega + gyro) * 0.5;
        let d = self.inertia * (gyro - omega) / dt + mid.cross(&(self.inertia * mid)) - moment;
        let d = Vector3::new(d.x, d.y, 0.0);
        let k = (dt / ROTOR_WINDOW).min(1.0);
        self.residual += (d - self.residual) * k;
        for (lp, ti) in self.thrusts.iter_mut().zip(&t) {
            *lp += (ti - *lp) * k;
        }
        if let Some((rotor, share)) = self.weak {
            // Noticed: the share follows the residual along that rotor's diagonal, averaged
            // over the confirmation time; a rotor back above half the loss that noticed it for
            // as long is sound again.
            let now = self.share_of(rotor).unwrap_or(share);
            let share = share + (now - share) * (dt / ROTOR_CONFIRM).min(1.0);
            self.weak = Some((rotor, share));
            if share > 1.0 - 0.5 * ROTOR_LOSS {
                let since = *self.healed.get_or_insert(stamp);
                if stamp - since >= ROTOR_CONFIRM {
                    self.weak = None;
                    self.healed = None;
                    self.suspect = None;
                }
            } else {
                self.healed = None;
            }
            return Ok(None);
        }
        match self.fit().filter(|&(_, s)| s <= 1.0 - ROTOR_LOSS) {
            Some((i, s)) => {
                let since = match self.suspect {
                    Some((j, since)) if j == i => since,
                    _ => stamp,
                };
                self.suspect = Some((i, since));
                if stamp - since >= ROTOR_CONFIRM {
                    self.weak = Some((i, s));
                    return Ok(Some(i));
                }
            }
            None => self.suspect = None,
        }
        Ok(None)
    }

    /// The rotor the residual points at and its share of thrust, if one explains it.
    fn fit(&self) -> Option<(usize, f64)> {
        let r = Vector2::new(self.residual.x, self.residual.y);
        let (i, along) = (0..4)
            .map(|i| {
                let s = Vector2::new(QUADRANT[i].0, QUADRANT[i].1) / std::f64::consts::SQRT_2;
                (i, r.dot(&s))
            })
            .min_by(|a, b| a.1.total_cmp(&b.1))?;
        // A loss pulls the residual against the rotor's own quadrant.
        let across = (r.norm_squared() - along * along).max(0.0).sqrt();
        if along >= 0.0 || across > EXPLAINED * along.abs() {
            return None;
        }
        Some((i, self.share_of(i)?))
    }

    /// Stops the watch until the next reading (the robot on the ground, or its rotors stopped:
    /// contact moments and idle rotors are no flight). A rotor noticed stays noticed.
    pub fn pause(&mut self) {
        self.last = None;
        self.suspect = None;
        self.healed = None;
        self.residual = Vector3::zeros();
        self.thrusts = [0.0; 4];
    }

    /// Rotor `i`'s share of thrust as the residual along its diagonal says, whatever lies
    /// across it (`None` while it gives no thrust).
    fn share_of(&self, i: usize) -> Option<f64> {
        if self.thrusts[i] <= 0.0 {
            return None;
        }
        let s = Vector2::new(QUADRANT[i].0, QUADRANT[i].1);
        let along = Vector2::new(self.residual.x, self.residual.y).dot(&s);
        // d = (η − 1) t_i a (s_x, s_y): along s, 2 a t_i (η − 1).
        Some((1.0 + along / (2.0 * self.arm * self.thrusts[i])).clamp(0.0, 1.0))
    }

    /// The rotor noticed weak and its share of thrust, once noticed.
    #[must_use]
    pub fn weak(&self) -> Option<(usize, f64)> {
        self.weak
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::mixer::{Mixer, YAW_SIGN};
    use crate::fixtures::robot;
    use rand::rngs::StdRng;
    use rand::{Rng, SeedableRng};
    use rand_distr::StandardNormal;

    /// A robot's body flown for `seconds` on a rate-damping attitude loop with a random moment
    /// added (its controllers at work), through the sound mixer; its rotors give
    /// `shares` of their thrust (the truth), the gyro reads with `gyro_noise` (rad/s, 1σ) and
    /// the rotor speeds with 2 % (the speed controllers' reading) at 250 Hz. Returns what the
    /// monitor noticed, when (s), and the monitor.
    fn fly(
        shares: [f64; 4],
        gyro_noise: f64,
        seconds: f64,
        seed: u64,
    ) -> (Option<(usize, f64)>, RotorMonitor) {
        let r = robot(0);
        let mixer = Mixer::new(&r);
        let mut monitor = RotorMonitor::new(&r);
        let mut rng = StdRng::seed_from_u64(seed);
        let (dt, sub) = (0.004, 8);
        let mut omega = Vector3::<f64>::zeros();
        let mut push = Vector3::<f64>::zeros();
        let mut noticed = None;
        let a = r.arm_length * std::f64::consts::FRAC_1_SQRT_2;
        let c = r.rotor.moment_coefficient / r.rotor.thrust_coefficient;
        let hover = 0.75 * r.max_thrust();
        for step in 0..(seconds / dt) as usize {
            // A slowly wandering moment demand, and damping of the rates.
            let kick = Vector3::from_fn(|_, _| rng.sample::<f64, _>(StandardNormal)) * 4e-4;
            push = push * 0.98 + kick;
            let moment = push - omega.component_mul(&Vector3::new(0.02, 0.02, 0.005));
            let speeds = mixer.speeds(hover, &moment);
            // The truth: each rotor's real thrust, and Euler's equation in substeps.
            let t =
                [0, 1, 2, 3].map(|i| shares[i] * r.rotor.thrust_coefficient * speeds[i].powi(2));
            let real = Vector3::new(
                a * (t[0] + t[1] - t[2] - t[3]),
                a * (-t[0] + t[1] + t[2] - t[3]),
                c * (0..4).map(|i| YAW_SIGN[i] * t[i]).sum::<f64>(),
            );
            let inv = r.inertia.try_inverse().unwrap();
            for _ in 0..sub {
                let w_dot = inv * (real - omega.cross(&(r.inertia * omega)));
                omega += w_dot * (dt / sub as f64);
            }
            let gyro =
                omega + Vector3::from_fn(|_, _| rng.sample::<f64, _>(StandardNormal)) * gyro_noise;
            let stamp = (step + 1) as f64 * dt;
            let read = speeds.map(|w| w * (1.0 + 0.02 * rng.sample::<f64, _>(StandardNormal)));
            if let Some(i) = monitor.update(stamp, &gyro, &read).unwrap() {
                noticed.get_or_insert((i, stamp));
            }
        }
        (noticed, monitor)
    }

    #[test]
    fn a_weak_rotor_is_found_and_its_share_measured() {
        // Each rotor in turn, at shares from a rotor half gone to one just past the threshold,
        // under vibration-level gyro noise: noticed within the confirmation time and a few
        // windows, the right rotor, its share to within 0.03 after a second.
        let mut rng = StdRng::seed_from_u64(7);
        for case in 0..12 {
            let rotor = case % 4;
            let share = rng.random_range(0.4..(1.0 - ROTOR_LOSS - 0.05));
            let mut shares = [1.0; 4];
            shares[rotor] = share;
            let (noticed, monitor) = fly(shares, 0.02, 1.5, case as u64);
            let (i, at) =
                noticed.unwrap_or_else(|| panic!("rotor {rotor} at {share:.2}: not noticed"));
            assert_eq!(i, rotor, "share {share:.2}");
            assert!(
                at <= ROTOR_CONFIRM + 4.0 * ROTOR_WINDOW + 0.01,
                "rotor {rotor} at {share:.2}: after {at} s"
            );
            let (j, measured) = monitor.weak().unwrap();
            assert_eq!(j, rotor);
            assert!(
                (measured - share).abs() < 0.03,
                "rotor {rotor}: {measured:.3} for {share:.3}"
            );
        }
    }

    #[test]
    fn sound_rotors_and_a_spread_of_builds_are_never_taken_for_a_weak_one() {
        // A minute each: sound rotors, and rotors a few per cent apart (a matched set is within
        // 2 %, a poor one 5 %), under gyro noise up to vibration's.
        let mut rng = StdRng::seed_from_u64(11);
        for case in 0..4 {
            let spread = if case == 0 { 0.0 } else { 0.05 };
            let shares = [0, 1, 2, 3].map(|_| 1.0 + spread * rng.random_range(-1.0..1.0));
            let (noticed, monitor) = fly(shares, 0.03, 60.0, 100 + case);
            assert_eq!(noticed, None, "{shares:?}");
            assert_eq!(monitor.weak(), None);
        }
    }
}

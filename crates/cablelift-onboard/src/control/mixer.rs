//! Rotor allocation: from a robot's thrust and body moment to its four rotor speeds, with
//! saturation that keeps thrust and roll/pitch before yaw.
//!
//! A rotor known to give only a share η of its thrust (a damaged propeller, a weak motor:
//! [`Mixer::set_effectiveness`]) is allocated on the thrust it really gives: its range is
//! η times the sound one's, and its speed for a thrust t is √(t / (η k_f)). Such a rotor and
//! the one opposite must give the same thrust for no roll or pitch moment, so the robot may
//! no longer hold its yaw: the yaw moment is then the one, among those its rotors can give
//! with the thrust and the roll and pitch moments asked for, nearest to the one asked for
//! (the robot turns about its thrust axis, as a quadrotor that lost a rotor must).

use nalgebra::{Matrix4, Vector3, Vector4};

use crate::config::Robot;

/// Sign of each rotor's yaw moment `±k_m ω²` in the X layout: rotor i at angle π/4 + iπ/2 from
/// the body x axis (0 front-left, 1 rear-left, 2 rear-right, 3 front-right, seen from above
/// with x forward and z up); rotors 0 and 2 spin counter-clockwise seen from above, so their
/// drag turns the body clockwise (−k_m ω²), rotors 1 and 3 the other way (+k_m ω²).
pub const YAW_SIGN: [f64; 4] = [-1.0, 1.0, -1.0, 1.0];

/// The inverse of the X-layout mixer of one airframe.
#[derive(Debug, Clone, Copy)]
pub struct Mixer {
    inverse: Matrix4<f64>,
    thrust_min: f64,
    thrust_max: f64,
    kf: f64,
    /// The share of its thrust each rotor gives (1: sound).
    effectiveness: [f64; 4],
}

/// The least rotor effectiveness a mixer takes: below it a rotor is taken as giving this share
/// (a rotor that gives nothing has no speed for any thrust).
pub const MIN_EFFECTIVENESS: f64 = 0.05;

impl Mixer {
    /// For `robot`'s arm and rotor coefficients (the X layout of [`YAW_SIGN`]).
    #[must_use]
    pub fn new(robot: &Robot) -> Self {
        let a = robot.arm_length * std::f64::consts::FRAC_1_SQRT_2;
        let c = robot.rotor.moment_coefficient / robot.rotor.thrust_coefficient;
        // [f, Mx, My, Mz] = A [f0, f1, f2, f3]
        let forward = Matrix4::new(
            1.0,
            1.0,
            1.0,
            1.0,
            a,
            a,
            -a,
            -a,
            -a,
            a,
            a,
            -a,
            c * YAW_SIGN[0],
            c * YAW_SIGN[1],
            c * YAW_SIGN[2],
            c * YAW_SIGN[3],
        );
        let kf = robot.rotor.thrust_coefficient;
        Self {
            inverse: forward
                .try_inverse()
                .expect("the X mixer is invertible for a > 0, c > 0"),
            thrust_min: kf * robot.rotor.speed_min.powi(2),
            thrust_max: kf * robot.rotor.speed_max.powi(2),
            kf,
            effectiveness: [1.0; 4],
        }
    }

    /// Tells the mixer the share of its thrust each rotor gives (clamped to
    /// [[`MIN_EFFECTIVENESS`], 1]; a non-finite share is taken as a sound rotor).
    pub fn set_effectiveness(&mut self, effectiveness: [f64; 4]) {
        for (e, &v) in self.effectiveness.iter_mut().zip(&effectiveness) {
            *e = if v.is_finite() {
                v.clamp(MIN_EFFECTIVENESS, 1.0)
            } else {
                1.0
            };
        }
    }

    /// The share of its thrust each rotor is taken to give.
    #[must_use]
    pub fn effectiveness(&self) -> [f64; 4] {
        self.effectiveness
    }

    /// Rotor speeds (rad/s) for total thrust `thrust` (N) and body moment `moment` (N m). When
    /// a rotor would leave its range, the yaw moment is given up first, then roll and pitch
    /// are scaled down together; the thrust is kept as far as the range allows.
    #[must_use]
    pub fn speeds(&self, thrust: f64, moment: &Vector3<f64>) -> [f64; 4] {
        if self.effectiveness != [1.0; 4] {
            return self.speeds_weakened(thrust, moment);
        }
        let thrust = thrust.clamp(4.0 * self.thrust_min, 4.0 * self.thrust_max);
        let solve = |mx: f64, my: f64, mz: f64| self.inverse * Vector4::new(thrust, mx, my, mz);
        let fits = |f: &Vector4<f64>| {
            f.iter()
                .all(|&x| x >= self.thrust_min - 1e-12 && x <= self.thrust_max + 1e-12)
        };
        let mut f = solve(moment.x, moment.y, moment.z);
        if !fits(&f) {
            // Largest share s of the yaw moment that fits.
            if fits(&solve(moment.x, moment.y, 0.0)) {
                let s = largest_share(|s| fits(&solve(moment.x, moment.y, s * moment.z)));
                f = solve(moment.x, moment.y, s * moment.z);
            } else {
                let s = largest_share(|s| fits(&solve(s * moment.x, s * moment.y, 0.0)));
                f = solve(s * moment.x, s * moment.y, 0.0);
            }
        }
        let mut speeds = [0.0; 4];
        for (w, fi) in speeds.iter_mut().zip(f.iter()) {
            *w = (fi.clamp(self.thrust_min, self.thrust_max) / self.kf).sqrt();
        }
        speeds
    }

    /// [`Self::speeds`] with rotors that give less than their thrust (module documentation).
    /// Each rotor's thrust t_i lies in η_i [t_min, t_max]. With the thrust and the roll and
    /// pitch moments fixed, the rotor thrusts are affine in the yaw moment, t = t₀ + M_z g, so
    /// the yaw moments they can give form an interval (each rotor's range bounds it on one
    /// side or the other): the yaw moment is the nearest point of it to the one asked for.
    /// Where no yaw moment fits, roll and pitch are scaled down together until one does, and
    /// where none fits even without them, the thrust is the nearest the rotors can give level.
    fn speeds_weakened(&self, thrust: f64, moment: &Vector3<f64>) -> [f64; 4] {
        let lo = self.effectiveness.map(|e| e * self.thrust_min);
        let hi = self.effectiveness.map(|e| e * self.thrust_max);
        let total = (lo.iter().sum::<f64>(), hi.iter().sum::<f64>());
        let g = self.inverse.column(3).into_owned();
        // The interval of yaw moments that fit with thrust `t` and roll/pitch (mx, my).
        let interval = |t: f64, mx: f64, my: f64| {
            let base = self.inverse * Vector4::new(t, mx, my, 0.0);
            let (mut from, mut to) = (f64::NEG_INFINITY, f64::INFINITY);
            for i in 0..4 {
                let (a, b) = ((lo[i] - base[i]) / g[i], (hi[i] - base[i]) / g[i]);
                from = from.max(a.min(b));
                to = to.min(a.max(b));
            }
            (from <= to + 1e-15).then_some((base, from, to.max(from)))
        };
        let pick = |(base, from, to): (Vector4<f64>, f64, f64)| base + g * moment.z.clamp(from, to);
        let mut t = thrust.clamp(total.0, total.1);
        if interval(t, 0.0, 0.0).is_none() {
            // More (or less) thrust than the rotors give level: the nearest they do. Every
            // rotor at the least of the upper ends gives a level thrust; the level thrusts
            // form an interval, so bisection from there finds its end towards the one asked.
            let even = hi.iter().copied().fold(f64::INFINITY, f64::min);
            let inside = 4.0 * even.max(lo.iter().copied().fold(0.0, f64::max));
            if interval(inside, 0.0, 0.0).is_some() {
                let towards = |s: f64| inside + s * (t - inside);
                t = towards(largest_share(|s| interval(towards(s), 0.0, 0.0).is_some()));
            }
        }
        let f = if let Some(fit) = interval(t, moment.x, moment.y) {
            pick(fit)
        } else {
            // Largest share of roll and pitch with which some yaw moment fits (the shares that
            // fit are an interval containing 0 when 0 fits).
            match interval(t, 0.0, 0.0) {
                Some(level) => {
                    let a = largest_share(|a| interval(t, a * moment.x, a * moment.y).is_some());
                    interval(t, a * moment.x, a * moment.y).map_or_else(|| pick(level), pick)
                }
                None => {
                    // Not even level: each rotor at the end of its range nearest its share.
                    let base = self.inverse * Vector4::new(t, 0.0, 0.0, 0.0);
                    Vector4::from_fn(|i, _| base[i].clamp(lo[i], hi[i]))
                }
            }
        };
        let mut speeds = [0.0; 4];
        for i in 0..4 {
            speeds[i] = (f[i].clamp(lo[i], hi[i]) / (self.effectiveness[i] * self.kf)).sqrt();
        }
        speeds
    }
}

/// The largest share s in [0, 1] for which `fits(s)` holds, `fits` being true on an interval
/// that contains 0 (bisection to 2⁻³⁰; 0 when only 0 fits).
fn largest_share(fits: impl Fn(f64) -> bool) -> f64 {
    let (mut lo, mut hi) = (0.0, 1.0);
    for _ in 0..30 {
        let mid = 0.5 * (lo + hi);
        if fits(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

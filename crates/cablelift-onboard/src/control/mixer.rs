//! Rotor allocation: from a robot's thrust and body moment to its four rotor speeds, with
//! saturation that keeps thrust and roll/pitch before yaw.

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
}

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
        }
    }

    /// Rotor speeds (rad/s) for total thrust `thrust` (N) and body moment `moment` (N m). When
    /// a rotor would leave its range, the yaw moment is given up first, then roll and pitch
    /// are scaled down together; the thrust is kept as far as the range allows.
    #[must_use]
    pub fn speeds(&self, thrust: f64, moment: &Vector3<f64>) -> [f64; 4] {
        let thrust = thrust.clamp(4.0 * self.thrust_min, 4.0 * self.thrust_max);
        let solve = |mx: f64, my: f64, mz: f64| self.inverse * Vector4::new(thrust, mx, my, mz);
        let fits = |f: &Vector4<f64>| {
            f.iter()
                .all(|&x| x >= self.thrust_min - 1e-12 && x <= self.thrust_max + 1e-12)
        };
        let mut f = solve(moment.x, moment.y, moment.z);
        if !fits(&f) {
            // Largest share s of the yaw moment that fits (bisection on a monotone condition).
            let scale = |make: &dyn Fn(f64) -> Vector4<f64>| {
                let (mut lo, mut hi) = (0.0, 1.0);
                for _ in 0..30 {
                    let mid = 0.5 * (lo + hi);
                    if fits(&make(mid)) {
                        lo = mid
                    } else {
                        hi = mid
                    }
                }
                lo
            };
            if fits(&solve(moment.x, moment.y, 0.0)) {
                let s = scale(&|s| solve(moment.x, moment.y, s * moment.z));
                f = solve(moment.x, moment.y, s * moment.z);
            } else {
                let s = scale(&|s| solve(s * moment.x, s * moment.y, 0.0));
                f = solve(s * moment.x, s * moment.y, 0.0);
            }
        }
        let mut speeds = [0.0; 4];
        for (w, fi) in speeds.iter_mut().zip(f.iter()) {
            *w = (fi.clamp(self.thrust_min, self.thrust_max) / self.kf).sqrt();
        }
        speeds
    }
}

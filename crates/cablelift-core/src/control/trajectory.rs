//! Reference trajectories of the payload, with analytic derivatives up to snap.

use nalgebra::Vector3;

/// A point of a reference: position and its first four derivatives (m, m/s, m/s², m/s³, m/s⁴),
/// in I, and the yaw with its first two derivatives (rad, rad/s, rad/s²).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlatOutput {
    pub position: Vector3<f64>,
    pub velocity: Vector3<f64>,
    pub acceleration: Vector3<f64>,
    pub jerk: Vector3<f64>,
    pub snap: Vector3<f64>,
    pub yaw: f64,
    pub yaw_rate: f64,
    pub yaw_acceleration: f64,
}

impl FlatOutput {
    /// At rest at `position` with yaw `yaw`.
    #[must_use]
    pub fn rest(position: Vector3<f64>, yaw: f64) -> Self {
        Self {
            position,
            velocity: Vector3::zeros(),
            acceleration: Vector3::zeros(),
            jerk: Vector3::zeros(),
            snap: Vector3::zeros(),
            yaw,
            yaw_rate: 0.0,
            yaw_acceleration: 0.0,
        }
    }
}

/// A reference defined for `0 ≤ t ≤ duration()` (held at its ends outside).
pub trait Reference {
    /// The reference at time `t` (s) from its start.
    fn sample(&self, t: f64) -> FlatOutput;
    /// Its length, s.
    fn duration(&self) -> f64;
}

/// (31) `[r cos(2πt/T), r sin(2πt/T), h]`, level, flown for `periods` periods.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Circle {
    pub radius: f64,
    pub period: f64,
    pub height: f64,
    pub periods: f64,
}

impl Reference for Circle {
    fn sample(&self, t: f64) -> FlatOutput {
        let t = t.clamp(0.0, self.duration());
        let w = 2.0 * std::f64::consts::PI / self.period;
        let (s, c) = (w * t).sin_cos();
        let r = self.radius;
        // dⁿ/dtⁿ [cos wt, sin wt] = wⁿ [cos(wt + nπ/2), sin(wt + nπ/2)]
        let d = |n: i32| {
            let k = r * w.powi(n);
            match n % 4 {
                0 => Vector3::new(k * c, k * s, 0.0),
                1 => Vector3::new(-k * s, k * c, 0.0),
                2 => Vector3::new(-k * c, -k * s, 0.0),
                _ => Vector3::new(k * s, -k * c, 0.0),
            }
        };
        FlatOutput {
            position: d(0) + Vector3::z() * self.height,
            velocity: d(1),
            acceleration: d(2),
            jerk: d(3),
            snap: d(4),
            yaw: 0.0,
            yaw_rate: 0.0,
            yaw_acceleration: 0.0,
        }
    }

    fn duration(&self) -> f64 {
        self.period * self.periods
    }
}

/// (32) `[A_x (1 − cos(2πt/T)), A_y sin(4πt/T), h]`, level, flown for `periods` periods.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lissajous {
    pub ax: f64,
    pub ay: f64,
    pub period: f64,
    pub height: f64,
    pub periods: f64,
}

impl Reference for Lissajous {
    fn sample(&self, t: f64) -> FlatOutput {
        let t = t.clamp(0.0, self.duration());
        let w = 2.0 * std::f64::consts::PI / self.period;
        // dⁿ/dtⁿ cos(at) = aⁿ cos(at + nπ/2), dⁿ/dtⁿ sin(at) = aⁿ sin(at + nπ/2)
        let cos_n =
            |a: f64, n: i32| a.powi(n) * (a * t + f64::from(n) * std::f64::consts::FRAC_PI_2).cos();
        let sin_n =
            |a: f64, n: i32| a.powi(n) * (a * t + f64::from(n) * std::f64::consts::FRAC_PI_2).sin();
        let d = |n: i32| Vector3::new(-self.ax * cos_n(w, n), self.ay * sin_n(2.0 * w, n), 0.0);
        FlatOutput {
            position: Vector3::new(
                self.ax * (1.0 - (w * t).cos()),
                self.ay * (2.0 * w * t).sin(),
                self.height,
            ),
            velocity: d(1),
            acceleration: d(2),
            jerk: d(3),
            snap: d(4),
            yaw: 0.0,
            yaw_rate: 0.0,
            yaw_acceleration: 0.0,
        }
    }

    fn duration(&self) -> f64 {
        self.period * self.periods
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// Each derivative is the central difference of the one before, to O(h²).
    fn check_derivatives(reference: &dyn Reference, t: f64) {
        let h = 1e-4;
        let (a, b) = (reference.sample(t - h), reference.sample(t + h));
        let pairs = [
            (a.position, b.position, reference.sample(t).velocity),
            (a.velocity, b.velocity, reference.sample(t).acceleration),
            (a.acceleration, b.acceleration, reference.sample(t).jerk),
            (a.jerk, b.jerk, reference.sample(t).snap),
        ];
        for (i, (lo, hi, d)) in pairs.iter().enumerate() {
            let fd = (hi - lo) / (2.0 * h);
            // Truncation h²/6 |f'''| with |f'''| ≤ (2π/T)^(i+3) A; 1e-5 relative is generous.
            assert!(
                (fd - d).norm() <= 1e-5 * (1.0 + d.norm()),
                "derivative {}: {fd} vs {d}",
                i + 1
            );
        }
    }

    proptest! {
        #[test]
        fn circle_derivatives_are_consistent(t in 0.01f64..11.9) {
            check_derivatives(&Circle { radius: 0.6, period: 6.0, height: 0.3, periods: 2.0 }, t);
        }

        #[test]
        fn lissajous_derivatives_are_consistent(t in 0.01f64..15.9) {
            check_derivatives(&Lissajous { ax: 1.2, ay: 0.8, period: 16.0, height: 0.3, periods: 1.0 }, t);
        }
    }

    #[test]
    fn the_papers_trajectories_at_known_times() {
        let c = Circle {
            radius: 0.6,
            period: 6.0,
            height: 0.3,
            periods: 2.0,
        };
        assert!((c.sample(0.0).position - Vector3::new(0.6, 0.0, 0.3)).norm() < 1e-15);
        assert!((c.sample(1.5).position - Vector3::new(0.0, 0.6, 0.3)).norm() < 1e-15);
        // Speed 2πr/T = 0.628 m/s, centripetal acceleration v²/r.
        let v = 2.0 * std::f64::consts::PI * 0.6 / 6.0;
        assert!((c.sample(2.0).velocity.norm() - v).abs() < 1e-14);
        assert!((c.sample(2.0).acceleration.norm() - v * v / 0.6).abs() < 1e-14);
        let l = Lissajous {
            ax: 1.2,
            ay: 0.8,
            period: 16.0,
            height: 0.3,
            periods: 1.0,
        };
        assert!((l.sample(0.0).position - Vector3::new(0.0, 0.0, 0.3)).norm() < 1e-15);
        assert!((l.sample(8.0).position - Vector3::new(2.4, 0.0, 0.3)).norm() < 1e-14);
        assert!((l.sample(4.0).position - Vector3::new(1.2, 0.0, 0.3)).norm() < 1e-14);
    }
}

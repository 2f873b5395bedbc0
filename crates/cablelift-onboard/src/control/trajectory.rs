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
    /// At `position` with the given velocity, acceleration, jerk and snap, with yaw 0 held.
    #[must_use]
    pub fn without_yaw(position: Vector3<f64>, derivatives: [Vector3<f64>; 4]) -> Self {
        let [velocity, acceleration, jerk, snap] = derivatives;
        Self {
            position,
            velocity,
            acceleration,
            jerk,
            snap,
            yaw: 0.0,
            yaw_rate: 0.0,
            yaw_acceleration: 0.0,
        }
    }

    /// At rest at `position` with yaw `yaw`.
    #[must_use]
    pub fn rest(position: Vector3<f64>, yaw: f64) -> Self {
        Self {
            yaw,
            ..Self::without_yaw(position, [Vector3::zeros(); 4])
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
        FlatOutput::without_yaw(d(0) + Vector3::z() * self.height, [d(1), d(2), d(3), d(4)])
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
        FlatOutput::without_yaw(
            Vector3::new(
                self.ax * (1.0 - (w * t).cos()),
                self.ay * (2.0 * w * t).sin(),
                self.height,
            ),
            [d(1), d(2), d(3), d(4)],
        )
    }

    fn duration(&self) -> f64 {
        self.period * self.periods
    }
}

/// A minimum-snap polynomial between two points whose position, velocity, acceleration and
/// jerk are all given: with eight boundary conditions per axis the snap-optimal curve is the
/// unique degree-7 polynomial through them (the Euler–Lagrange equation of ∫ snap² is
/// x⁽⁸⁾ = 0), found by one 4×4 solve per axis. Yaw moves with the same profile.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MinSnapSegment {
    coefficients: [Vector3<f64>; 8],
    yaw: [f64; 8],
    duration: f64,
}

impl MinSnapSegment {
    /// From `start` to `end` in `duration` seconds (> 0).
    #[must_use]
    pub fn new(start: &FlatOutput, end: &FlatOutput, duration: f64) -> Self {
        let t = duration.max(1e-6);
        // p(τ) = Σ c_i τ^i; c0..c3 from the start, c4..c7 from p⁽ᵈ⁾(T) = end_d, d = 0..3.
        let mut m = nalgebra::Matrix4::zeros();
        for d in 0..4 {
            for (col, i) in (4..8).enumerate() {
                m[(d, col)] = falling(i, d) * t.powi(i as i32 - d as i32);
            }
        }
        let lu = m.lu();
        let solve_axis = |s: [f64; 4], e: [f64; 4]| -> [f64; 8] {
            let head = [s[0], s[1], s[2] / 2.0, s[3] / 6.0];
            let mut rhs = nalgebra::Vector4::zeros();
            for d in 0..4 {
                let known: f64 = (d..4)
                    .map(|i| falling(i, d) * head[i] * t.powi(i as i32 - d as i32))
                    .sum();
                rhs[d] = e[d] - known;
            }
            let tail = lu.solve(&rhs).unwrap_or_else(nalgebra::Vector4::zeros);
            [
                head[0], head[1], head[2], head[3], tail[0], tail[1], tail[2], tail[3],
            ]
        };
        let axis =
            |p: &FlatOutput, a: usize| [p.position[a], p.velocity[a], p.acceleration[a], p.jerk[a]];
        let per_axis: Vec<[f64; 8]> = (0..3)
            .map(|a| solve_axis(axis(start, a), axis(end, a)))
            .collect();
        let coefficients =
            std::array::from_fn(|i| Vector3::new(per_axis[0][i], per_axis[1][i], per_axis[2][i]));
        let yaw = solve_axis(
            [start.yaw, start.yaw_rate, start.yaw_acceleration, 0.0],
            [end.yaw, end.yaw_rate, end.yaw_acceleration, 0.0],
        );
        Self {
            coefficients,
            yaw,
            duration: t,
        }
    }
}

/// A minimum-snap path through waypoints, at rest at both ends: per axis, the piecewise
/// degree-7 polynomial that passes each waypoint at its time and minimises ∫ snap². Optimality
/// makes the pieces meet with continuous derivatives up to the sixth, which with the positions
/// and the rest conditions gives a square linear system: the closed form, one LU solve
/// (nalgebra) shared by the three axes and the yaw.
#[derive(Debug, Clone, PartialEq)]
pub struct MinSnapPath {
    /// Per segment: coefficients of x, y, z (local time from the segment's start) and yaw.
    coefficients: Vec<[Vector3<f64>; 8]>,
    yaw: Vec<[f64; 8]>,
    /// Start time of each segment, and the end time last.
    knots: Vec<f64>,
}

impl MinSnapPath {
    /// Through `waypoints` at `times` (s, increasing from the first), with `yaws` (rad) at the
    /// waypoints. `None` when fewer than two waypoints, lengths differ, or times do not
    /// increase.
    #[must_use]
    pub fn through(waypoints: &[Vector3<f64>], yaws: &[f64], times: &[f64]) -> Option<Self> {
        let m = waypoints.len().checked_sub(1)?;
        if m == 0 || yaws.len() != m + 1 || times.len() != m + 1 {
            return None;
        }
        if times
            .windows(2)
            .any(|w| w[1].partial_cmp(&w[0]) != Some(std::cmp::Ordering::Greater))
        {
            return None;
        }
        let durations: Vec<f64> = times.windows(2).map(|w| w[1] - w[0]).collect();
        let size = 8 * m;
        let mut a = nalgebra::DMatrix::<f64>::zeros(size, size);
        // Rows: (1) each segment's two end positions; (2) derivatives 1–3 zero at both ends;
        // (3) derivatives 1–6 continuous at each interior knot.
        let value = |i: usize, d: usize, t: f64| {
            falling(i, d) * if i >= d { t.powi((i - d) as i32) } else { 0.0 }
        };
        let mut row = 0;
        for (s, &t) in durations.iter().enumerate() {
            for i in 0..8 {
                a[(row, 8 * s + i)] = value(i, 0, 0.0);
                a[(row + 1, 8 * s + i)] = value(i, 0, t);
            }
            row += 2;
        }
        for d in 1..4 {
            for i in 0..8 {
                a[(row, i)] = value(i, d, 0.0);
                a[(row + 1, 8 * (m - 1) + i)] = value(i, d, durations[m - 1]);
            }
            row += 2;
        }
        for s in 0..m - 1 {
            for d in 1..7 {
                for i in 0..8 {
                    a[(row, 8 * s + i)] = value(i, d, durations[s]);
                    a[(row, 8 * (s + 1) + i)] = -value(i, d, 0.0);
                }
                row += 1;
            }
        }
        debug_assert_eq!(row, size);
        let lu = a.lu();
        let solve = |values: &dyn Fn(usize) -> f64| -> Option<nalgebra::DVector<f64>> {
            let mut b = nalgebra::DVector::zeros(size);
            for s in 0..m {
                b[2 * s] = values(s);
                b[2 * s + 1] = values(s + 1);
            }
            lu.solve(&b)
        };
        let axes: Vec<nalgebra::DVector<f64>> = (0..3)
            .map(|k| solve(&|w| waypoints[w][k]))
            .collect::<Option<_>>()?;
        let yaw_c = solve(&|w| yaws[w])?;
        Some(Self {
            coefficients: (0..m)
                .map(|s| {
                    std::array::from_fn(|i| {
                        Vector3::new(axes[0][8 * s + i], axes[1][8 * s + i], axes[2][8 * s + i])
                    })
                })
                .collect(),
            yaw: (0..m)
                .map(|s| std::array::from_fn(|i| yaw_c[8 * s + i]))
                .collect(),
            knots: times.to_vec(),
        })
    }
}

impl Reference for MinSnapPath {
    fn sample(&self, t: f64) -> FlatOutput {
        let t0 = self.knots[0];
        let t = (t + t0).clamp(t0, *self.knots.last().expect("two knots at least"));
        let s = self.knots[1..]
            .iter()
            .position(|&k| t <= k)
            .unwrap_or(self.coefficients.len() - 1);
        let tau = t - self.knots[s];
        degree7_output(&self.coefficients[s], &self.yaw[s], tau)
    }

    fn duration(&self) -> f64 {
        self.knots.last().expect("two knots at least") - self.knots[0]
    }
}

/// The flat output of the degree-7 polynomials with coefficients `c` (position) and `y`
/// (yaw), lowest degree first, `tau` s from their start: each derivative to the fourth.
fn degree7_output(c: &[Vector3<f64>; 8], y: &[f64; 8], tau: f64) -> FlatOutput {
    let derivative = |d: usize| -> Vector3<f64> {
        (d..8)
            .map(|i| c[i] * (falling(i, d) * tau.powi((i - d) as i32)))
            .sum()
    };
    let yaw = |d: usize| -> f64 {
        (d..8)
            .map(|i| y[i] * falling(i, d) * tau.powi((i - d) as i32))
            .sum()
    };
    FlatOutput {
        position: derivative(0),
        velocity: derivative(1),
        acceleration: derivative(2),
        jerk: derivative(3),
        snap: derivative(4),
        yaw: yaw(0),
        yaw_rate: yaw(1),
        yaw_acceleration: yaw(2),
    }
}

/// i (i − 1) … (i − d + 1): the factor of τ^(i−d) in the d-th derivative of τ^i.
fn falling(i: usize, d: usize) -> f64 {
    if d > i {
        return 0.0;
    }
    (0..d).map(|k| (i - k) as f64).product()
}

impl Reference for MinSnapSegment {
    fn sample(&self, t: f64) -> FlatOutput {
        let t = t.clamp(0.0, self.duration);
        degree7_output(&self.coefficients, &self.yaw, t)
    }

    fn duration(&self) -> f64 {
        self.duration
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

    fn waypoints() -> (Vec<Vector3<f64>>, Vec<f64>, Vec<f64>) {
        (
            vec![
                Vector3::new(0.0, 0.0, 0.0),
                Vector3::new(1.0, 0.5, 0.3),
                Vector3::new(1.5, -0.5, 0.4),
                Vector3::new(0.0, -1.0, 0.3),
            ],
            vec![0.0, 0.5, 1.0, 0.2],
            vec![0.0, 2.0, 3.5, 6.0],
        )
    }

    #[test]
    fn a_min_snap_path_passes_its_waypoints_smoothly_and_starts_and_ends_at_rest() {
        let (points, yaws, times) = waypoints();
        let path = MinSnapPath::through(&points, &yaws, &times).unwrap();
        for (p, (&t, &yaw)) in points.iter().zip(times.iter().zip(&yaws)) {
            let s = path.sample(t);
            assert!(
                (s.position - p).norm() < 1e-9 && (s.yaw - yaw).abs() < 1e-9,
                "at {t}"
            );
        }
        for end in [path.sample(0.0), path.sample(6.0)] {
            assert!(
                end.velocity.norm() < 1e-9
                    && end.acceleration.norm() < 1e-9
                    && end.jerk.norm() < 1e-9
            );
        }
        // Continuous to the snap across the interior knots.
        for &t in &times[1..3] {
            let (a, b) = (path.sample(t - 1e-9), path.sample(t + 1e-9));
            for (x, y) in [
                (a.velocity, b.velocity),
                (a.acceleration, b.acceleration),
                (a.jerk, b.jerk),
                (a.snap, b.snap),
            ] {
                assert!((x - y).norm() < 1e-5, "at {t}: {x} vs {y}");
            }
        }
        for t in [0.7, 2.9, 4.4] {
            check_derivatives(&path, t);
        }
    }

    #[test]
    fn the_path_has_less_snap_than_segments_that_stop_at_each_waypoint() {
        // Any other curve through the same waypoints costs at least as much ∫ snap²; segments
        // that come to rest at every waypoint are one such curve.
        let (points, yaws, times) = waypoints();
        let path = MinSnapPath::through(&points, &yaws, &times).unwrap();
        let cost = |r: &dyn Reference, from: f64, to: f64| {
            let n = 4000;
            let h = (to - from) / n as f64;
            (0..n)
                .map(|i| r.sample(from + (i as f64 + 0.5) * h).snap.norm_squared() * h)
                .sum::<f64>()
        };
        let stops: f64 = (0..3)
            .map(|s| {
                let seg = MinSnapSegment::new(
                    &FlatOutput::rest(points[s], 0.0),
                    &FlatOutput::rest(points[s + 1], 0.0),
                    times[s + 1] - times[s],
                );
                cost(&seg, 0.0, times[s + 1] - times[s])
            })
            .sum();
        let optimal = cost(&path, 0.0, 6.0);
        assert!(optimal < stops, "{optimal} vs {stops}");
    }

    #[test]
    fn bad_waypoints_are_refused() {
        let p = [Vector3::zeros(), Vector3::x()];
        assert!(MinSnapPath::through(&p[..1], &[0.0], &[0.0]).is_none());
        assert!(MinSnapPath::through(&p, &[0.0, 0.0], &[1.0, 1.0]).is_none());
        assert!(MinSnapPath::through(&p, &[0.0], &[0.0, 1.0]).is_none());
    }

    #[test]
    fn min_snap_segments_meet_both_ends_to_the_jerk() {
        let circle = Circle {
            radius: 0.6,
            period: 6.0,
            height: 0.3,
            periods: 2.0,
        };
        let start = FlatOutput::rest(Vector3::new(0.0, 0.0, 0.011), 0.0);
        let end = circle.sample(0.0);
        let seg = MinSnapSegment::new(&start, &end, 3.0);
        let (a, b) = (seg.sample(0.0), seg.sample(3.0));
        for (x, y) in [
            (a.position, start.position),
            (a.velocity, start.velocity),
            (a.acceleration, start.acceleration),
            (a.jerk, start.jerk),
            (b.position, end.position),
            (b.velocity, end.velocity),
            (b.acceleration, end.acceleration),
            (b.jerk, end.jerk),
        ] {
            assert!((x - y).norm() < 1e-10, "{x} vs {y}");
        }
        check_derivatives(&seg, 1.3);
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

//! The paper's error statistics (Tables II–V) over the trajectory phase of a flight log: the one
//! implementation, which Python's `cablelift.metrics.compute` calls on a saved log's arrays.

use std::f64::consts::PI;

use nalgebra::{UnitQuaternion, Vector3};

use super::FlightLog;
use crate::math::rpy_from_rotation;

/// Statistics of an absolute error over the window.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Stats {
    pub mean: f64,
    pub rmse: f64,
    pub std: f64,
    pub max: f64,
}

impl Stats {
    /// The statistics of no sample: every field NaN. A statistic over an empty window does not
    /// exist, and a zero would read as a perfect flight.
    pub const NONE: Self = Self {
        mean: f64::NAN,
        rmse: f64::NAN,
        std: f64::NAN,
        max: f64::NAN,
    };

    /// Of the absolute values of `errors` ([`Stats::NONE`] when there are none).
    #[must_use]
    pub fn of(errors: impl Iterator<Item = f64>) -> Self {
        let (mut n, mut sum, mut sq, mut max) = (0usize, 0.0, 0.0, 0.0f64);
        for e in errors {
            let e = e.abs();
            n += 1;
            sum += e;
            sq += e * e;
            max = max.max(e);
        }
        if n == 0 {
            return Self::NONE;
        }
        let mean = sum / n as f64;
        let ms = sq / n as f64;
        Self {
            mean,
            rmse: ms.sqrt(),
            std: (ms - mean * mean).max(0.0).sqrt(),
            max,
        }
    }
}

/// One robot's cable estimation, Table III: e_angle (33) and e_ξ̇ (34).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CableMetrics {
    pub angle: Stats,
    pub rate: Stats,
    /// Mean NEES of the cable EKF (4 degrees of freedom).
    pub nees: f64,
}

/// Every statistic of the paper's tables for one flight.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Metrics {
    /// (start, end) of the trajectory phase, s (NaN when it was never reached).
    pub window: (f64, f64),
    /// Table II: desired against true, x y z (m) roll pitch yaw (rad).
    pub tracking: [Stats; 6],
    /// Table IV: robot 1's estimate against the truth, x y z roll pitch yaw.
    pub pose_estimation: [Stats; 6],
    /// Table V: vx vy vz (m/s, I) wx wy wz (rad/s, L).
    pub velocity_estimation: [Stats; 6],
    /// Table III, one entry per robot.
    pub cable: Vec<CableMetrics>,
    /// Mean NEES of robot 1's payload ESKF (12 degrees of freedom) over the window (NaN over
    /// an empty one, as every statistic).
    pub payload_nees: f64,
    /// Rows in the window.
    pub samples: usize,
}

/// `a − b` wrapped to (−π, π].
fn angle_difference(a: f64, b: f64) -> f64 {
    (a - b + PI).rem_euclid(2.0 * PI) - PI
}

/// Roll, pitch, yaw of a unit quaternion ([`rpy_from_rotation`] of its rotation).
#[must_use]
pub fn rpy(q: &UnitQuaternion<f64>) -> Vector3<f64> {
    rpy_from_rotation(&q.to_rotation_matrix())
}

/// The mean of `values`, NaN when there are none.
fn mean(values: impl Iterator<Item = f64>) -> f64 {
    let (n, sum) = values.fold((0usize, 0.0), |(n, s), v| (n + 1, s + v));
    if n == 0 {
        f64::NAN
    } else {
        sum / n as f64
    }
}

/// (33)'s angles of a cable direction: φ_x = atan(−ξ₂/ξ₃), φ_y = −atan(−ξ₁/ξ₃).
#[must_use]
pub fn cable_angles(xi: &Vector3<f64>) -> (f64, f64) {
    ((-xi.y / xi.z).atan(), -(-xi.x / xi.z).atan())
}

impl FlightLog {
    /// The statistics of Tables II–V over the `Fly` phase.
    #[must_use]
    pub fn metrics(&self) -> Metrics {
        let fly = self.window();
        let window = (
            fly.first().map_or(f64::NAN, |&i| self.time[i]),
            fly.last().map_or(f64::NAN, |&i| self.time[i]),
        );
        let tracking = std::array::from_fn(|a| {
            Stats::of(fly.iter().map(|&i| {
                if a < 3 {
                    self.payload_position_des[i][a] - self.payload_position[i][a]
                } else {
                    angle_difference(
                        rpy(&self.payload_attitude[i])[a - 3],
                        rpy(&self.payload_attitude_des[i])[a - 3],
                    )
                }
            }))
        });
        let estimated: Vec<usize> = fly
            .iter()
            .copied()
            .filter(|&i| self.est_payload[i].is_some())
            .collect();
        let pose_estimation = std::array::from_fn(|a| {
            Stats::of(estimated.iter().map(|&i| {
                let e = self.est_payload[i].expect("filtered");
                if a < 3 {
                    e.position[a] - self.payload_position[i][a]
                } else {
                    angle_difference(
                        rpy(&e.attitude)[a - 3],
                        rpy(&self.payload_attitude[i])[a - 3],
                    )
                }
            }))
        });
        let velocity_estimation = std::array::from_fn(|a| {
            Stats::of(estimated.iter().map(|&i| {
                let e = self.est_payload[i].expect("filtered");
                if a < 3 {
                    e.velocity[a] - self.payload_velocity[i][a]
                } else {
                    e.angular_velocity[a - 3] - self.payload_angular_velocity[i][a - 3]
                }
            }))
        });
        let robots = self.cable_direction.first().map_or(0, Vec::len);
        let cable = (0..robots)
            .map(|k| {
                let angle = Stats::of(fly.iter().map(|&i| {
                    let (gx, gy) = cable_angles(&self.cable_direction[i][k]);
                    let (vx, vy) = cable_angles(&self.est_cable_direction[i][k]);
                    ((gx - vx).abs() + (gy - vy).abs()) / 2.0
                }));
                let rate = Stats::of(
                    fly.iter()
                        .map(|&i| (self.cable_rate[i][k] - self.est_cable_rate[i][k]).norm()),
                );
                let nees = mean(fly.iter().map(|&i| self.cable_nees[i][k]));
                CableMetrics { angle, rate, nees }
            })
            .collect();
        let payload_nees = mean(estimated.iter().filter_map(|&i| self.payload_nees[i]));
        Metrics {
            window,
            tracking,
            pose_estimation,
            velocity_estimation,
            cable,
            payload_nees,
            samples: fly.len(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stats_of_a_known_sample() {
        // |−3|, 4: mean 3.5, rms √12.5, std 0.5, max 4.
        let s = Stats::of([-3.0, 4.0].into_iter());
        assert!((s.mean - 3.5).abs() < 1e-15);
        assert!((s.rmse - 12.5f64.sqrt()).abs() < 1e-15);
        assert!((s.std - 0.5).abs() < 1e-12);
        assert_eq!(s.max, 4.0);
        let none = Stats::of(std::iter::empty());
        assert!(none.mean.is_nan() && none.rmse.is_nan() && none.std.is_nan() && none.max.is_nan());
    }

    #[test]
    fn angle_differences_wrap() {
        assert!((angle_difference(3.1, -3.1) - (6.2 - 2.0 * PI)).abs() < 1e-12);
        assert!((angle_difference(-3.1, 3.1) + (6.2 - 2.0 * PI)).abs() < 1e-12);
    }

    #[test]
    fn the_cable_angles_of_33() {
        // A cable hanging 0.1 rad towards −y: φ_x = atan(−ξ₂/ξ₃) = −0.1, φ_y = 0; towards +x:
        // φ_y = −atan(−ξ₁/ξ₃) = −0.1.
        let (s, c) = 0.1f64.sin_cos();
        let (x, y) = cable_angles(&Vector3::new(0.0, -s, -c));
        assert!((x + 0.1).abs() < 1e-12 && y.abs() < 1e-12);
        let (x, y) = cable_angles(&Vector3::new(s, 0.0, -c));
        assert!(x.abs() < 1e-12 && (y + 0.1).abs() < 1e-12);
    }
}

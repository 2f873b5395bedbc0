//! What each robot's own sensors report, made from the plant's true state: visual-inertial
//! odometry in the robot's own frame, the gyro, the rotor speeds its speed controllers measure,
//! and its downward tag camera in `pixels` mode.
//!
//! - **VIO** runs in frame I_k, parallel to I at the start, with its origin at the robot's start
//!   position. It integrates the robot's displacement rotated by a yaw error ψ_k that is a
//!   random walk in time, plus a position drift that is a random walk in the distance travelled
//!   (each axis gains variance `σ_d² ℓ / 3` per metre, so the drift's RMS length is the
//!   fraction σ_d of the distance at ℓ metres), plus white noise on the reported position and
//!   velocity.
//! - **Gyro**: the angular velocity plus white noise. **Rotor speeds**: each speed times `1 + ε`.
//! - **Camera**: the tag's centre (the attach point) projected through the robot's camera model
//!   plus pixel noise; the range to the tag from its apparent size, whose noise follows from the
//!   pixel noise on its diameter. No detection when the tag is behind the camera, outside the
//!   image or seen more obliquely than `max_view_angle`.
//!
//! Every robot's clock is offset from true time by a constant drawn within ±`clock_offset`;
//! readings carry the robot's own time stamps.
//!
//! `[imperfections]` adds what the robots' filters do not model: each VIO frame tilted off
//! gravity by a constant rotation (its positions, velocities and attitudes all in that frame),
//! white noise on the VIO attitude, a constant gyro bias, gyro vibration noise that grows with
//! the square of the rotors' mean speed, and a constant camera–IMU time offset on the
//! detections' stamps. Those come from a third stream, the constants first (per robot: tilt
//! x, y, gyro bias x, y, z, time offset) and then six draws per IMU reading whatever their 1σ,
//! so that none of them moves another sensor's noise, and turning one on moves no other. All noise comes from the run's seeded generator,
//! so a seed gives the same readings bit for bit: the tag camera's from a stream of its own,
//! everything else from another. A `pixels` and an `images` run of one seed (which draws no
//! pixel noise here), or runs with other pixel noise, therefore share the VIO, gyro and rotor
//! noise, and compare pair by pair.

use nalgebra::{Rotation3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_distr::StandardNormal;
use rand_xoshiro::Xoshiro256PlusPlus;

pub use crate::agent::{Detection, ImuReading};
use crate::dynamics::quadrotor::speed_for_thrust;
use crate::dynamics::TeamState;
use crate::estimation::project;
use crate::model::{Camera, Noise, Scenario};

/// Mixed into the seed for the sensors' imperfections ("sensimpf" in ASCII).
const IMPERFECTION_STREAM: u64 = 0x7365_6e73_696d_7066;

/// What `[imperfections]` does to one robot's sensors, drawn once per flight.
#[derive(Debug, Clone)]
struct Miscalibration {
    /// The VIO frame's tilt off gravity (applied after its yaw error).
    tilt: Rotation3<f64>,
    gyro_bias: Vector3<f64>,
    /// Added to every detection's stamp, s.
    camera_offset: f64,
    /// The mean rotor speed at which the vibration noise is its key's 1σ: hover with an
    /// equal share of the payload, rad/s.
    hover_speed: f64,
}

#[derive(Debug, Clone)]
struct Vio {
    /// True position at the last reading.
    last: Vector3<f64>,
    /// What the VIO has integrated (before white noise), in I_k.
    estimate: Vector3<f64>,
    yaw: f64,
    /// True velocity at the last reading (for the latency's acceleration).
    last_velocity: Vector3<f64>,
}

/// The sensors of every robot.
#[derive(Debug, Clone)]
pub struct Sensors {
    noise: Noise,
    cameras: Vec<Camera>,
    attach_points: Vec<Vector3<f64>>,
    tag_diameter: f64,
    imu_dt: f64,
    vio: Vec<Vio>,
    clock: Vec<f64>,
    rng: Xoshiro256PlusPlus,
    /// The tag camera's own stream (pixel and range noise), so that `pixels` and `images`
    /// runs of a seed, or runs with other pixel noise, share every other sensor's noise.
    camera_rng: Xoshiro256PlusPlus,
    miscalibration: Vec<Miscalibration>,
    /// Each VIO's extra drift velocity (m/s, in its frame), from a fault; zero otherwise.
    vio_fault_drift: Vec<Vector3<f64>>,
    /// 1σ of the VIO attitude's white noise and of the gyro's vibration at hover, rad, rad/s.
    vio_attitude: f64,
    vibration: f64,
    /// `[imperfections] vio_latency`, s.
    vio_latency: f64,
    imperfection_rng: Xoshiro256PlusPlus,
}

impl Sensors {
    /// The sensors of `scenario`'s robots, switched on in `state` (their VIO origins).
    #[must_use]
    pub fn new(scenario: &Scenario, state: &TeamState) -> Self {
        // The run's generator, two jumps (2¹²⁸ draws each) past the plant's wind stream.
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(scenario.seed);
        rng.jump();
        rng.jump();
        // A long jump (2¹⁹² draws) ahead: disjoint from every stream a few jumps apart.
        let mut camera_rng = rng.clone();
        camera_rng.long_jump();
        let offset = scenario.noise.clock_offset;
        let clock = state
            .robots
            .iter()
            .map(|_| offset * (2.0 * rng.random::<f64>() - 1.0))
            .collect();
        let i = &scenario.imperfections;
        let mut imperfection_rng =
            Xoshiro256PlusPlus::seed_from_u64(scenario.seed ^ IMPERFECTION_STREAM);
        let g = scenario.physics.gravity;
        let team = &scenario.team;
        let share = team.payload.mass / team.len() as f64;
        let miscalibration = team
            .robots
            .iter()
            .enumerate()
            .map(|(k, r)| {
                let d: [f64; 6] = std::array::from_fn(|_| imperfection_rng.sample(StandardNormal));
                Miscalibration {
                    tilt: Rotation3::new(Vector3::new(d[0], d[1], 0.0) * i.vio_tilt.of(k)),
                    gyro_bias: Vector3::new(d[2], d[3], d[4]) * i.gyro_bias.of(k),
                    camera_offset: d[5] * i.camera_time_offset.of(k),
                    hover_speed: speed_for_thrust(&r.rotor, (r.mass + share) * g),
                }
            })
            .collect();
        Self {
            noise: scenario.noise.clone(),
            cameras: scenario
                .team
                .robots
                .iter()
                .map(|r| r.camera.clone())
                .collect(),
            attach_points: scenario
                .team
                .robots
                .iter()
                .map(|r| r.attach_point)
                .collect(),
            tag_diameter: scenario.team.payload.tag_diameter,
            imu_dt: 1.0 / scenario.rates.imu,
            vio: state
                .robots
                .iter()
                .map(|r| Vio {
                    last: r.body.position,
                    estimate: Vector3::zeros(),
                    yaw: 0.0,
                    last_velocity: r.body.velocity,
                })
                .collect(),
            clock,
            rng,
            camera_rng,
            miscalibration,
            vio_fault_drift: vec![Vector3::zeros(); team.len()],
            vio_attitude: i.vio_attitude,
            vibration: i.vibration,
            vio_latency: i.vio_latency,
            imperfection_rng,
        }
    }

    /// The stamp of robot `k`'s detection of an exposure at true time `t`: its clock, plus
    /// its camera–IMU time offset, s.
    #[must_use]
    pub fn detection_stamp(&self, k: usize, t: f64) -> f64 {
        self.local_time(k, t) + self.miscalibration[k].camera_offset
    }

    /// Robot `k`'s clock at true time `t`, s.
    #[must_use]
    pub fn local_time(&self, k: usize, t: f64) -> f64 {
        t + self.clock[k]
    }

    fn normal(&mut self) -> f64 {
        self.rng.sample(StandardNormal)
    }

    fn normal3(&mut self, sigma: f64) -> Vector3<f64> {
        Vector3::new(self.normal(), self.normal(), self.normal()) * sigma
    }

    /// Robot `k`'s IMU-rate reading in `state`. Called once per IMU period: the VIO's drift
    /// and yaw error advance by one period.
    pub fn imu(&mut self, state: &TeamState, k: usize) -> ImuReading {
        let robot = &state.robots[k];
        let body = &robot.body;
        let n = self.noise.clone();
        let yaw_step = n.vio_yaw_drift * self.imu_dt.sqrt() * self.normal();
        let moved = body.position - self.vio[k].last;
        let drift_sigma =
            n.vio_drift_per_distance * (moved.norm() * n.vio_drift_scale / 3.0).sqrt();
        let drift = self.normal3(drift_sigma);
        let miscalibration = &self.miscalibration[k];
        let vio = &mut self.vio[k];
        vio.yaw += yaw_step;
        let frame = Rotation3::from_axis_angle(&Vector3::z_axis(), vio.yaw);
        // The tilt is off whenever its key is 0: the ideal frame is the yaw error alone.
        let frame = if miscalibration.tilt == Rotation3::identity() {
            frame
        } else {
            frame * miscalibration.tilt
        };
        vio.estimate += frame * moved + drift;
        let burst = self.vio_fault_drift[k];
        if burst != Vector3::zeros() {
            vio.estimate += burst * self.imu_dt;
        }
        vio.last = body.position;
        let mut estimate = vio.estimate;
        let mut true_velocity = body.velocity;
        let latency = self.vio_latency;
        if latency > 0.0 {
            // The position and velocity of `latency` ago, to first order (the attitude comes
            // fresh from the IMU's own filter).
            let acceleration = (body.velocity - vio.last_velocity) / self.imu_dt;
            estimate -= frame * body.velocity * latency;
            true_velocity -= acceleration * latency;
        }
        vio.last_velocity = body.velocity;
        let position = estimate + self.normal3(n.vio_position);
        let velocity = frame * true_velocity + self.normal3(n.vio_velocity);
        let gyro = body.angular_velocity + self.normal3(n.gyro);
        let mut rotor_speeds = robot.rotor_speeds;
        for w in &mut rotor_speeds {
            *w *= 1.0 + n.rotor_speed * self.normal();
        }
        let mut attitude = UnitQuaternion::from_rotation_matrix(&frame) * body.orientation;
        let extra: [f64; 6] = std::array::from_fn(|_| self.imperfection_rng.sample(StandardNormal));
        let miscalibration = &self.miscalibration[k];
        let gyro = if self.vibration > 0.0 || miscalibration.gyro_bias != Vector3::zeros() {
            let mean = robot.rotor_speeds.iter().sum::<f64>() / 4.0;
            // A team that needs no thrust to hover (no gravity) vibrates by the key's 1σ.
            let ratio = if miscalibration.hover_speed > 0.0 {
                mean / miscalibration.hover_speed
            } else {
                1.0
            };
            let sigma = self.vibration * ratio * ratio;
            gyro + miscalibration.gyro_bias + Vector3::new(extra[3], extra[4], extra[5]) * sigma
        } else {
            gyro
        };
        if self.vio_attitude > 0.0 {
            let error = Vector3::new(extra[0], extra[1], extra[2]) * self.vio_attitude;
            attitude *= UnitQuaternion::from_scaled_axis(error);
        }
        ImuReading {
            stamp: self.local_time(k, state.time),
            vio_position: position,
            vio_velocity: velocity,
            vio_attitude: attitude,
            gyro,
            rotor_speeds,
        }
    }

    /// A fault: robot `k`'s VIO position jumps by `offset` (m, in its frame).
    pub fn vio_jump(&mut self, k: usize, offset: &Vector3<f64>) {
        self.vio[k].estimate += offset;
    }

    /// A fault: robot `k`'s VIO restarts where the robot is: its position reads zero there,
    /// its heading error is gone.
    pub fn vio_reset(&mut self, k: usize) {
        let vio = &mut self.vio[k];
        vio.estimate = Vector3::zeros();
        vio.yaw = 0.0;
    }

    /// A fault: robot `k`'s VIO drifts at `velocity` (m/s, its frame) from now on, until set
    /// again (zero: no such drift).
    pub fn set_vio_drift(&mut self, k: usize, velocity: &Vector3<f64>) {
        self.vio_fault_drift[k] = *velocity;
    }

    /// Where robot `k`'s camera sees the world point `point` in `state`: its pixel (exact) and
    /// range, or `None` behind the camera or outside the image.
    #[must_use]
    pub fn sight(
        &self,
        state: &TeamState,
        k: usize,
        point: &Vector3<f64>,
    ) -> Option<([f64; 2], f64)> {
        let camera = &self.cameras[k];
        let body = &state.robots[k].body;
        let camera_position = body.position + body.orientation * camera.position_body_camera;
        let in_camera = camera.rotation_body_camera.inverse()
            * (body.orientation.inverse() * (point - camera_position));
        let pixel = project(camera, &in_camera)?;
        let inside = (0.0..f64::from(camera.width)).contains(&pixel[0])
            && (0.0..f64::from(camera.height)).contains(&pixel[1]);
        inside.then_some((pixel, in_camera.norm()))
    }

    /// Robot `k`'s camera: its image size (px).
    #[must_use]
    pub fn image_size(&self, k: usize) -> (f64, f64) {
        let camera = &self.cameras[k];
        (f64::from(camera.width), f64::from(camera.height))
    }

    /// Robot `k`'s camera image taken in `state`, reduced to its tag detection: `None` when
    /// the tag is behind the camera, outside the image or seen at a grazing angle.
    pub fn camera(&mut self, state: &TeamState, k: usize) -> Option<Detection> {
        let camera = &self.cameras[k];
        let body = &state.robots[k].body;
        let payload = &state.payload;
        let tag = payload.position + payload.orientation * self.attach_points[k];
        let camera_position = body.position + body.orientation * camera.position_body_camera;
        let to_camera = camera_position - tag;
        let normal = payload.orientation * Vector3::z();
        if normal.angle(&to_camera) > camera.max_view_angle {
            return None;
        }
        let in_camera =
            camera.rotation_body_camera.inverse() * (body.orientation.inverse() * -to_camera);
        let exact = project(camera, &in_camera)?;
        let range = in_camera.norm();
        // The diameter of the tag's image, whose two edges each carry the pixel noise.
        let diameter = camera.fx * self.tag_diameter / range;
        let range_sigma = range * std::f64::consts::SQRT_2 * self.noise.pixel / diameter;
        let sigma = self.noise.pixel;
        let mut camera_normal = || -> f64 { self.camera_rng.sample(StandardNormal) };
        let pixel = [
            exact[0] + sigma * camera_normal(),
            exact[1] + sigma * camera_normal(),
        ];
        let range = range + range_sigma * camera_normal();
        let camera = &self.cameras[k];
        let inside = (0.0..f64::from(camera.width)).contains(&pixel[0])
            && (0.0..f64::from(camera.height)).contains(&pixel[1]);
        inside.then_some(Detection {
            stamp: self.detection_stamp(k, state.time),
            pixel,
            range,
        })
    }
}

//! The robots' sensors: the camera model against the attach-point geometry, drop-outs, the
//! VIO drift's statistics against its specification, clocks, and one seed, one stream.

mod common;

use cablelift_core::estimation::attach_point_from_pixel;
use cablelift_core::sim::{AnalyticPlant, Sensors};
use nalgebra::{UnitQuaternion, Vector3};

fn hover() -> (
    cablelift_core::model::Scenario,
    cablelift_core::dynamics::TeamState,
) {
    let s = common::circle(&[]);
    let state = AnalyticPlant::hover_state(&s, 0.3);
    (s, state)
}

#[test]
fn a_noise_free_detection_gives_back_the_attach_point() {
    // Without pixel noise, (25)–(26) applied to the simulated pixel recovers the true attach
    // point in the body frame, for every robot of a tilted hover and both lenses.
    for lens in ["\"fisheye\"", "\"pinhole\""] {
        let s = common::circle(&[("noise.pixel", "0.0"), ("team.airframe.camera.lens", lens)]);
        let mut state = AnalyticPlant::hover_state(&s, 0.3);
        for (k, r) in state.robots.iter_mut().enumerate() {
            r.body.orientation = UnitQuaternion::from_euler_angles(0.05 * k as f64, -0.04, 0.2);
        }
        let mut sensors = Sensors::new(&s, &state);
        for k in 0..3 {
            let d = sensors
                .camera(&state, k)
                .expect("the tag is below the robot");
            let robot = &state.robots[k].body;
            let tag =
                state.payload.position + state.payload.orientation * s.team.robots[k].attach_point;
            let truth = robot.orientation.inverse() * (tag - robot.position);
            let camera = &s.team.robots[k].camera;
            let found = attach_point_from_pixel(camera, d.pixel, 0.5).unwrap();
            assert!(
                (found - truth).norm() < 1e-9,
                "{lens} robot {k}: {found} vs {truth}"
            );
            let camera_position = robot.position + robot.orientation * camera.position_body_camera;
            // Range noise follows the pixel noise: none here.
            assert!((d.range - (tag - camera_position).norm()).abs() < 1e-12);
        }
    }
}

#[test]
fn tags_out_of_view_or_seen_edge_on_are_not_detected() {
    let (s, mut state) = hover();
    // Robot 1 rolled by 1.2 rad: its camera looks sideways, the tag leaves the image (or is
    // seen at more than the 1.3 rad grazing limit).
    state.robots[0].body.orientation = UnitQuaternion::from_euler_angles(1.2, 0.0, 0.0);
    let mut sensors = Sensors::new(&s, &state);
    assert!(sensors.camera(&state, 0).is_none());
    assert!(sensors.camera(&state, 1).is_some());
    // The payload flipped on its back: every tag faces away.
    state.payload.orientation = UnitQuaternion::from_euler_angles(std::f64::consts::PI, 0.0, 0.0);
    assert!((0..3).all(|k| sensors.camera(&state, k).is_none()));
}

#[test]
fn the_vio_drift_grows_as_specified() {
    // Every robot moved 10 m along x in 2500 readings, 60 seeds × 3 robots: the drift's RMS
    // length after 10 m must be 0.3 % of it (vio_drift_scale = 10 m), within the sampling
    // error of 180 samples.
    let mut squares = Vec::new();
    for seed in 0..60 {
        let seed = seed.to_string();
        let s = common::circle(&[
            ("seed", &seed),
            ("noise.vio_position", "0.0"),
            ("noise.vio_yaw_drift", "0.0"),
        ]);
        let mut state = AnalyticPlant::hover_state(&s, 0.3);
        let mut sensors = Sensors::new(&s, &state);
        let start: Vec<Vector3<f64>> = state.robots.iter().map(|r| r.body.position).collect();
        let mut last = [Vector3::zeros(); 3];
        for i in 1..=2500 {
            for r in &mut state.robots {
                r.body.position.x += 10.0 / 2500.0;
            }
            state.time = i as f64 * 0.004;
            for (k, l) in last.iter_mut().enumerate() {
                *l = sensors.imu(&state, k).vio_position;
            }
        }
        for k in 0..3 {
            let travelled = state.robots[k].body.position - start[k];
            squares.push((last[k] - travelled).norm_squared());
        }
    }
    let rms = (squares.iter().sum::<f64>() / squares.len() as f64).sqrt();
    eprintln!("VIO drift after 10 m: RMS {rms:.4} m (specified 0.030 m)");
    // The mean of 180 squared norms of 3-dof Gaussians has a relative 1σ of √(2/540) ≈ 6 %.
    assert!((rms - 0.03).abs() < 0.03 * 0.1, "{rms}");
}

#[test]
fn clocks_are_offset_within_the_bound_and_seeds_repeat() {
    let (s, state) = hover();
    let a = Sensors::new(&s, &state);
    for k in 0..3 {
        let offset = a.local_time(k, 1.0) - 1.0;
        assert!(offset.abs() <= s.noise.clock_offset && offset != 0.0);
    }
    let mut x = Sensors::new(&s, &state);
    let mut y = Sensors::new(&s, &state);
    for k in 0..3 {
        assert_eq!(x.imu(&state, k), y.imu(&state, k));
        assert_eq!(x.camera(&state, k), y.camera(&state, k));
    }
    let other = common::circle(&[("seed", "5")]);
    let mut z = Sensors::new(&other, &state);
    assert_ne!(x.imu(&state, 0), z.imu(&state, 0));
}

#[test]
fn the_camera_draws_from_a_stream_of_its_own() {
    // Two runs of one seed, one with ten times the pixel noise and one whose camera is never
    // read (as in `images` mode): every IMU and VIO reading is the same in all three.
    let (s, state) = hover();
    let noisy = common::circle(&[("noise.pixel", "5.0")]);
    let mut a = Sensors::new(&s, &state);
    let mut b = Sensors::new(&noisy, &state);
    let mut c = Sensors::new(&s, &state);
    let mut moved = 0.0f64;
    for step in 0..200 {
        for k in 0..3 {
            let (ra, rb, rc) = (a.imu(&state, k), b.imu(&state, k), c.imu(&state, k));
            assert_eq!(ra, rb, "step {step}, robot {k}");
            assert_eq!(ra, rc, "step {step}, robot {k}");
            if step % 10 == 0 {
                let (da, db) = (a.camera(&state, k), b.camera(&state, k));
                let (da, db) = (da.expect("in view"), db.expect("in view"));
                moved = moved.max((da.pixel[0] - db.pixel[0]).abs());
            }
        }
    }
    // The pixels themselves differ, by the noise.
    assert!(moved > 1.0, "{moved}");
}

//! On-board estimation: the cable EKF's predict and update, the payload ESKF's predict and
//! updates, the payload pose for 3 and 24 attach points, and one whole agent step (IMU
//! reading, estimation and every controller) of a robot in flight. Budget for the whole step:
//! 10 µs, 0.25 % of the 4 ms period at 250 Hz.

use std::hint::black_box;

use cablelift_core::estimation::{
    payload_pose, pose_covariance, AttachMeasurement, CableEkf, CableInput, PayloadEskf,
    PayloadState, PoseMethod,
};
use cablelift_core::model::{load_scenario, CableFilter, PayloadFilter};

use cablelift_core::world::AgentReplay;
use criterion::{criterion_group, criterion_main, BatchSize, Criterion, Throughput};
use nalgebra::{Matrix3, Matrix6, Rotation3, UnitQuaternion, Vector3};

fn input(t: f64) -> CableInput {
    CableInput {
        thrust: Vector3::new(0.3 * t.sin(), 0.2, 3.27),
        acceleration: Vector3::new(0.0, 0.0, 9.81),
        attitude: Rotation3::from_euler_angles(0.05, -0.02, 0.3),
        angular_velocity: Vector3::new(0.02, 0.01, 0.0),
    }
}

fn cable(c: &mut Criterion) {
    let mut group = c.benchmark_group("cable_ekf");
    let dt = 0.004;
    let mut ekf = CableEkf::new(0.25, 0.5, &CableFilter::default(), dt).unwrap();
    let mut t = 0.0;
    let mut past = ekf.clone();
    for i in 0..100 {
        t += dt;
        ekf.predict(t, &input(t)).unwrap();
        if i == 91 {
            past = ekf.clone();
        }
    }
    let base = ekf.clone();
    group.bench_function("predict/budget_1us", |b| {
        b.iter(|| {
            t += dt;
            ekf.predict(black_box(t), &input(t)).unwrap();
        })
    });
    // A detection of position and rate (the 6-dim (30)) 1 mm off the estimate, on time and
    // 32 ms late (8 process steps repeated after it).
    let detection = |f: &CableEkf| {
        let stamp = f.time();
        AttachMeasurement {
            stamp,
            position: input(stamp).attitude.inverse() * f.direction() * 0.5
                + Vector3::new(1e-3, -1e-3, 0.0),
            position_covariance: Matrix3::identity() * 1e-6,
            rate: Some((
                input(stamp).attitude.inverse() * f.direction_rate() * 0.5,
                Matrix3::identity() * 1e-3,
                Matrix3::identity() * 2e-5,
            )),
        }
    };
    let on_time = detection(&base);
    let late = detection(&past);
    assert!(base.clone().update(&on_time).unwrap().applied());
    assert!(base.clone().update(&late).unwrap().applied());
    group.bench_function("update/budget_1us", |b| {
        b.iter_batched_ref(
            || base.clone(),
            |f| black_box(f.update(&on_time)),
            criterion::BatchSize::SmallInput,
        )
    });
    group.bench_function("update_32ms_late", |b| {
        b.iter_batched_ref(
            || base.clone(),
            |f| black_box(f.update(&late)),
            criterion::BatchSize::SmallInput,
        )
    });
    group.finish();
}

fn payload(c: &mut Criterion) {
    let mut group = c.benchmark_group("payload_eskf");
    let state = PayloadState {
        position: Vector3::new(0.0, 0.0, 0.3),
        attitude: UnitQuaternion::from_euler_angles(0.01, 0.02, 0.3),
        velocity: Vector3::new(0.5, 0.1, 0.0),
        angular_velocity: Vector3::new(0.0, 0.0, 0.1),
    };
    let mut eskf = PayloadEskf::new(
        0.0,
        &state,
        [0.005, 0.01, 0.01, 0.02],
        &PayloadFilter::default(),
    )
    .unwrap();
    let growth = Matrix6::identity() * 1e-6;
    let accel = (Vector3::new(-0.6, 0.0, 0.0), Vector3::zeros());
    let mut t = 0.0;
    group.bench_function("predict/budget_1us", |b| {
        b.iter(|| {
            t += 0.004;
            eskf.predict(black_box(t), &accel, &growth).unwrap();
        })
    });
    let cov = Matrix6::identity() * 1e-5;
    let base = eskf.clone();
    let z = *base.state();
    let offset = Vector3::new(1e-3, -2e-3, 1e-3);
    assert!(base
        .clone()
        .update(&(z.position + offset), &z.attitude, &cov)
        .unwrap()
        .applied());
    assert!(base
        .clone()
        .update_velocity(&(z.velocity + offset), &z.angular_velocity, &cov)
        .unwrap()
        .applied());
    group.bench_function("update_pose/budget_2us", |b| {
        b.iter_batched_ref(
            || base.clone(),
            |f| black_box(f.update(&(z.position + offset), &z.attitude, &cov)),
            criterion::BatchSize::SmallInput,
        )
    });
    group.bench_function("update_velocity/budget_2us", |b| {
        b.iter_batched_ref(
            || base.clone(),
            |f| black_box(f.update_velocity(&(z.velocity + offset), &z.angular_velocity, &cov)),
            criterion::BatchSize::SmallInput,
        )
    });
    group.finish();
}

fn pose(c: &mut Criterion) {
    let mut group = c.benchmark_group("payload_pose");
    let r = Rotation3::from_euler_angles(0.05, -0.03, 0.4);
    let x = Vector3::new(0.3, -0.2, 0.3);
    for m in [3usize, 24] {
        let rho: Vec<Vector3<f64>> = (0..m)
            .map(|k| {
                // Clockwise from above, point 1 and 3 as (19) wants for m = 3.
                let a = std::f64::consts::FRAC_PI_2 + 0.5
                    - 2.0 * std::f64::consts::PI * k as f64 / m as f64;
                Vector3::new(0.3 * a.cos(), 0.3 * a.sin(), 0.011)
            })
            .collect();
        let points: Vec<Vector3<f64>> = rho.iter().map(|p| x + r * p).collect();
        let covs = vec![Matrix3::identity() * 1e-6; m];
        for method in [PoseMethod::Svd, PoseMethod::Kabsch] {
            group.bench_function(format!("{method:?}/m{m}").to_lowercase(), |b| {
                b.iter(|| black_box(payload_pose(black_box(&points), &rho, method)))
            });
        }
        group.bench_function(format!("covariance/m{m}"), |b| {
            b.iter(|| black_box(pose_covariance(black_box(&rho), &r, &covs)))
        });
    }
    group.finish();
}

fn agent(c: &mut Criterion) {
    // Robot 1 of the default circle, 3 s into the trajectory, on its own estimates
    // (`AgentReplay`): its IMU reading (cable EKF predict), the other robots' messages, every
    // tenth step a detection exposed 32 ms before, then the control step (payload ESKF
    // predict, pose and velocity updates, payload and robot controllers, mixer).
    // A replay stands for a flight for a window of steps only (its world stands still), so
    // each timed iteration is one window of 250 steps (a second at 250 Hz) from a fresh copy:
    // the budget of 10 µs a step is 2.5 ms a window.
    let s = load_scenario("circle").unwrap();
    let replay = AgentReplay::in_flight(&s, 12.0).unwrap();
    let mut check = replay.clone();
    for _ in 0..AgentReplay::WINDOW {
        check.step().unwrap();
    }
    assert!(check.healthy(&replay), "the window stands for a flight");
    let mut group = c.benchmark_group("agent_step");
    group.throughput(Throughput::Elements(AgentReplay::WINDOW as u64));
    group.bench_function("window_of_250/budget_2500us", |b| {
        b.iter_batched_ref(
            || replay.clone(),
            |r| {
                for _ in 0..AgentReplay::WINDOW {
                    black_box(r.step().unwrap());
                }
            },
            BatchSize::PerIteration,
        )
    });
    group.finish();
}

criterion_group!(benches, cable, payload, pose, agent);
criterion_main!(benches);

//! Controllers: payload controller with allocation (3 and 24 cables), the cable and attitude
//! controllers of one robot, and the rotor mixer. Budgets: a share of the 4 ms period at 250 Hz
//! small enough that estimation and control together stay under 10 µs.

use std::hint::black_box;

use cablelift_core::control::mixer::Mixer;
use cablelift_core::control::robot::{
    attach_acceleration, attitude_for_thrust, attitude_moment, cable_thrust, CableState,
    CableTarget,
};
use cablelift_core::control::{Allocation, PayloadController, PayloadPose, PayloadTarget};
use cablelift_core::model::load_scenario;
use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::{Rotation3, Vector3};

fn payload(c: &mut Criterion) {
    let s = load_scenario("circle").unwrap();
    let mut group = c.benchmark_group("payload_controller_and_allocation");
    for n in [3usize, 24] {
        let rho: Vec<Vector3<f64>> = (0..n)
            .map(|k| {
                let a = 2.0 * std::f64::consts::PI * k as f64 / n as f64;
                Vector3::new(0.3 * a.cos(), 0.3 * a.sin(), 0.011)
            })
            .collect();
        let allocation = Allocation::new(&rho).unwrap();
        let mut controller =
            PayloadController::new(&s.gains.payload, 0.25, s.team.payload.inertia, 9.81);
        let pose = PayloadPose {
            position: Vector3::new(0.01, -0.02, 0.29),
            velocity: Vector3::new(0.1, 0.5, 0.0),
            attitude: Rotation3::from_euler_angles(0.01, -0.02, 0.03),
            angular_velocity: Vector3::new(0.01, 0.02, -0.01),
        };
        let target = PayloadTarget {
            position: Vector3::new(0.0, 0.0, 0.3),
            velocity: Vector3::new(0.0, 0.6, 0.0),
            acceleration: Vector3::new(-0.6, 0.0, 0.0),
            attitude: Rotation3::identity(),
            angular_velocity: Vector3::zeros(),
            angular_acceleration: Vector3::zeros(),
        };
        let mut mu = vec![Vector3::zeros(); n];
        let name = if n == 3 {
            "n3/budget_1us".to_owned()
        } else {
            "n24/budget_2us".to_owned()
        };
        group.bench_function(name, |b| {
            b.iter(|| {
                let cmd = controller.update(black_box(&pose), black_box(&target), 0.004);
                allocation.distribute(&rho, &pose.attitude, &cmd.force, &cmd.moment, &mut mu);
                black_box(&mu);
            });
        });
    }
    group.finish();
}

fn robot(c: &mut Criterion) {
    let s = load_scenario("circle").unwrap();
    let spec = &s.team.robots[0];
    let mixer = Mixer::new(spec);
    let mu = Vector3::new(0.1, -0.05, 0.8);
    let cable = CableState {
        direction: Vector3::new(-0.1, 0.05, -1.0).normalize(),
        angular_velocity: Vector3::new(0.02, 0.1, 0.0),
    };
    let attitude = Rotation3::from_euler_angles(0.05, -0.03, 0.1);
    let rate = Vector3::new(0.1, -0.2, 0.05);
    c.bench_function("robot_controller/cable_attitude/budget_1us", |b| {
        b.iter(|| {
            let target = CableTarget::new(
                black_box(mu),
                Vector3::new(0.01, 0.02, 0.0),
                Vector3::new(0.0, 0.01, 0.0),
            )
            .unwrap();
            let a_kc = attach_acceleration(
                &Vector3::new(-0.6, 0.0, 9.81),
                &Rotation3::identity(),
                &Vector3::zeros(),
                &Vector3::zeros(),
                &spec.attach_point,
            );
            let u = cable_thrust(
                &s.gains.cable,
                spec.mass,
                spec.cable_length,
                &cable,
                &target,
                &a_kc,
            );
            let desired = attitude_for_thrust(&u, 0.0);
            let moment = attitude_moment(
                &s.gains.robot,
                &spec.inertia,
                &attitude,
                &rate,
                &desired,
                &Vector3::zeros(),
                &Vector3::zeros(),
            );
            black_box((u, moment))
        });
    });
    c.bench_function("rotor_allocation/budget_200ns", |b| {
        b.iter(|| black_box(mixer.speeds(black_box(3.2), &Vector3::new(0.01, -0.02, 0.001))));
    });
}

criterion_group!(benches, payload, robot);
criterion_main!(benches);

//! The two formulations of the taut dynamics agree: the paper's reduced model (2)–(5) and the
//! maximal-coordinate model with cables as unilateral constraints.

// Robots are indexed by k as in the paper.
#![allow(clippy::needless_range_loop)]

mod common;

use approx::relative_eq;
use cablelift_core::dynamics::maximal::taut_accelerations_maximal;
use cablelift_core::dynamics::taut::{cable_tensions, taut_accelerations, TautAccelerations};
use cablelift_core::dynamics::{BodyState, RobotState};
use cablelift_core::model::Scenario;
use nalgebra::{Matrix3, Quaternion, Rotation3, UnitQuaternion, Vector3};
use proptest::prelude::*;

/// Relative agreement demanded of the two formulations: both solve their linear systems
/// exactly (Cholesky of well-conditioned 6×6 and 3×3 systems), so they differ by rounding only.
const AGREEMENT: f64 = 1e-9;

/// Relative agreement; the floor 1e-6 of the scale only matters for quantities that vanish.
fn close(a: &Vector3<f64>, b: &Vector3<f64>, scale: f64) -> bool {
    (a - b).norm() <= AGREEMENT * scale.max(1e-6)
}

/// The maximal-coordinate state of a taut configuration, and the robots' accelerations turned
/// back into ω̇_k = ξ_k × ξ̈_k.
fn maximal_omega_dot(
    s: &Scenario,
    r_l: &Rotation3<f64>,
    omega_l: &Vector3<f64>,
    xi: &[Vector3<f64>],
    omega: &[Vector3<f64>],
    thrust: &[Vector3<f64>],
) -> (TautAccelerations, Vec<Vector3<f64>>, Vec<f64>) {
    let payload = BodyState {
        position: Vector3::new(0.3, -0.2, 1.1),
        velocity: Vector3::new(0.4, 0.1, -0.2),
        orientation: UnitQuaternion::from_rotation_matrix(r_l),
        angular_velocity: *omega_l,
    };
    let robots: Vec<RobotState> = s
        .team
        .robots
        .iter()
        .enumerate()
        .map(|(k, robot)| {
            let rho = &robot.attach_point;
            let attach = payload.position + r_l * rho;
            let attach_velocity = payload.velocity + r_l * omega_l.cross(rho);
            let xi_dot = omega[k].cross(&xi[k]);
            RobotState {
                body: BodyState {
                    position: attach - xi[k] * robot.cable_length,
                    velocity: attach_velocity - xi_dot * robot.cable_length,
                    orientation: UnitQuaternion::identity(),
                    angular_velocity: Vector3::zeros(),
                },
                rotor_speeds: [0.0; 4],
            }
        })
        .collect();
    let acc =
        taut_accelerations_maximal(&s.team, s.physics.gravity, &payload, &robots, thrust).unwrap();
    let omega_dot = s
        .team
        .robots
        .iter()
        .enumerate()
        .map(|(k, robot)| {
            let rho = &robot.attach_point;
            let attach_acc = acc.payload_acceleration
                + r_l
                    * (acc.payload_angular_acceleration.cross(rho)
                        + omega_l.cross(&omega_l.cross(rho)));
            let xi_ddot = (attach_acc - acc.robot_accelerations[k]) / robot.cable_length;
            xi[k].cross(&xi_ddot)
        })
        .collect();
    (
        TautAccelerations {
            payload_acceleration: acc.payload_acceleration,
            payload_angular_acceleration: acc.payload_angular_acceleration,
        },
        omega_dot,
        acc.tensions,
    )
}

fn unit_down() -> impl Strategy<Value = Vector3<f64>> {
    (-0.6f64..0.6, -0.6f64..0.6).prop_map(|(x, y)| Vector3::new(x, y, -1.0).normalize())
}

fn rotation() -> impl Strategy<Value = Rotation3<f64>> {
    prop::array::uniform4(-1.0f64..1.0)
        .prop_filter("norm", |q| q.iter().map(|v| v * v).sum::<f64>() > 0.05)
        .prop_map(|q| {
            UnitQuaternion::from_quaternion(Quaternion::new(q[0], q[1], q[2], q[3]))
                .to_rotation_matrix()
        })
}

fn vec3(r: f64) -> impl Strategy<Value = Vector3<f64>> {
    prop::array::uniform3(-r..r).prop_map(Vector3::from)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn both_formulations_give_the_same_accelerations(
        r_l in rotation(),
        omega_l in vec3(1.5),
        xi in prop::collection::vec(unit_down(), 3),
        omega_raw in prop::collection::vec(vec3(1.0), 3),
        thrust_xy in prop::collection::vec(vec3(0.8), 3),
        thrust_z in prop::collection::vec(2.0f64..4.0, 3),
    ) {
        let s = common::circle(&[]);
        // ω_k ⊥ ξ_k.
        let omega: Vec<_> = (0..3).map(|k| omega_raw[k] - xi[k] * xi[k].dot(&omega_raw[k])).collect();
        let thrust: Vec<_> = (0..3)
            .map(|k| Vector3::new(thrust_xy[k].x, thrust_xy[k].y, thrust_z[k]))
            .collect();
        let mut omega_dot = vec![Vector3::zeros(); 3];
        let reduced = taut_accelerations(&s.team, s.physics.gravity, &r_l, &omega_l, &xi, &omega,
                                         &thrust, &mut omega_dot).unwrap();
        let mut tension = vec![0.0; 3];
        cable_tensions(&s.team, s.physics.gravity, &r_l, &omega_l, &xi, &omega, &thrust,
                       &reduced, &mut tension);
        // The reduced model holds only while every cable pulls.
        prop_assume!(tension.iter().all(|&t| t > 0.05));
        let (full, full_omega_dot, full_tension) =
            maximal_omega_dot(&s, &r_l, &omega_l, &xi, &omega, &thrust);
        let scale = reduced.payload_acceleration.norm();
        prop_assert!(close(&reduced.payload_acceleration, &full.payload_acceleration, scale),
            "{} vs {}", reduced.payload_acceleration, full.payload_acceleration);
        let scale = reduced.payload_angular_acceleration.norm();
        prop_assert!(close(&reduced.payload_angular_acceleration,
                           &full.payload_angular_acceleration, scale),
            "{} vs {}", reduced.payload_angular_acceleration, full.payload_angular_acceleration);
        for k in 0..3 {
            prop_assert!(close(&omega_dot[k], &full_omega_dot[k], omega_dot[k].norm()),
                "ω̇_{}: {} vs {}", k, omega_dot[k], full_omega_dot[k]);
            prop_assert!(relative_eq!(tension[k], full_tension[k], max_relative = AGREEMENT));
        }
    }
}

#[derive(serde::Deserialize)]
struct Vectors {
    cases: Vec<Case>,
}

#[derive(serde::Deserialize)]
#[allow(non_snake_case)]
struct Case {
    R_L: [[f64; 3]; 3],
    Omega_L: [f64; 3],
    xi: Vec<[f64; 3]>,
    omega: Vec<[f64; 3]>,
    thrusts: Vec<[f64; 3]>,
    x_L_ddot: [f64; 3],
    Omega_L_dot: [f64; 3],
    omega_dot: Vec<[f64; 3]>,
}

#[test]
fn both_formulations_reproduce_the_reference_vectors() {
    let text = include_str!("data/taut_dynamics.json");
    let vectors: Vectors = serde_json::from_str(text).unwrap();
    let s = common::circle(&[]);
    assert_eq!(vectors.cases.len(), 20);
    let mut taut_cases = 0;
    for case in &vectors.cases {
        let r_l = Rotation3::from_matrix_unchecked(Matrix3::from_fn(|i, j| case.R_L[i][j]));
        let omega_l = Vector3::from(case.Omega_L);
        let xi: Vec<_> = case.xi.iter().map(|v| Vector3::from(*v)).collect();
        let omega: Vec<_> = case.omega.iter().map(|v| Vector3::from(*v)).collect();
        let thrust: Vec<_> = case.thrusts.iter().map(|v| Vector3::from(*v)).collect();
        let mut omega_dot = vec![Vector3::zeros(); 3];
        let reduced = taut_accelerations(
            &s.team,
            9.81,
            &r_l,
            &omega_l,
            &xi,
            &omega,
            &thrust,
            &mut omega_dot,
        )
        .unwrap();
        let expected_acc = Vector3::from(case.x_L_ddot);
        let expected_alpha = Vector3::from(case.Omega_L_dot);
        assert!(close(
            &reduced.payload_acceleration,
            &expected_acc,
            expected_acc.norm()
        ));
        assert!(close(
            &reduced.payload_angular_acceleration,
            &expected_alpha,
            expected_alpha.norm()
        ));
        for k in 0..3 {
            let e = Vector3::from(case.omega_dot[k]);
            assert!(
                close(&omega_dot[k], &e, e.norm()),
                "{} vs {e}",
                omega_dot[k]
            );
        }
        let mut tension = vec![0.0; 3];
        cable_tensions(
            &s.team,
            9.81,
            &r_l,
            &omega_l,
            &xi,
            &omega,
            &thrust,
            &reduced,
            &mut tension,
        );
        let (full, full_omega_dot, _) = maximal_omega_dot(&s, &r_l, &omega_l, &xi, &omega, &thrust);
        if tension.iter().all(|&t| t > 0.0) {
            taut_cases += 1;
            assert!(close(
                &full.payload_acceleration,
                &expected_acc,
                expected_acc.norm()
            ));
            for k in 0..3 {
                let e = Vector3::from(case.omega_dot[k]);
                assert!(close(&full_omega_dot[k], &e, e.norm()));
            }
        }
    }
    // Where the reference state would slacken a cable, the maximal model rightly differs.
    assert!(
        taut_cases >= 10,
        "only {taut_cases} of 20 reference cases are taut"
    );
}

//! The allocation (9)–(10) against the reference vectors.

use cablelift_core::control::distribute_wrench;
use nalgebra::{Matrix3, Rotation3, Vector3};

#[derive(serde::Deserialize)]
struct Vectors {
    cases: Vec<Case>,
}

#[derive(serde::Deserialize)]
#[allow(non_snake_case)]
struct Case {
    rho: Vec<[f64; 3]>,
    R_L: [[f64; 3]; 3],
    F: [f64; 3],
    M: [f64; 3],
    mu_des: Vec<[f64; 3]>,
}

#[test]
fn minimum_norm_allocation_reproduces_the_reference_vectors() {
    let vectors: Vectors =
        serde_json::from_str(include_str!("data/distribute_wrench.json")).unwrap();
    assert_eq!(vectors.cases.len(), 20);
    for case in &vectors.cases {
        let rho: Vec<_> = case.rho.iter().map(|r| Vector3::from(*r)).collect();
        let r_l = Rotation3::from_matrix_unchecked(Matrix3::from_fn(|i, j| case.R_L[i][j]));
        let mu =
            distribute_wrench(&rho, &r_l, &Vector3::from(case.F), &Vector3::from(case.M)).unwrap();
        let scale = case
            .mu_des
            .iter()
            .map(|m| Vector3::from(*m).norm())
            .fold(0.0, f64::max);
        for (m, e) in mu.iter().zip(&case.mu_des) {
            // Both are one well-conditioned 6×6 solve: agreement to rounding of the largest force.
            assert!(
                (m - Vector3::from(*e)).norm() < 1e-9 * scale,
                "{m} vs {e:?}"
            );
        }
    }
}

//! The pose (18)–(20) and the attach point (25)–(26) against the reference vectors.

use cablelift_core::estimation::{attach_point_from_pixel, payload_pose, PoseMethod};
use cablelift_core::model::ScenarioDocument;
use nalgebra::{Matrix3, Vector3};

#[derive(serde::Deserialize)]
struct Vectors<T> {
    cases: Vec<T>,
}

#[derive(serde::Deserialize)]
#[allow(non_snake_case)]
struct PoseCase {
    points: Vec<[f64; 3]>,
    rho: Vec<[f64; 3]>,
    x_L: [f64; 3],
    R_L: [[f64; 3]; 3],
}

#[derive(serde::Deserialize)]
#[allow(non_snake_case)]
struct PixelCase {
    pixel: [f64; 2],
    p_B: [f64; 3],
}

#[test]
fn both_pose_methods_reproduce_the_reference_vectors() {
    let vectors: Vectors<PoseCase> =
        serde_json::from_str(include_str!("data/payload_pose.json")).unwrap();
    assert_eq!(vectors.cases.len(), 20);
    for case in &vectors.cases {
        let points: Vec<_> = case.points.iter().map(|p| Vector3::from(*p)).collect();
        let rho: Vec<_> = case.rho.iter().map(|p| Vector3::from(*p)).collect();
        let r_expected = Matrix3::from_fn(|i, j| case.R_L[i][j]);
        for method in [PoseMethod::Svd, PoseMethod::Kabsch] {
            let (x, r) = payload_pose(&points, &rho, method).unwrap();
            // Exact points: both solve exactly, to rounding.
            assert!((x - Vector3::from(case.x_L)).norm() < 1e-9, "{method:?}");
            assert!((r.matrix() - r_expected).norm() < 1e-9, "{method:?}");
        }
    }
}

#[test]
fn attach_points_from_pixels_reproduce_the_reference_vectors() {
    let vectors: Vectors<PixelCase> =
        serde_json::from_str(include_str!("data/attach_point_from_pixel.json")).unwrap();
    // The vectors' camera: the default intrinsics and pose with a pinhole lens.
    let s = ScenarioDocument::builtin("circle")
        .unwrap()
        .with_override_str("team.airframe.camera.lens", "pinhole")
        .unwrap()
        .scenario()
        .unwrap();
    let camera = &s.team.robots[0].camera;
    assert_eq!(vectors.cases.len(), 20);
    for case in &vectors.cases {
        let p = attach_point_from_pixel(camera, case.pixel, 0.5).expect("a valid detection");
        assert!(
            (p - Vector3::from(case.p_B)).norm() < 1e-9,
            "{p} vs {:?}",
            case.p_B
        );
        assert!((p.norm() - 0.5).abs() < 1e-12, "on the cable's sphere");
    }
}

//! The paper's team as plain values, for the unit tests of this crate (the same numbers as the
//! `circle` scenario of `cablelift-core`).

use nalgebra::{Matrix3, Rotation3, Vector3};

use crate::config::{Camera, Lens, PayloadGains};

/// The payload controller's gains (6)–(7) of the group's simulator.
pub(crate) fn payload_gains() -> PayloadGains {
    PayloadGains {
        kp: [3.08, 3.08, 6.25],
        kd: [2.15, 2.15, 3.42],
        ki: [0.5, 0.5, 1.0],
        integral_limit: 0.1,
        kr: [0.55, 0.50, 0.16],
        komega: [0.162, 0.162, 0.068],
    }
}

/// The paper's 250 g triangular payload's mass (kg) and inertia (kg m²).
pub(crate) fn payload_mass_inertia() -> (f64, Matrix3<f64>) {
    (
        0.25,
        Matrix3::from_diagonal(&Vector3::new(0.00625, 0.00625, 0.01246)),
    )
}

/// The board's downward 640 × 480 tag camera, with this lens and distortion.
pub(crate) fn camera(lens: Lens, distortion: [f64; 4]) -> Camera {
    Camera {
        lens,
        width: 640,
        height: 480,
        fx: 275.078,
        fy: 274.931,
        cx: 319.625,
        cy: 243.144,
        distortion,
        rotation_body_camera: Rotation3::from_matrix_unchecked(Matrix3::new(
            0.0, -1.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, -1.0,
        )),
        position_body_camera: Vector3::new(0.05531, 0.0, 0.00845),
        frame_rate: 25.0,
        latency: 0.03,
        max_view_angle: 1.3,
        exposure: 0.004,
        defocus: 0.5,
    }
}

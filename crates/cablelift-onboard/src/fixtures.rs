//! The paper's team as plain values, for the unit tests of this crate (the numbers of the
//! `circle` scenario of `cablelift-core`, without air drag).

use nalgebra::{Matrix3, Rotation3, Vector3};

use crate::config::{
    AllocationOptions, CableGains, Camera, Drag, Gains, Lens, PayloadGains, Robot, RobotGains,
    Rotor,
};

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

/// The paper's three attach points, in L, m.
pub(crate) fn attach_points() -> Vec<Vector3<f64>> {
    vec![
        Vector3::new(-0.154, 0.267, 0.011),
        Vector3::new(0.308, 0.0, 0.011),
        Vector3::new(-0.154, -0.267, 0.011),
    ]
}

/// Every gain of the group's simulator.
pub(crate) fn gains() -> Gains {
    Gains {
        payload: payload_gains(),
        robot: RobotGains {
            kr: [0.25, 0.25, 0.08],
            komega: [0.025, 0.025, 0.005],
        },
        cable: CableGains {
            kxi: [16.0; 3],
            komega: [6.7, 6.7, 3.1],
        },
        allocation: AllocationOptions::default(),
    }
}

/// Robot `k` of the paper's team: the 250 g airframe on a 0.5 m cable.
pub(crate) fn robot(k: usize) -> Robot {
    Robot {
        mass: 0.25,
        inertia: Matrix3::from_diagonal(&Vector3::new(0.000601, 0.000589, 0.001076)),
        arm_length: 0.1075,
        gear_height: 0.03,
        rotor: Rotor {
            thrust_coefficient: 3.593645434875306e-7,
            moment_coefficient: 5.74983269580049e-9,
            speed_min: 575.9586531581286,
            speed_max: 1717.4039839624202,
            time_constant: 0.03,
        },
        drag: Drag::default(),
        camera: camera(Lens::Fisheye, [0.0; 4]),
        cable_length: 0.5,
        attach_point: attach_points()[k],
    }
}

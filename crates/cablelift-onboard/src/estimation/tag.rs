//! The attach point seen in a robot's camera: (25)–(26).

use nalgebra::Vector3;

use crate::config::{Camera, Lens};

/// The unit bearing, in the camera frame, of pixel `(u, v)`: `K⁻¹ [u v 1]ᵀ` normalised for a
/// pinhole; for the equidistant fisheye, the angle θ from the optical axis solves
/// `θ (1 + k1 θ² + k2 θ⁴ + k3 θ⁶ + k4 θ⁸) = r` (Newton's method, OpenCV's model) for the
/// normalised radius `r`. `None` when the pixel is not finite, its angle reaches 90°, or
/// Newton's method finds no θ (the distortion has no inverse there).
#[must_use]
pub fn bearing(camera: &Camera, pixel: [f64; 2]) -> Option<Vector3<f64>> {
    let x = (pixel[0] - camera.cx) / camera.fx;
    let y = (pixel[1] - camera.cy) / camera.fy;
    if !(x.is_finite() && y.is_finite()) {
        return None;
    }
    match camera.lens {
        Lens::Pinhole => Vector3::new(x, y, 1.0).try_normalize(0.0),
        Lens::Fisheye => {
            let r = (x * x + y * y).sqrt();
            if r < 1e-12 {
                return Some(Vector3::z());
            }
            let [k1, k2, k3, k4] = camera.distortion;
            let distort = |theta: f64| {
                let t2 = theta * theta;
                theta * (1.0 + t2 * (k1 + t2 * (k2 + t2 * (k3 + t2 * k4))))
            };
            let mut theta = r;
            for _ in 0..20 {
                let t2 = theta * theta;
                let f = distort(theta) - r;
                let df = 1.0 + t2 * (3.0 * k1 + t2 * (5.0 * k2 + t2 * (7.0 * k3 + t2 * 9.0 * k4)));
                let step = f / df;
                theta -= step;
                if step.abs() < 1e-15 {
                    break;
                }
            }
            // Where Newton's method did not converge the distortion has no inverse: no bearing.
            if !(theta.is_finite() && theta > 0.0 && theta < std::f64::consts::FRAC_PI_2)
                || (distort(theta) - r).abs() > 1e-9 * r.max(1.0)
            {
                return None;
            }
            let s = theta.sin() / r;
            Some(Vector3::new(x * s, y * s, theta.cos()))
        }
    }
}

/// The pixel at which a point at `p` (camera frame, m) appears through the lens, wherever it
/// falls: the inverse of [`bearing`] (the pinhole `K [x/z, y/z, 1]`, or OpenCV's equidistant
/// fisheye `θ_d = θ (1 + k1 θ² + k2 θ⁴ + k3 θ⁶ + k4 θ⁸)` along the point's azimuth). `None` for
/// a point behind the camera (pinhole) or at 90° or more from the optical axis (fisheye).
#[must_use]
pub fn project_through_lens(camera: &Camera, p: &Vector3<f64>) -> Option<[f64; 2]> {
    let (x, y) = match camera.lens {
        Lens::Pinhole => {
            if p.z <= 0.0 {
                return None;
            }
            (p.x / p.z, p.y / p.z)
        }
        Lens::Fisheye => {
            let r = p.xy().norm();
            let theta = r.atan2(p.z);
            if theta >= std::f64::consts::FRAC_PI_2 {
                return None;
            }
            if r < 1e-15 {
                (0.0, 0.0)
            } else {
                let [k1, k2, k3, k4] = camera.distortion;
                let t2 = theta * theta;
                let d = theta * (1.0 + t2 * (k1 + t2 * (k2 + t2 * (k3 + t2 * k4))));
                (p.x * d / r, p.y * d / r)
            }
        }
    };
    Some([camera.fx * x + camera.cx, camera.fy * y + camera.cy])
}

/// The pixel at which a point at `p` (camera frame, m) is seen: [`project_through_lens`], and
/// `None` as well outside the image.
#[must_use]
pub fn project(camera: &Camera, p: &Vector3<f64>) -> Option<[f64; 2]> {
    let pixel = project_through_lens(camera, p)?;
    let inside = (0.0..f64::from(camera.width)).contains(&pixel[0])
        && (0.0..f64::from(camera.height)).contains(&pixel[1]);
    inside.then_some(pixel)
}

/// (25)–(26): the attach point in the robot's body frame from the tag's pixel, for a cable of
/// length `cable_length` (m). With `c = x_C^B` and `r = R_C^B n^C`, `‖c + d r‖ = l` is a
/// quadratic in the depth d; the root that puts the point below the robot is taken. `None`
/// when the bearing has no real root (the ray misses the sphere of the cable) or only roots
/// behind the camera: that detection is not valid.
#[must_use]
pub fn attach_point_from_pixel(
    camera: &Camera,
    pixel: [f64; 2],
    cable_length: f64,
) -> Option<Vector3<f64>> {
    let n = bearing(camera, pixel)?;
    let c = camera.position_body_camera;
    let r = camera.rotation_body_camera * n;
    let b = c.dot(&r);
    let disc = b * b - c.norm_squared() + cable_length * cable_length;
    if disc < 0.0 {
        return None;
    }
    let root = disc.sqrt();
    // Of the two depths, the one in front of the camera whose point is lower in the body.
    [-b + root, -b - root]
        .into_iter()
        .filter(|d| *d > 0.0)
        .map(|d| c + r * d)
        .min_by(|p, q| p.z.total_cmp(&q.z))
}

/// The real robots' check of a detection: the tag's range from the camera, read from its
/// apparent size (`range`, m), puts it `‖x_C^B + range · R_C^B n^C‖` from the robot, which must
/// be within `gate` (m) of the cable's length. `false` also when the pixel has no bearing.
#[must_use]
pub fn passes_range_gate(
    camera: &Camera,
    pixel: [f64; 2],
    range: f64,
    cable_length: f64,
    gate: f64,
) -> bool {
    bearing(camera, pixel).is_some_and(|n| {
        let seen = camera.position_body_camera + camera.rotation_body_camera * n * range;
        (seen.norm() - cable_length).abs() < gate
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn camera(lens: &str) -> Camera {
        let lens = if lens == "fisheye" {
            Lens::Fisheye
        } else {
            Lens::Pinhole
        };
        crate::fixtures::camera(lens, [0.02, -0.01, 0.003, -0.0005])
    }

    proptest! {
        #[test]
        fn bearings_invert_the_projection(x in -1.0f64..1.0, y in -1.0f64..1.0, lens in 0usize..2) {
            let cam = camera(["pinhole", "fisheye"][lens]);
            let p = Vector3::new(x, y, 0.8).normalize();
            let pixel = project(&cam, &p);
            prop_assume!(pixel.is_some());
            let b = bearing(&cam, pixel.unwrap()).unwrap();
            prop_assert!((b - p).norm() < 1e-9, "{b} vs {p}");
        }

        #[test]
        fn the_attach_point_is_on_the_cable_sphere_below_the_robot(
            x in -0.3f64..0.3, y in -0.3f64..0.3, lens in 0usize..2,
        ) {
            // A point 0.5 m from the robot, below it, seen by its camera.
            let cam = camera(["pinhole", "fisheye"][lens]);
            let p_body = Vector3::new(x, y, -(0.25f64 - x * x - y * y).sqrt());
            let in_camera = cam.rotation_body_camera.inverse() * (p_body - cam.position_body_camera);
            let pixel = project(&cam, &in_camera);
            prop_assume!(pixel.is_some());
            let found = attach_point_from_pixel(&cam, pixel.unwrap(), 0.5).unwrap();
            prop_assert!((found - p_body).norm() < 1e-9, "{found} vs {p_body}");
        }
    }

    #[test]
    fn the_range_gate_rejects_tags_off_the_cable_sphere() {
        let cam = camera("fisheye");
        // The tag straight below the camera at 0.5 m: 0.5 m (and a bit) from the robot.
        let below = project(&cam, &Vector3::new(0.0, 0.0, 0.5)).unwrap();
        let at = |range: f64| {
            (cam.position_body_camera + cam.rotation_body_camera * Vector3::z() * range).norm()
        };
        assert!(passes_range_gate(&cam, below, 0.5, at(0.5), 0.2));
        assert!(passes_range_gate(&cam, below, 0.5, at(0.5) + 0.19, 0.2));
        assert!(!passes_range_gate(&cam, below, 0.5, at(0.5) + 0.21, 0.2));
        assert!(!passes_range_gate(&cam, below, 0.25, at(0.5), 0.2));
        assert!(!passes_range_gate(&cam, [f64::NAN, 0.0], 0.5, 0.5, 0.2));
    }

    #[test]
    fn a_ray_that_misses_the_cable_sphere_is_not_a_detection() {
        let cam = camera("pinhole");
        // The far corner of the image with a 5 cm cable: the ray never comes that close.
        assert!(attach_point_from_pixel(&cam, [0.0, 0.0], 0.05).is_none());
        assert!(attach_point_from_pixel(&cam, [f64::NAN, 0.0], 0.5).is_none());
    }
}

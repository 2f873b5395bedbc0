//! Inertia and centroid of the uniform bodies a payload's `shape` names.

use nalgebra::{Matrix3, Vector3};

use super::spec::Shape;

/// The centroid (in the geometric frame, m) and the inertia about it (kg m²) of a uniform body
/// of `shape` and `mass`; `None` for a shape without volume (a zero edge, a degenerate
/// polygon).
#[must_use]
pub fn mass_properties(shape: &Shape, mass: f64) -> Option<(Vector3<f64>, Matrix3<f64>)> {
    match shape {
        Shape::Box { size, center } => {
            let [a, b, c] = *size;
            if !(a > 0.0 && b > 0.0 && c > 0.0) {
                return None;
            }
            let j = Vector3::new(b * b + c * c, a * a + c * c, a * a + b * b) * (mass / 12.0);
            Some((Vector3::from(*center), Matrix3::from_diagonal(&j)))
        }
        Shape::Cylinder {
            radius,
            height,
            center,
        } => {
            if !(*radius > 0.0 && *height > 0.0) {
                return None;
            }
            let side = mass * (3.0 * radius * radius + height * height) / 12.0;
            let axial = mass * radius * radius / 2.0;
            Some((
                Vector3::from(*center),
                Matrix3::from_diagonal(&Vector3::new(side, side, axial)),
            ))
        }
        Shape::Plate {
            corners,
            thickness,
            z,
        } => plate(corners, *thickness, *z, mass),
    }
}

/// A polygonal plate: area, centroid and second moments of the outline by Green's theorem
/// over its edges (the polygon's closed-form integrals, written out because no geometry crate
/// in the tree gives the second moments of a polygon), then the thickness's share
/// `m t²/12` about the in-plane axes.
fn plate(
    corners: &[[f64; 2]],
    thickness: f64,
    z: f64,
    mass: f64,
) -> Option<(Vector3<f64>, Matrix3<f64>)> {
    if corners.len() < 3 || thickness <= 0.0 {
        return None;
    }
    let (mut area2, mut cx, mut cy, mut ixx, mut iyy, mut ixy) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    for (i, p) in corners.iter().enumerate() {
        let q = corners[(i + 1) % corners.len()];
        let (x0, y0, x1, y1) = (p[0], p[1], q[0], q[1]);
        let cross = x0 * y1 - x1 * y0;
        area2 += cross;
        cx += (x0 + x1) * cross;
        cy += (y0 + y1) * cross;
        ixx += (y0 * y0 + y0 * y1 + y1 * y1) * cross; // 12 ∫ y² dA
        iyy += (x0 * x0 + x0 * x1 + x1 * x1) * cross; // 12 ∫ x² dA
        ixy += (x0 * y1 + 2.0 * x0 * y0 + 2.0 * x1 * y1 + x1 * y0) * cross; // 24 ∫ xy dA
    }
    let area = area2 / 2.0;
    if area.abs() < 1e-12 {
        return None;
    }
    // Orientation-free: every integral changes sign with the winding, as the area does.
    let (cx, cy) = (cx / (6.0 * area), cy / (6.0 * area));
    let (ixx, iyy, ixy) = (ixx / 12.0, iyy / 12.0, ixy / 24.0);
    let density = mass / area; // per unit area
                               // About the centroid (parallel axes).
    let jyy2 = density * (ixx - area * cy * cy); // ∫ y² dm
    let jxx2 = density * (iyy - area * cx * cx); // ∫ x² dm
    let jxy = density * (ixy - area * cx * cy); // ∫ x y dm
    let t2 = mass * thickness * thickness / 12.0;
    let inertia = Matrix3::new(
        jyy2 + t2,
        -jxy,
        0.0,
        -jxy,
        jxx2 + t2,
        0.0,
        0.0,
        0.0,
        jxx2 + jyy2,
    );
    Some((Vector3::new(cx, cy, z), inertia))
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn a_box_and_a_cylinder_have_their_textbook_moments() {
        let (c, j) = mass_properties(
            &Shape::Box {
                size: [0.6, 0.4, 0.02],
                center: [0.1, 0.0, 0.0],
            },
            0.3,
        )
        .unwrap();
        assert_eq!(c, Vector3::new(0.1, 0.0, 0.0));
        assert!((j[(0, 0)] - 0.3 * (0.16 + 0.0004) / 12.0).abs() < 1e-15);
        assert!((j[(2, 2)] - 0.3 * (0.36 + 0.16) / 12.0).abs() < 1e-15);
        let (_, j) = mass_properties(
            &Shape::Cylinder {
                radius: 0.2,
                height: 0.1,
                center: [0.0; 3],
            },
            2.0,
        )
        .unwrap();
        assert!((j[(2, 2)] - 0.04).abs() < 1e-15 && (j[(0, 0)] - 2.0 * 0.13 / 12.0).abs() < 1e-15);
    }

    proptest! {
        #[test]
        fn a_rectangular_plate_is_the_box_of_its_thickness(
            a in 0.05f64..2.0, b in 0.05f64..2.0, t in 0.001f64..0.1,
            x in -1.0f64..1.0, y in -1.0f64..1.0, clockwise in any::<bool>(),
        ) {
            // Two formulations: the polygon's integrals against the box's closed form.
            let mut corners = vec![[x, y], [x + a, y], [x + a, y + b], [x, y + b]];
            if clockwise { corners.reverse(); }
            let (c, j) = plate(&corners, t, 0.0, 0.7).unwrap();
            let (_, k) = mass_properties(&Shape::Box { size: [a, b, t], center: [0.0; 3] }, 0.7).unwrap();
            prop_assert!((c - Vector3::new(x + a / 2.0, y + b / 2.0, 0.0)).norm() < 1e-9);
            prop_assert!((j - k).norm() < 1e-9 * k.norm());
        }

        #[test]
        fn a_regular_polygon_has_its_closed_form_moments(n in 3usize..200, r in 0.05f64..1.0) {
            // A regular n-gon of circumradius r: J_zz = m r² (2 + cos(2π/n)) / 6 (a square's
            // m s²/6 for n = 4, the disc's m r²/2 in the limit).
            let corners: Vec<[f64; 2]> = (0..n)
                .map(|k| {
                    let a = 2.0 * std::f64::consts::PI * k as f64 / n as f64;
                    [r * a.cos(), r * a.sin()]
                })
                .collect();
            let (c, j) = plate(&corners, 1e-6, 0.0, 1.0).unwrap();
            let exact = r * r * (2.0 + (2.0 * std::f64::consts::PI / n as f64).cos()) / 6.0;
            prop_assert!(c.norm() < 1e-9 * r);
            prop_assert!((j[(2, 2)] - exact).abs() < 1e-9 * exact, "{} {}", j[(2, 2)], exact);
            prop_assert!((j[(0, 0)] - j[(1, 1)]).abs() < 1e-9 * exact && j[(0, 1)].abs() < 1e-9 * exact);
        }
    }
}

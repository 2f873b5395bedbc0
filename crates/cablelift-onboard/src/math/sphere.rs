//! The unit sphere S², on which each cable direction ξ lives.

use nalgebra::{Matrix3, Vector3};

/// `I − ξξᵀ = −ξ̂²`: the projector onto the tangent plane of S² at the unit vector `xi`.
#[inline]
#[must_use]
pub fn tangent_projector(xi: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::identity() - xi * xi.transpose()
}

/// The component of `v` tangent to S² at the unit vector `xi`: `v − (ξ·v) ξ`.
#[inline]
#[must_use]
pub fn project_tangent(xi: &Vector3<f64>, v: &Vector3<f64>) -> Vector3<f64> {
    v - xi * xi.dot(v)
}

/// `v/‖v‖`, or `None` when `v` is (near) zero or not finite.
#[inline]
#[must_use]
pub fn normalize_on_sphere(v: &Vector3<f64>) -> Option<Vector3<f64>> {
    let n = v.norm();
    (n.is_finite() && n > 1e-12).then(|| v / n)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::hat;
    use approx::assert_relative_eq;
    use proptest::prelude::*;

    fn unit() -> impl Strategy<Value = Vector3<f64>> {
        prop::array::uniform3(-1.0f64..1.0)
            .prop_filter("away from zero", |v| {
                v.iter().map(|x| x * x).sum::<f64>() > 1e-2
            })
            .prop_map(|v| Vector3::from(v).normalize())
    }

    fn vec3() -> impl Strategy<Value = Vector3<f64>> {
        prop::array::uniform3(-10.0f64..10.0).prop_map(Vector3::from)
    }

    proptest! {
        #[test]
        fn projector_is_minus_hat_squared(xi in unit()) {
            assert_relative_eq!(tangent_projector(&xi), -(hat(&xi) * hat(&xi)), epsilon = 1e-14);
        }

        #[test]
        fn projection_is_idempotent_and_tangent(xi in unit(), v in vec3()) {
            let p = project_tangent(&xi, &v);
            assert!(p.dot(&xi).abs() < 1e-12);
            assert_relative_eq!(project_tangent(&xi, &p), p, epsilon = 1e-12);
            assert_relative_eq!(tangent_projector(&xi) * v, p, epsilon = 1e-12);
        }

        #[test]
        fn cable_rate_identities(xi in unit(), v in vec3()) {
            // ω = ξ × ξ̇ with ξ̇ tangent gives back ξ̇ = ω × ξ and ‖ω‖ = ‖ξ̇‖ (EQUATIONS §0).
            let xi_dot = project_tangent(&xi, &v);
            let omega = xi.cross(&xi_dot);
            assert_relative_eq!(omega.cross(&xi), xi_dot, epsilon = 1e-12);
            assert_relative_eq!(omega.norm(), xi_dot.norm(), epsilon = 1e-12);
        }

        #[test]
        fn normalize_gives_unit_vectors(v in vec3()) {
            prop_assume!(v.norm() > 1e-6);
            assert_relative_eq!(normalize_on_sphere(&v).unwrap().norm(), 1.0, epsilon = 1e-15);
        }
    }

    #[test]
    fn normalize_refuses_zero_and_nan() {
        assert!(normalize_on_sphere(&Vector3::zeros()).is_none());
        assert!(normalize_on_sphere(&Vector3::new(f64::NAN, 0.0, 1.0)).is_none());
    }
}

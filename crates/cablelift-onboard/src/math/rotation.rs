//! Rotations: hat/vee, the attitude errors of (8), conversions.

use nalgebra::{Matrix3, Quaternion, Rotation3, UnitQuaternion, Vector3};

use crate::error::{Error, Result};

/// Largest `‖RᵀR − I‖_max` and `|det R − 1|` accepted when a 3×3 array is taken as a rotation.
pub const ORTHONORMAL_TOLERANCE: f64 = 1e-6;

/// Hat map: `hat(a) * b == a × b` (nalgebra's cross-product matrix).
#[inline]
#[must_use]
pub fn hat(a: &Vector3<f64>) -> Matrix3<f64> {
    a.cross_matrix()
}

/// Vee map, the inverse of [`hat`] on skew-symmetric matrices.
///
/// For a matrix that is not exactly skew-symmetric this returns the vee of its skew part,
/// `vee((M − Mᵀ)/2)`, which is what the attitude errors need. nalgebra has no vee.
#[inline]
#[must_use]
pub fn vee(m: &Matrix3<f64>) -> Vector3<f64> {
    Vector3::new(
        0.5 * (m[(2, 1)] - m[(1, 2)]),
        0.5 * (m[(0, 2)] - m[(2, 0)]),
        0.5 * (m[(1, 0)] - m[(0, 1)]),
    )
}

/// (8) `e_R = ½ (Rᵀ R_des − R_desᵀ R)^∨`, the attitude error "desired minus actual".
///
/// Zero when `R == R_des`; for a small rotation `R_des = R exp(hat(θ))` it is `θ` to first order.
#[inline]
#[must_use]
pub fn attitude_error(r: &Rotation3<f64>, r_des: &Rotation3<f64>) -> Vector3<f64> {
    let rel = r.matrix().transpose() * r_des.matrix();
    // vee of the skew part of rel is ½ (rel − relᵀ)^∨, exactly (8).
    vee(&rel)
}

/// (8) `e_Ω = Rᵀ R_des Ω_des − Ω` (body-frame angular velocities, rad/s).
#[inline]
#[must_use]
pub fn angular_velocity_error(
    r: &Rotation3<f64>,
    r_des: &Rotation3<f64>,
    omega: &Vector3<f64>,
    omega_des: &Vector3<f64>,
) -> Vector3<f64> {
    (r.inverse() * r_des) * omega_des - omega
}

/// A unit quaternion from `[w, x, y, z]`; the array is normalised, and refused when it is not
/// finite or has (near) zero norm.
pub fn quaternion_from_wxyz(wxyz: [f64; 4]) -> Result<UnitQuaternion<f64>> {
    let q = Quaternion::new(wxyz[0], wxyz[1], wxyz[2], wxyz[3]);
    let n = q.norm();
    if !n.is_finite() || n < 1e-9 {
        return Err(Error::InvalidInput(format!(
            "quaternion [w, x, y, z] = {wxyz:?} is not finite or has zero norm"
        )));
    }
    Ok(UnitQuaternion::new_normalize(q))
}

/// `[w, x, y, z]` of a unit quaternion.
#[inline]
#[must_use]
pub fn wxyz_from_quaternion(q: &UnitQuaternion<f64>) -> [f64; 4] {
    [q.w, q.i, q.j, q.k]
}

/// The rotation of `[w, x, y, z]` (normalised; refused when not finite or of zero norm).
pub fn rotation_from_wxyz(wxyz: [f64; 4]) -> Result<Rotation3<f64>> {
    Ok(quaternion_from_wxyz(wxyz)?.to_rotation_matrix())
}

/// `[w, x, y, z]` of a rotation, with `w ≥ 0` (of the two quaternions of a rotation, the one
/// nearest the identity).
#[must_use]
pub fn wxyz_from_rotation(r: &Rotation3<f64>) -> [f64; 4] {
    let q = UnitQuaternion::from_rotation_matrix(r);
    let s = if q.w < 0.0 { -1.0 } else { 1.0 };
    [s * q.w, s * q.i, s * q.j, s * q.k]
}

/// A rotation from a 3×3 matrix that must already be one: orthonormal with determinant +1 within
/// [`ORTHONORMAL_TOLERANCE`]. The result is re-orthonormalised so that it is exact to rounding.
pub fn rotation_from_matrix(m: &Matrix3<f64>) -> Result<Rotation3<f64>> {
    if m.iter().any(|v| !v.is_finite()) {
        return Err(Error::InvalidInput(format!(
            "rotation matrix {m} has non-finite entries"
        )));
    }
    let orth = (m.transpose() * m - Matrix3::identity()).abs().max();
    let det = m.determinant();
    if orth > ORTHONORMAL_TOLERANCE || (det - 1.0).abs() > ORTHONORMAL_TOLERANCE {
        return Err(Error::InvalidInput(format!(
            "matrix is not a rotation: max |RᵀR − I| = {orth:.3e}, det = {det:.6} \
             (tolerance {ORTHONORMAL_TOLERANCE:e})"
        )));
    }
    let guess = Rotation3::from_matrix_unchecked(*m);
    if orth <= 4.0 * f64::EPSILON {
        // Orthonormal to rounding already: keep it bit for bit.
        return Ok(guess);
    }
    // The nearest rotation (polar factor U Vᵀ of the SVD); det m ≈ 1 makes it proper.
    match super::svd3(m).map(|svd| (svd.u, svd.v_t)) {
        Some((Some(u), Some(v_t))) => Ok(Rotation3::from_matrix_unchecked(u * v_t)),
        _ => Err(Error::InvalidInput(format!(
            "the SVD of {m} did not converge"
        ))),
    }
}

/// Roll, pitch, yaw (rad) about x, y, z, yaw applied last: `R = Rz(yaw) Ry(pitch) Rx(roll)`.
#[inline]
#[must_use]
pub fn rpy_from_rotation(r: &Rotation3<f64>) -> Vector3<f64> {
    let (roll, pitch, yaw) = r.euler_angles();
    Vector3::new(roll, pitch, yaw)
}

/// Inverse of [`rpy_from_rotation`].
#[inline]
#[must_use]
pub fn rotation_from_rpy(rpy: &Vector3<f64>) -> Rotation3<f64> {
    Rotation3::from_euler_angles(rpy.x, rpy.y, rpy.z)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use proptest::prelude::*;

    fn vec3() -> impl Strategy<Value = Vector3<f64>> {
        prop::array::uniform3(-10.0f64..10.0).prop_map(Vector3::from)
    }

    /// Uniform-ish random rotations from normalised 4-vectors away from zero.
    fn rotation() -> impl Strategy<Value = Rotation3<f64>> {
        prop::array::uniform4(-1.0f64..1.0)
            .prop_filter("norm away from zero", |q| {
                q.iter().map(|v| v * v).sum::<f64>() > 0.01
            })
            .prop_map(|q| quaternion_from_wxyz(q).unwrap().to_rotation_matrix())
    }

    proptest! {
        #[test]
        fn hat_is_the_cross_product(a in vec3(), b in vec3()) {
            assert_relative_eq!(hat(&a) * b, a.cross(&b), epsilon = 1e-12);
        }

        #[test]
        fn vee_inverts_hat(a in vec3()) {
            assert_relative_eq!(vee(&hat(&a)), a, epsilon = 1e-15);
        }

        #[test]
        fn hat_squared_is_outer_product_minus_norm(a in vec3()) {
            let lhs = hat(&a) * hat(&a);
            let rhs = a * a.transpose() - Matrix3::identity() * a.norm_squared();
            assert_relative_eq!(lhs, rhs, epsilon = 1e-12);
        }

        #[test]
        fn hat_of_rotated_vector_is_conjugated_hat(r in rotation(), a in vec3()) {
            // (R a)^ = R â Rᵀ, used when moving moments between frames.
            let lhs = hat(&(r * a));
            let rhs = r.matrix() * hat(&a) * r.matrix().transpose();
            assert_relative_eq!(lhs, rhs, epsilon = 1e-11);
        }

        #[test]
        fn attitude_error_vanishes_at_the_target(r in rotation()) {
            assert!(attitude_error(&r, &r).norm() < 1e-15);
        }

        #[test]
        fn attitude_error_is_sine_of_angle_times_axis(r in rotation(), axis in vec3(),
                                                      angle in -3.0f64..3.0) {
            prop_assume!(axis.norm() > 1e-3);
            let axis_unit = axis.normalize();
            // R_des = R exp(hat(angle axis)) ⇒ e_R = sin(angle) axis exactly.
            let r_des = r * Rotation3::new(axis_unit * angle);
            let e = attitude_error(&r, &r_des);
            assert_relative_eq!(e, axis_unit * angle.sin(), epsilon = 1e-12);
        }

        #[test]
        fn attitude_error_is_antisymmetric(a in rotation(), b in rotation()) {
            // e_R(R, R_des) expressed in R's frame equals −e_R(R_des, R) in R_des's frame.
            let e_ab = attitude_error(&a, &b);
            let e_ba = attitude_error(&b, &a);
            assert_relative_eq!((a.inverse() * b) * e_ba, -e_ab, epsilon = 1e-12);
        }

        #[test]
        fn angular_velocity_error_vanishes_on_track(r in rotation(), w in vec3()) {
            assert!(angular_velocity_error(&r, &r, &w, &w).norm() < 1e-12);
        }

        #[test]
        fn wxyz_round_trip(r in rotation()) {
            let q = UnitQuaternion::from_rotation_matrix(&r);
            let q2 = quaternion_from_wxyz(wxyz_from_quaternion(&q)).unwrap();
            assert!(q.angle_to(&q2) < 1e-12);
            assert_relative_eq!(q2.to_rotation_matrix().into_inner(), r.into_inner(),
                                epsilon = 1e-12);
        }

        #[test]
        fn matrix_and_wxyz_agree(r in rotation(), v in vec3()) {
            let wxyz = wxyz_from_rotation(&r);
            prop_assert!(wxyz[0] >= 0.0);
            let q = quaternion_from_wxyz(wxyz).unwrap();
            // The quaternion and the matrix rotate a vector the same way.
            assert_relative_eq!(q * v, r * v, epsilon = 1e-11);
            assert_relative_eq!(rotation_from_wxyz(wxyz).unwrap().into_inner(), r.into_inner(),
                                epsilon = 1e-12);
        }

        #[test]
        fn rpy_round_trip(r in rotation()) {
            let rpy = rpy_from_rotation(&r);
            assert_relative_eq!(rotation_from_rpy(&rpy).into_inner(), r.into_inner(),
                                epsilon = 1e-9);
        }

        #[test]
        fn rotation_from_matrix_accepts_rotations(r in rotation()) {
            let back = rotation_from_matrix(r.matrix()).unwrap();
            assert_relative_eq!(back.into_inner(), r.into_inner(), epsilon = 1e-12);
        }

        #[test]
        fn rotation_from_matrix_repairs_small_errors(r in rotation(), e in vec3()) {
            // A rotation perturbed by 1e-8 comes back orthonormal, within 1e-7 of the original.
            let noisy = r.matrix() + hat(&(e * 1e-9)) * 0.1 + Matrix3::from_diagonal(&(e * 1e-9));
            let back = rotation_from_matrix(&noisy).unwrap();
            let orth = (back.matrix().transpose() * back.matrix() - Matrix3::identity()).abs().max();
            assert!(orth < 1e-14, "{orth}");
            assert_relative_eq!(back.into_inner(), r.into_inner(), epsilon = 1e-7);
        }
    }

    #[test]
    fn wxyz_convention_is_scalar_first() {
        // 90° about z: w = cos 45°, z = sin 45°, and it maps x to y.
        let q = quaternion_from_wxyz([0.5f64.sqrt(), 0.0, 0.0, 0.5f64.sqrt()]).unwrap();
        assert_relative_eq!(q * Vector3::x(), Vector3::y(), epsilon = 1e-15);
        assert_relative_eq!(wxyz_from_quaternion(&q)[3], 0.5f64.sqrt(), epsilon = 1e-15);
    }

    #[test]
    fn rpy_convention_is_zyx_with_yaw_last() {
        let (roll, pitch, yaw) = (0.1, -0.2, 0.3);
        let expected = Rotation3::from_axis_angle(&Vector3::z_axis(), yaw)
            * Rotation3::from_axis_angle(&Vector3::y_axis(), pitch)
            * Rotation3::from_axis_angle(&Vector3::x_axis(), roll);
        let r = rotation_from_rpy(&Vector3::new(roll, pitch, yaw));
        assert_relative_eq!(r.into_inner(), expected.into_inner(), epsilon = 1e-15);
    }

    #[test]
    fn an_exact_rotation_stays_exact() {
        let m = Matrix3::new(0.0, -1.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, -1.0);
        assert_eq!(*rotation_from_matrix(&m).unwrap().matrix(), m);
    }

    #[test]
    fn invalid_inputs_are_refused() {
        assert!(quaternion_from_wxyz([0.0; 4]).is_err());
        assert!(quaternion_from_wxyz([f64::NAN, 0.0, 0.0, 1.0]).is_err());
        let mut reflection = Matrix3::identity();
        reflection[(2, 2)] = -1.0;
        assert!(rotation_from_matrix(&reflection).is_err());
        assert!(rotation_from_matrix(&(Matrix3::identity() * 1.01)).is_err());
    }
}

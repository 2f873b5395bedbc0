//! The payload's pose from its attach points seen in I: (18)–(20), or the Procrustes fit.

use nalgebra::{Matrix3, Matrix6, Matrix6x3, Rotation3, Vector3};

use crate::math::{hat, svd3, symmetric_eigen3};

use crate::error::{Error, Result};

/// How the pose is computed from the points.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PoseMethod {
    /// (18)–(20) as in the paper: the plane's normal from the SVD of the point differences,
    /// `e2` along `p_1 − p_3`. It presumes the paper's frame convention: attach points in one
    /// plane parallel to x_L–y_L, numbered clockwise from above with `ρ_1 − ρ_3` along +y_L.
    Svd,
    /// The orthogonal Procrustes (Kabsch) fit of `{ρ_k} → {p_k}`: any attach geometry, every
    /// point weighted alike.
    Kabsch,
}

/// `(x_L, R_L)` from the attach points `points` (in I, m) of attach points `rho` (in L, m).
pub fn payload_pose(
    points: &[Vector3<f64>],
    rho: &[Vector3<f64>],
    method: PoseMethod,
) -> Result<(Vector3<f64>, Rotation3<f64>)> {
    let m = points.len();
    if m != rho.len() {
        return Err(Error::InvalidInput(format!(
            "{m} points for {} attach points",
            rho.len()
        )));
    }
    if m < 3 {
        return Err(Error::InvalidInput(format!(
            "a pose needs at least three points, got {m}"
        )));
    }
    if points
        .iter()
        .chain(rho)
        .any(|p| !p.iter().all(|v| v.is_finite()))
    {
        return Err(Error::InvalidInput("the points are not finite".into()));
    }
    let r = match method {
        PoseMethod::Svd => svd_attitude(points)?,
        PoseMethod::Kabsch => kabsch_attitude(points, rho)?,
    };
    // (20) x_L = mean of p_k − R_L ρ_k
    let x = points
        .iter()
        .zip(rho)
        .map(|(p, r_k)| p - r * r_k)
        .sum::<Vector3<f64>>()
        / m as f64;
    if !(x.iter().all(|v| v.is_finite()) && r.matrix().iter().all(|v| v.is_finite())) {
        return Err(too_far());
    }
    Ok((x, r))
}

/// The first-order sensitivity of a rigid fit to its points: the 6×3 block `G_k` per point
/// such that `[δx (in I); δΘ (in L)] = Σ G_k δp_k` for the least-squares fit of
/// `δp_k = δx − (R_L ρ_k)^ δθ` (δθ in I, δΘ = R_Lᵀ δθ). With `a_k = R_L (ρ_k − ρ̄)` and
/// `c = R_L ρ̄`, the normal matrix is block diagonal about the centroid: the centroid moves by
/// `δy = mean δp_k`, `δθ = (Σ −â_k²)⁻¹ Σ â_k δp_k`, and `δx = δy + ĉ δθ`. `None` when the
/// points do not fix the pose (collinear).
fn rigid_fit_gains<'a>(
    rho: &'a [Vector3<f64>],
    attitude: &Rotation3<f64>,
) -> Option<impl Iterator<Item = Matrix6x3<f64>> + 'a> {
    let attitude = *attitude;
    let m = rho.len() as f64;
    let centre = rho.iter().sum::<Vector3<f64>>() / m;
    let mut spread = Matrix3::zeros();
    for r in rho {
        let a = hat(&(attitude * (r - centre)));
        spread -= a * a;
    }
    let spread_inv = spread.try_inverse()?;
    let rc = hat(&(attitude * centre));
    let to_body = attitude.inverse().into_inner();
    Some(rho.iter().map(move |r| {
        let g_theta = spread_inv * hat(&(attitude * (r - centre)));
        let mut g = Matrix6x3::zeros();
        g.fixed_rows_mut::<3>(0)
            .copy_from(&(Matrix3::identity() / m + rc * g_theta));
        g.fixed_rows_mut::<3>(3).copy_from(&(to_body * g_theta));
        g
    }))
}

/// The covariance of the pose error `[δx (in I), δΘ (in L)]` (m, rad) that independent errors
/// of covariance `covariances[k]` (m²) on the points give, to first order (see
/// `rigid_fit_gains`). It is the Procrustes fit's exactly and a close description of
/// (18)–(20), which use the same points. `None` when the points do not fix the pose.
#[must_use]
pub fn pose_covariance(
    rho: &[Vector3<f64>],
    attitude: &Rotation3<f64>,
    covariances: &[Matrix3<f64>],
) -> Option<Matrix6<f64>> {
    let mut cov = Matrix6::zeros();
    for (g, c) in rigid_fit_gains(rho, attitude)?.zip(covariances) {
        cov += g * c * g.transpose();
    }
    Some((cov + cov.transpose()) * 0.5)
}

/// The payload's velocity `ẋ_L` (m/s, I) and angular velocity `Ω_L` (rad/s, L) that best
/// explain the velocities `velocities` (m/s, I) of its attach points `rho` at attitude
/// `attitude`: the least-squares fit of `ṗ_k = ẋ_L + ω × R_L ρ_k`, which is linear, so its
/// covariance is [`pose_covariance`] of the velocities' covariances. `None` when the points do
/// not fix the motion (fewer than three, or collinear).
#[must_use]
pub fn rigid_velocity(
    rho: &[Vector3<f64>],
    attitude: &Rotation3<f64>,
    velocities: &[Vector3<f64>],
) -> Option<(Vector3<f64>, Vector3<f64>)> {
    if rho.len() < 3 || rho.len() != velocities.len() {
        return None;
    }
    let mut fit = nalgebra::Vector6::zeros();
    for (g, v) in rigid_fit_gains(rho, attitude)?.zip(velocities) {
        fit += g * v;
    }
    Some((
        fit.fixed_rows::<3>(0).into_owned(),
        fit.fixed_rows::<3>(3).into_owned(),
    ))
}

/// The points' spread overflows a double (their products are not finite), so no fit exists.
fn too_far() -> Error {
    Error::InvalidInput(
        "the points are too far apart for a pose (their squared spread is not a finite number)"
            .into(),
    )
}

/// (18)–(19).
fn svd_attitude(points: &[Vector3<f64>]) -> Result<Rotation3<f64>> {
    let m = points.len();
    // (18) A has a row p_i − p_j for every i < j; its least singular vector is the normal.
    // AᵀA (3×3) has the same right singular vectors, so it is formed directly.
    let mut ata = Matrix3::zeros();
    for i in 0..m {
        for j in i + 1..m {
            let d = points[i] - points[j];
            ata += d * d.transpose();
        }
    }
    let eig = symmetric_eigen3(&ata).ok_or_else(too_far)?;
    let (k, _) = eig
        .eigenvalues
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(b.1))
        .expect("three eigenvalues");
    let mut e3: Vector3<f64> = eig.eigenvectors.column(k).into();
    let reference = (points[2] - points[0]).cross(&(points[1] - points[0]));
    if reference.norm() < 1e-12 {
        return Err(Error::InvalidInput(
            "the first three points are collinear".into(),
        ));
    }
    if e3.dot(&reference) < 0.0 {
        e3 = -e3;
    }
    // (19) e2 along p_1 − p_3, e1 = e2 × e3. With noise p_1 − p_3 is not exactly in the plane;
    // e2 is taken again as e3 × e1 so that R_L is a rotation (the same for exact points).
    let e2_raw = (points[0] - points[2])
        .try_normalize(1e-12)
        .ok_or_else(|| Error::InvalidInput("points 1 and 3 coincide".into()))?;
    let e1 = e2_raw
        .cross(&e3)
        .try_normalize(1e-12)
        .ok_or_else(|| Error::InvalidInput("p_1 − p_3 is along the plane's normal".into()))?;
    let e2 = e3.cross(&e1);
    Ok(Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[
        e1, e2, e3,
    ])))
}

/// The rotation that best maps the centred `rho` onto the centred `points` (SVD of the
/// cross-covariance, with the reflection removed).
fn kabsch_attitude(points: &[Vector3<f64>], rho: &[Vector3<f64>]) -> Result<Rotation3<f64>> {
    let m = points.len() as f64;
    let p_mean = points.iter().sum::<Vector3<f64>>() / m;
    let r_mean = rho.iter().sum::<Vector3<f64>>() / m;
    let mut h = Matrix3::zeros();
    for (p, r) in points.iter().zip(rho) {
        h += (r - r_mean) * (p - p_mean).transpose();
    }
    let svd = svd3(&h).ok_or_else(too_far)?;
    let (Some(u), Some(v_t)) = (svd.u, svd.v_t) else {
        return Err(Error::InvalidInput(
            "the SVD of the point covariance failed".into(),
        ));
    };
    let mut sorted: [f64; 3] = svd.singular_values.into();
    sorted.sort_by(f64::total_cmp);
    if sorted[1] <= 1e-12 * sorted[2].max(1e-300) {
        return Err(Error::InvalidInput(
            "the attach points are collinear: the pose about their line is unknown".into(),
        ));
    }
    let v = v_t.transpose();
    // Without a reflection: flip the direction of the least singular value (nalgebra does not
    // sort them) when V Uᵀ would have determinant −1.
    let d = (v * u.transpose()).determinant().signum();
    let least = svd
        .singular_values
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(b.1))
        .map_or(2, |(i, _)| i);
    let mut correction = Vector3::repeat(1.0);
    correction[least] = d;
    Ok(Rotation3::from_matrix_unchecked(
        v * Matrix3::from_diagonal(&correction) * u.transpose(),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn paper_rho() -> Vec<Vector3<f64>> {
        vec![
            Vector3::new(-0.154, 0.267, 0.011),
            Vector3::new(0.308, 0.0, 0.011),
            Vector3::new(-0.154, -0.267, 0.011),
        ]
    }

    proptest! {
        #[test]
        fn both_methods_recover_an_exact_pose(
            axis in prop::array::uniform3(-2.0f64..2.0),
            x in prop::array::uniform3(-3.0f64..3.0),
        ) {
            let r = Rotation3::new(Vector3::from(axis));
            let x = Vector3::from(x);
            let rho = paper_rho();
            let points: Vec<_> = rho.iter().map(|q| x + r * q).collect();
            for method in [PoseMethod::Svd, PoseMethod::Kabsch] {
                let (xe, re) = payload_pose(&points, &rho, method).unwrap();
                prop_assert!((xe - x).norm() < 1e-9, "{method:?}");
                // (angle_to takes acos of a trace that rounding can push past 3: compare matrices.)
                prop_assert!((re.matrix() - r.matrix()).norm() < 1e-9, "{method:?}");
            }
        }

        #[test]
        fn kabsch_recovers_any_attach_geometry(
            axis in prop::array::uniform3(-2.0f64..2.0),
            rho in prop::collection::vec(prop::array::uniform3(-0.5f64..0.5), 4..10),
        ) {
            let rho: Vec<Vector3<f64>> = rho.into_iter().map(Vector3::from).collect();
            let r = Rotation3::new(Vector3::from(axis));
            let points: Vec<_> = rho.iter().map(|q| Vector3::new(1.0, 2.0, 0.5) + r * q).collect();
            if let Ok((_, re)) = payload_pose(&points, &rho, PoseMethod::Kabsch) {
                prop_assert!((re.matrix() - r.matrix()).norm() < 1e-7);
            }
        }
    }

    #[test]
    fn collinear_points_are_refused() {
        let rho = vec![
            Vector3::new(-1.0, 0.0, 0.0),
            Vector3::zeros(),
            Vector3::new(1.0, 0.0, 0.0),
        ];
        for method in [PoseMethod::Svd, PoseMethod::Kabsch] {
            assert!(payload_pose(&rho, &rho, method).is_err());
        }
        assert!(payload_pose(&rho[..2], &rho[..2], PoseMethod::Kabsch).is_err());
    }
}

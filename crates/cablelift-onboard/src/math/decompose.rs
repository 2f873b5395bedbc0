//! Eigen and singular value decompositions that always return.
//!
//! nalgebra's `symmetric_eigen`, `svd` and `pseudo_inverse` iterate until they converge, with no
//! limit: on a matrix holding a NaN or an infinity they never do, and the caller hangs. Every
//! decomposition in cablelift goes through this module instead, which refuses non-finite
//! matrices and passes nalgebra's own `try_new` an iteration limit. Both return `None` where
//! nalgebra would spin.

use nalgebra::{Const, Matrix3, Matrix6, SMatrix, SymmetricEigen, SVD};

/// Iterations allowed to one decomposition. A symmetric 6×6 or 3×3 matrix converges in a few
/// dozen implicit-shift sweeps; the limit only bounds the time a pathological matrix can take
/// (well under a millisecond).
pub const MAX_ITERATIONS: usize = 10_000;

/// The convergence tolerance nalgebra's own SVD uses (`5 ε`), so that a decomposition that
/// converges gives the same bits as `Matrix::svd` and `Matrix::pseudo_inverse`.
const SVD_EPSILON: f64 = 5.0 * f64::EPSILON;

fn finite<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> bool {
    m.iter().all(|v| v.is_finite())
}

/// Bounded symmetric eigen-decompositions of one static size (nalgebra's bounds on a generic
/// size do not resolve for `Const<N>`, so each size used is spelt out).
macro_rules! symmetric_eigen_of_size {
    ($eigen:ident, $range:ident, $matrix:ty, $n:literal) => {
        #[doc = concat!("The eigen-decomposition of the symmetric ", $n, "×", $n, " matrix `m`, or `None`")]
        /// when `m` is not finite or the iteration does not converge.
        #[must_use]
        pub fn $eigen(m: &$matrix) -> Option<SymmetricEigen<f64, Const<$n>>> {
            if !finite(m) {
                return None;
            }
            SymmetricEigen::try_new(*m, f64::EPSILON, MAX_ITERATIONS)
                .filter(|e| e.eigenvalues.iter().all(|v| v.is_finite()))
        }

        #[doc = concat!("The smallest and largest eigenvalue of the symmetric ", $n, "×", $n, " matrix `m`")]
        #[doc = concat!("(see [`", stringify!($eigen), "`]).")]
        #[must_use]
        pub fn $range(m: &$matrix) -> Option<(f64, f64)> {
            $eigen(m).map(|e| (e.eigenvalues.min(), e.eigenvalues.max()))
        }
    };
}

symmetric_eigen_of_size!(symmetric_eigen3, eigenvalue_range3, Matrix3<f64>, 3);
symmetric_eigen_of_size!(symmetric_eigen6, eigenvalue_range6, Matrix6<f64>, 6);

/// The singular value decomposition of `m` with both sets of singular vectors, or `None` when
/// `m` is not finite or the iteration does not converge.
#[must_use]
pub fn svd3(m: &Matrix3<f64>) -> Option<SVD<f64, Const<3>, Const<3>>> {
    if !finite(m) {
        return None;
    }
    SVD::try_new(*m, true, true, SVD_EPSILON, MAX_ITERATIONS)
        .filter(|s| s.singular_values.iter().all(|v| v.is_finite()))
}

/// Bounded pseudo-inverses of one static size (as [`symmetric_eigen_of_size`]).
macro_rules! pseudo_inverse_of_size {
    ($name:ident, $matrix:ty, $n:literal) => {
        #[doc = concat!("The Moore–Penrose pseudo-inverse of the ", $n, "×", $n, " matrix `m` (singular")]
        /// values below `tolerance` taken as zero), by nalgebra's SVD as
        /// `Matrix::pseudo_inverse` computes it, or `None` when `m` is not finite or the
        /// iteration does not converge.
        #[must_use]
        pub fn $name(m: &$matrix, tolerance: f64) -> Option<$matrix> {
            if !finite(m) {
                return None;
            }
            SVD::try_new_unordered(*m, true, true, SVD_EPSILON, MAX_ITERATIONS)?
                .pseudo_inverse(tolerance)
                .ok()
                .filter(finite)
        }
    };
}

pseudo_inverse_of_size!(pseudo_inverse3, Matrix3<f64>, 3);
pseudo_inverse_of_size!(pseudo_inverse6, Matrix6<f64>, 6);

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Matrix6;
    use proptest::prelude::*;

    #[test]
    fn non_finite_matrices_are_refused_at_once() {
        let mut m = Matrix6::<f64>::identity();
        m[(2, 3)] = f64::NAN;
        assert!(symmetric_eigen6(&m).is_none());
        assert!(pseudo_inverse6(&m, 1e-9).is_none());
        let mut m3 = Matrix3::<f64>::identity();
        m3[(0, 0)] = f64::INFINITY;
        assert!(svd3(&m3).is_none());
        assert!(eigenvalue_range3(&m3).is_none());
    }

    #[test]
    fn huge_finite_matrices_return() {
        // Entries whose squares overflow: nalgebra's unbounded iteration spins on these.
        let m = Matrix6::<f64>::from_fn(|i, j| if i == j { 1e300 } else { 9e299 });
        let _ = symmetric_eigen6(&m);
        let _ = pseudo_inverse6(&m, 0.0);
        let _ = svd3(&Matrix3::from_element(1e308));
    }

    proptest! {
        #[test]
        fn the_bounded_decompositions_are_nalgebras_own(
            entries in prop::array::uniform32(-1.0f64..1.0),
            keep in 1usize..6,
        ) {
            // A rank-`keep` covariance A Aᵀ, as a filter's projected covariance is: where
            // nalgebra's unbounded iteration converges, the bounded one gives the same bits.
            let a = Matrix6::<f64>::from_fn(|i, j| if j < keep { entries[(i * 5 + j) % 32] } else { 0.0 });
            let m = a * a.transpose();
            let tolerance = 1e-9 * m.norm();
            prop_assert_eq!(pseudo_inverse6(&m, tolerance), m.pseudo_inverse(tolerance).ok());
            let m3 = m.fixed_view::<3, 3>(0, 0).into_owned();
            prop_assert_eq!(pseudo_inverse3(&m3, tolerance), m3.pseudo_inverse(tolerance).ok());
            prop_assert_eq!(symmetric_eigen6(&m).map(|e| e.eigenvalues), Some(m.symmetric_eigen().eigenvalues));
            prop_assert_eq!(symmetric_eigen3(&m3).map(|e| e.eigenvectors), Some(m3.symmetric_eigen().eigenvectors));
            let svd = svd3(&m3).unwrap();
            let reference = m3.svd(true, true);
            prop_assert_eq!(svd.singular_values, reference.singular_values);
            prop_assert_eq!(svd.u, reference.u);
        }
    }
}

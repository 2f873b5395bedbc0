//! The measurement update shared by the cable EKF and the payload ESKF: innovation covariance,
//! Mahalanobis gate, gain and Joseph-form covariance, on fixed-size nalgebra matrices (no heap).

use nalgebra::{Cholesky, Const, SMatrix, SVector};
use statrs::distribution::{ChiSquared, ContinuousCDF};

/// The outcome of one measurement.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Update {
    /// Fused; the normalised innovation squared νᵀS⁻¹ν.
    Applied { nis: f64 },
    /// Outside the gate (an outlier): the state is unchanged.
    Rejected { nis: f64 },
    /// Older than the filter's history: the state is unchanged.
    TooOld,
    /// The innovation covariance was not positive definite: the state is unchanged.
    Singular,
}

impl Update {
    /// Whether the measurement was fused.
    #[must_use]
    pub fn applied(&self) -> bool {
        matches!(self, Update::Applied { .. })
    }
}

/// The value below which a χ² variable with `dof` degrees of freedom falls with probability
/// `p` (statrs' inverse CDF).
#[must_use]
pub fn chi_square_quantile(dof: usize, p: f64) -> f64 {
    ChiSquared::new(dof as f64).map_or(f64::INFINITY, |d| d.inverse_cdf(p))
}

/// The Cholesky factor of the innovation covariance `s` and the NIS `νᵀS⁻¹ν`, or why the
/// update does not happen: `Singular` when S is not positive definite or the NIS is not
/// finite, `Rejected` when the NIS exceeds `gate`.
fn innovation_test<const M: usize>(
    s: SMatrix<f64, M, M>,
    nu: &SVector<f64, M>,
    gate: f64,
) -> std::result::Result<(Cholesky<f64, Const<M>>, f64), Update> {
    let chol = s.cholesky().ok_or(Update::Singular)?;
    let nis = nu.dot(&chol.solve(nu));
    if !nis.is_finite() {
        return Err(Update::Singular);
    }
    if nis > gate {
        return Err(Update::Rejected { nis });
    }
    Ok((chol, nis))
}

/// The correction `δ = K ν` of the state for innovation `nu = z − h(x)` with Jacobian `h` and
/// noise `r`, and the Joseph-form update of `p`:
/// `P ← (I − KH) P (I − KH)ᵀ + K R Kᵀ`, which stays symmetric positive semi-definite under
/// rounding. Nothing changes when `νᵀS⁻¹ν` exceeds `gate` or S is not positive definite.
pub fn kalman_update<const N: usize, const M: usize>(
    p: &mut SMatrix<f64, N, N>,
    nu: &SVector<f64, M>,
    h: &SMatrix<f64, M, N>,
    r: &SMatrix<f64, M, M>,
    gate: f64,
) -> (Update, SVector<f64, N>) {
    kalman_update_structured(p, nu, h, r, gate, |x| x * h.transpose())
}

/// [`kalman_update`] for a Jacobian `h` whose product `X Hᵀ` the caller computes cheaper than
/// the dense one (`times_ht(X) = X Hᵀ`, for a Jacobian that selects and adds a few columns):
/// the update takes `P Hᵀ` and `(I − K H) P Hᵀ` from it.
pub fn kalman_update_structured<const N: usize, const M: usize>(
    p: &mut SMatrix<f64, N, N>,
    nu: &SVector<f64, M>,
    h: &SMatrix<f64, M, N>,
    r: &SMatrix<f64, M, M>,
    gate: f64,
    times_ht: impl Fn(&SMatrix<f64, N, N>) -> SMatrix<f64, N, M>,
) -> (Update, SVector<f64, N>) {
    let ph = times_ht(p);
    let (chol, nis) = match innovation_test(h * ph + r, nu, gate) {
        Ok(passed) => passed,
        Err(refused) => return (refused, SVector::zeros()),
    };
    // K = P Hᵀ S⁻¹, from S Kᵀ = H P.
    let k = chol.solve(&ph.transpose()).transpose();
    let joseph = joseph_form(p, &ph, &k, &times_ht, r);
    *p = (joseph + joseph.transpose()) * 0.5;
    (Update::Applied { nis }, k * nu)
}

/// [`kalman_update_structured`] for a covariance whose rows and columns outside `states`
/// are zero (error states that nothing has made uncertain yet, such as drift states a profile
/// leaves off): their gain rows are zero, so they stay zero and keep their value, and the
/// Joseph form is formed on the `states × states` block alone. Every entry is summed in the
/// order the dense products sum it, so the result is the dense update's, bit for bit; with
/// every state listed this is [`kalman_update_structured`] itself.
pub fn kalman_update_on_states<const N: usize, const M: usize>(
    p: &mut SMatrix<f64, N, N>,
    nu: &SVector<f64, M>,
    h: &SMatrix<f64, M, N>,
    r: &SMatrix<f64, M, M>,
    gate: f64,
    times_ht: impl Fn(&SMatrix<f64, N, N>) -> SMatrix<f64, N, M>,
    states: &[usize],
) -> (Update, SVector<f64, N>) {
    if states.len() == N {
        return kalman_update_structured(p, nu, h, r, gate, times_ht);
    }
    let ph = times_ht(p);
    let (chol, nis) = match innovation_test(h * ph + r, nu, gate) {
        Ok(passed) => passed,
        Err(refused) => return (refused, SVector::zeros()),
    };
    let k = chol.solve(&ph.transpose()).transpose();
    // Rows of K, P Hᵀ, … as contiguous columns of their transposes; `dot` sums from m = 0 up,
    // as nalgebra's product A Bᵀ adds its columns.
    let (kt, pht) = (k.transpose(), ph.transpose());
    let row = |t: &SMatrix<f64, M, N>, i: usize| -> [f64; M] {
        std::array::from_fn(|m| t.as_slice()[i * M + m])
    };
    let dot = |a: &[f64; M], b: &[f64; M]| {
        let mut sum = a[0] * b[0];
        for m in 1..M {
            sum += a[m] * b[m];
        }
        sum
    };
    let k_rows: [[f64; M]; N] = std::array::from_fn(|i| row(&kt, i));
    // A P = P − K (P Hᵀ)ᵀ, in place on the block (P Hᵀ and K are formed): the rest of P is
    // zero and stays so.
    for &j in states {
        let ph_j = row(&pht, j);
        for &i in states {
            p[(i, j)] -= dot(&k_rows[i], &ph_j);
        }
    }
    let aph_t = times_ht(p).transpose();
    let mut kr_rows = [[0.0; M]; N];
    for &i in states {
        for n in 0..M {
            let mut sum = k_rows[i][0] * r[(0, n)];
            for m in 1..M {
                sum += k_rows[i][m] * r[(m, n)];
            }
            kr_rows[i][n] = sum;
        }
    }
    // J = A P − (A P Hᵀ) Kᵀ + (K R) Kᵀ (= A P Aᵀ + K R Kᵀ), and P its symmetric part, pair by
    // pair of the block.
    let joseph = |ap: f64, i: usize, j: usize| {
        (ap - dot(&row(&aph_t, i), &k_rows[j])) + dot(&kr_rows[i], &k_rows[j])
    };
    for (a, &j) in states.iter().enumerate() {
        for &i in &states[..=a] {
            let (upper, lower) = (joseph(p[(i, j)], i, j), joseph(p[(j, i)], j, i));
            let value = (upper + lower) * 0.5;
            p[(i, j)] = value;
            p[(j, i)] = value;
        }
    }
    (Update::Applied { nis }, k * nu)
}

/// `X Hᵀ` from the non-zero entries of `h` alone, each column summed in the order of its
/// indices as the dense product sums it (the same number, bit for bit, for a finite `x`): for
/// a Jacobian that selects and adds a few columns of the state, as the payload filter's do.
#[must_use]
pub fn times_sparse_transpose<const N: usize, const M: usize>(
    x: &SMatrix<f64, N, N>,
    h: &SMatrix<f64, M, N>,
) -> SMatrix<f64, N, M> {
    let mut out = SMatrix::<f64, N, M>::zeros();
    for r in 0..M {
        let mut column = out.column_mut(r);
        for j in (0..N).filter(|&j| h[(r, j)] != 0.0) {
            column.axpy(h[(r, j)], &x.column(j), 1.0);
        }
    }
    out
}

/// `(I − K H) P (I − K H)ᵀ + K R Kᵀ` for a symmetric `p` with `ph = P Hᵀ`, without forming
/// `I − K H`: `A P = P − K (P Hᵀ)ᵀ`, then `A P Aᵀ = A P − (A P Hᵀ) Kᵀ`. The same product
/// form (both sides multiplied by A, so it stays positive semi-definite under rounding) at
/// 4 N² M multiplications instead of 2 N³.
fn joseph_form<const N: usize, const M: usize>(
    p: &SMatrix<f64, N, N>,
    ph: &SMatrix<f64, N, M>,
    k: &SMatrix<f64, N, M>,
    times_ht: &impl Fn(&SMatrix<f64, N, N>) -> SMatrix<f64, N, M>,
    r: &SMatrix<f64, M, M>,
) -> SMatrix<f64, N, N> {
    let ap = p - k * ph.transpose();
    let aph = times_ht(&ap);
    ap - aph * k.transpose() + k * r * k.transpose()
}

/// The update of a filter whose gain comes from a covariance of its own, `p_gain`, while `p`
/// is the covariance of the estimate's error: the innovation is weighed (and gated) with
/// `p`'s `S = H P Hᵀ + R`, the gain is `K = P_g Hᵀ (H P_g Hᵀ + R)⁻¹`, and both covariances
/// take the Joseph form with that gain, `P ← (I − KH) P (I − KH)ᵀ + K R Kᵀ`, which is the
/// error covariance of an estimate corrected with any gain K (optimal for `p_gain`, not for
/// `p`). With `p_gain = p` this is [`kalman_update`].
pub fn kalman_update_with_gain<const N: usize, const M: usize>(
    p: &mut SMatrix<f64, N, N>,
    p_gain: &mut SMatrix<f64, N, N>,
    nu: &SVector<f64, M>,
    h: &SMatrix<f64, M, N>,
    r: &SMatrix<f64, M, M>,
    gate: f64,
) -> (Update, SVector<f64, N>) {
    let nis = match innovation_test(h * *p * h.transpose() + r, nu, gate) {
        Ok((_, nis)) => nis,
        Err(refused) => return (refused, SVector::zeros()),
    };
    let ph = *p_gain * h.transpose();
    let Some(chol_gain) = (h * ph + r).cholesky() else {
        return (Update::Singular, SVector::zeros());
    };
    let k = chol_gain.solve(&ph.transpose()).transpose();
    let a = SMatrix::<f64, N, N>::identity() - k * h;
    let krk = k * r * k.transpose();
    for m in [&mut *p, &mut *p_gain] {
        let joseph = a * *m * a.transpose() + krk;
        *m = (joseph + joseph.transpose()) * 0.5;
    }
    (Update::Applied { nis }, k * nu)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix2, Matrix2x3, Matrix3, Vector2};
    use rand::rngs::StdRng;
    use rand::{Rng, SeedableRng};

    #[test]
    fn the_sparse_product_is_the_dense_one_bit_for_bit() {
        // A selection-and-sum Jacobian like the payload filter's (two identity blocks per
        // half, a weighted column in the first), and random symmetric matrices: equal bits.
        let mut rng = StdRng::seed_from_u64(0x2545_f491_4f6c_dd1d);
        let mut next = move || rng.random::<f64>() - 0.5;
        let mut h = SMatrix::<f64, 6, 25>::zeros();
        for i in 0..3 {
            h[(i, i)] = 1.0;
            h[(i, 12 + i)] = 1.0;
            h[(i, 18)] = next();
            h[(3 + i, 3 + i)] = 1.0;
            h[(3 + i, 15 + i)] = 1.0;
        }
        for _ in 0..50 {
            let a = SMatrix::<f64, 25, 25>::from_fn(|_, _| next() * 10.0);
            let x = a + a.transpose();
            assert_eq!(times_sparse_transpose(&x, &h), x * h.transpose());
        }
    }

    #[test]
    fn the_update_on_the_uncertain_states_is_the_full_one_bit_for_bit() {
        // Random covariances with a random set of states certain (zero rows and columns),
        // a selection-and-sum Jacobian that also touches them, random noise: the update on the
        // uncertain states alone gives the full update's bits, and leaves the others zero.
        let mut seed = 0x9e37_79b9_7f4a_7c15_u64;
        let mut next = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        for trial in 0..60 {
            let mut h = SMatrix::<f64, 6, 25>::zeros();
            for i in 0..3 {
                h[(i, i)] = 1.0;
                h[(i, 12 + i)] = 1.0;
                h[(i, 18)] = next();
                h[(3 + i, 3 + i)] = 1.0;
                h[(3 + i, 15 + i)] = 1.0;
            }
            let states: Vec<usize> = (0..25).filter(|i| *i < 6 || next() > 0.0).collect();
            let a = SMatrix::<f64, 25, 25>::from_fn(|i, j| {
                if states.contains(&i) && states.contains(&j) {
                    next()
                } else {
                    0.0
                }
            });
            let p0 = a * a.transpose()
                + SMatrix::<f64, 25, 25>::from_fn(|i, j| {
                    if i == j && states.contains(&i) {
                        0.1
                    } else {
                        0.0
                    }
                });
            let b = SMatrix::<f64, 6, 6>::from_fn(|_, _| next());
            let r = b * b.transpose() * 0.01 + SMatrix::<f64, 6, 6>::identity() * 1e-3;
            let nu = SVector::<f64, 6>::from_fn(|_, _| next() * 0.1);
            let times_ht = |x: &SMatrix<f64, 25, 25>| times_sparse_transpose(x, &h);
            let (mut full, mut block) = (p0, p0);
            let (u1, d1) =
                kalman_update_structured(&mut full, &nu, &h, &r, f64::INFINITY, times_ht);
            let (u2, d2) =
                kalman_update_on_states(&mut block, &nu, &h, &r, f64::INFINITY, times_ht, &states);
            assert_eq!(u1, u2, "trial {trial}");
            assert!(u1.applied());
            assert_eq!(d1, d2, "trial {trial}: the corrections differ");
            for i in 0..25 {
                for j in 0..25 {
                    // Equal numbers (a zero's sign aside, which no later sum can see).
                    assert_eq!(full[(i, j)], block[(i, j)], "trial {trial}: P[{i}, {j}]");
                    if !(states.contains(&i) && states.contains(&j)) {
                        assert_eq!(block[(i, j)], 0.0);
                    }
                }
            }
        }
    }

    #[test]
    fn quantiles_match_the_tables() {
        // χ² tables: 95 % of 1 dof is 3.841, 99.9 % of 3 dof is 16.27, 2.5 % of 6 dof is 1.237.
        assert!((chi_square_quantile(1, 0.95) - 3.8415).abs() < 1e-3);
        assert!((chi_square_quantile(3, 0.999) - 16.266).abs() < 1e-2);
        assert!((chi_square_quantile(6, 0.025) - 1.2373).abs() < 1e-3);
    }

    #[test]
    fn the_update_is_the_information_form() {
        // Two formulations must agree: P⁺⁻¹ = P⁻¹ + Hᵀ R⁻¹ H and δ = P⁺ Hᵀ R⁻¹ ν.
        let p0 = Matrix3::new(2.0, 0.3, 0.1, 0.3, 1.0, -0.2, 0.1, -0.2, 0.5);
        let h = Matrix2x3::new(1.0, 0.5, 0.0, 0.0, -1.0, 2.0);
        let r = Matrix2::new(0.4, 0.1, 0.1, 0.3);
        let nu = Vector2::new(0.2, -0.7);
        let mut p = p0;
        let (outcome, delta) = kalman_update(&mut p, &nu, &h, &r, f64::INFINITY);
        assert!(outcome.applied());
        let info = p0.try_inverse().unwrap() + h.transpose() * r.try_inverse().unwrap() * h;
        let p_info = info.try_inverse().unwrap();
        assert!((p - p_info).norm() < 1e-12);
        let delta_info = p_info * h.transpose() * r.try_inverse().unwrap() * nu;
        assert!((delta - delta_info).norm() < 1e-12);
    }

    #[test]
    fn an_outlier_changes_nothing() {
        let mut p = Matrix3::identity() * 0.01;
        let h = Matrix2x3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0);
        let r = Matrix2::identity() * 0.01;
        let nu = Vector2::new(3.0, 0.0); // 21σ
        let (outcome, delta) = kalman_update(&mut p, &nu, &h, &r, chi_square_quantile(2, 0.999));
        assert!(matches!(outcome, Update::Rejected { nis } if (nis - 450.0).abs() < 1e-9));
        assert_eq!(delta, nalgebra::Vector3::zeros());
        assert_eq!(p, Matrix3::identity() * 0.01);
    }
}

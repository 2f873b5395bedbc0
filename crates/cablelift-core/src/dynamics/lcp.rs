//! A small dense linear complementarity solver for the constraint impulses and tensions.
//!
//! Finds `x ≥ 0` with `w = K x + q ≥ 0` and `xᵀw = 0` for a symmetric positive definite `K`
//! (the constraint-space inverse mass matrix), by principal pivoting with Murty's least-index
//! rule, which terminates for every P-matrix (SPD matrices are). Each pivot solves the active
//! block exactly, so a solution is exact to rounding, not to an iteration tolerance. The active
//! set of the previous step is a warm start: in steady flight the first guess is the answer.
//!
//! The factorisations are written out here rather than taken from nalgebra because each pivot
//! factors a different principal submatrix, in place, in a buffer allocated once: nalgebra's
//! `Cholesky` takes ownership of a matrix of its own, which would allocate on every pivot.

/// Why the solver stopped without a solution.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LcpFailure {
    /// An active block was not positive definite (dependent constraints).
    NotPositiveDefinite,
    /// No solution within the pivot budget (not expected for an SPD matrix).
    PivotBudget,
}

/// Buffers for systems of up to `capacity` constraints.
#[derive(Debug, Clone)]
pub struct Lcp {
    capacity: usize,
    factor: Vec<f64>,
    index: Vec<usize>,
    rhs: Vec<f64>,
    diag: Vec<f64>,
}

impl Lcp {
    #[must_use]
    pub fn with_capacity(capacity: usize) -> Self {
        Self {
            capacity,
            factor: vec![0.0; capacity * capacity],
            index: vec![0; capacity],
            rhs: vec![0.0; capacity],
            diag: vec![0.0; capacity],
        }
    }

    /// Solves the LCP for the `m × m` row-major `k`. `active` holds the warm start on entry and
    /// the active set of the solution on return; `x` receives the solution. Returns the number
    /// of pivots.
    pub fn solve(
        &mut self,
        k: &[f64],
        m: usize,
        q: &[f64],
        x: &mut [f64],
        active: &mut [bool],
    ) -> Result<usize, LcpFailure> {
        assert!(m <= self.capacity && k.len() >= m * m && q.len() >= m && x.len() >= m);
        let q_scale = q[..m].iter().fold(0.0f64, |a, v| a.max(v.abs()));
        if q_scale == 0.0 {
            x[..m].fill(0.0);
            active[..m].fill(false);
            return Ok(0);
        }
        // Murty's rule ends in finitely many pivots for an SPD matrix (2^m at worst, a few in
        // practice, none when warm-started in steady flight); the budget only stops a
        // pathological case, which the caller then reports.
        let budget = 64 * m + 64;
        for pivot in 0..budget {
            self.solve_active(k, m, q, x, active)?;
            let x_scale = x[..m].iter().fold(0.0f64, |a, v| a.max(v.abs()));
            let x_tol = 1e-12 * x_scale;
            let w_tol = 1e-12 * q_scale;
            let mut violator = None;
            for i in 0..m {
                let bad = if active[i] {
                    x[i] < -x_tol
                } else {
                    let w: f64 = q[i] + (0..m).map(|j| k[i * m + j] * x[j]).sum::<f64>();
                    w < -w_tol
                };
                if bad {
                    violator = Some(i);
                    break;
                }
            }
            match violator {
                None => {
                    for v in &mut x[..m] {
                        *v = v.max(0.0);
                    }
                    return Ok(pivot);
                }
                Some(i) => active[i] = !active[i],
            }
        }
        Err(LcpFailure::PivotBudget)
    }

    /// `x_A = −K_AA⁻¹ q_A`, `x = 0` off the active set, by `K_AA = L D Lᵀ` (unit lower `L`):
    /// one division per active row and no square root, which keeps the dependent chain of
    /// long-latency operations short for the small systems of a time step.
    fn solve_active(
        &mut self,
        k: &[f64],
        m: usize,
        q: &[f64],
        x: &mut [f64],
        active: &[bool],
    ) -> Result<(), LcpFailure> {
        let mut na = 0;
        for i in 0..m {
            x[i] = 0.0;
            if active[i] {
                self.index[na] = i;
                na += 1;
            }
        }
        let idx = &self.index[..na];
        let f = &mut self.factor[..na * na];
        let diag = &mut self.diag[..na];
        // f[r * na + c] holds L_rc for c < r and 1/D_r on the diagonal; diag holds D.
        for r in 0..na {
            let row_k = &k[idx[r] * m..idx[r] * m + m];
            let mut d = row_k[idx[r]];
            for c in 0..r {
                let mut sum = row_k[idx[c]];
                for p in 0..c {
                    sum -= f[r * na + p] * f[c * na + p] * diag[p];
                }
                // sum = L_rc D_c
                let l = sum * f[c * na + c];
                f[r * na + c] = l;
                d -= l * sum;
            }
            if d <= 0.0 || !d.is_finite() {
                return Err(LcpFailure::NotPositiveDefinite);
            }
            diag[r] = d;
            f[r * na + r] = 1.0 / d;
        }
        // L z = −q_A; z ← D⁻¹ z; Lᵀ x_A = z.
        let z = &mut self.rhs[..na];
        for r in 0..na {
            let mut sum = -q[idx[r]];
            for p in 0..r {
                sum -= f[r * na + p] * z[p];
            }
            z[r] = sum;
        }
        for r in 0..na {
            z[r] *= f[r * na + r];
        }
        for r in (0..na).rev() {
            let mut sum = z[r];
            for p in r + 1..na {
                sum -= f[p * na + r] * x[idx[p]];
            }
            x[idx[r]] = sum;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// A random SPD matrix A Aᵀ + εI and a random q.
    fn problem() -> impl Strategy<Value = (usize, Vec<f64>, Vec<f64>)> {
        (1usize..9).prop_flat_map(|m| {
            (
                Just(m),
                prop::collection::vec(-1.0f64..1.0, m * m),
                prop::collection::vec(-2.0f64..2.0, m),
            )
        })
    }

    proptest! {
        #[test]
        fn solutions_are_complementary((m, a, q) in problem(), warm in any::<u16>()) {
            let mut k = vec![0.0; m * m];
            for i in 0..m {
                for j in 0..m {
                    k[i * m + j] = (0..m).map(|p| a[i * m + p] * a[j * m + p]).sum::<f64>()
                        + if i == j { 0.1 } else { 0.0 };
                }
            }
            let mut lcp = Lcp::with_capacity(m);
            let mut x = vec![0.0; m];
            let mut active: Vec<bool> = (0..m).map(|i| warm & (1 << i) != 0).collect();
            lcp.solve(&k, m, &q, &mut x, &mut active).unwrap();
            for i in 0..m {
                let w = q[i] + (0..m).map(|j| k[i * m + j] * x[j]).sum::<f64>();
                prop_assert!(x[i] >= 0.0);
                prop_assert!(w >= -1e-10, "w[{}] = {}", i, w);
                prop_assert!((x[i] * w).abs() <= 1e-10, "x w = {}", x[i] * w);
            }
        }
    }

    #[test]
    fn an_unconstrained_problem_is_a_linear_solve() {
        // K = [[2, 1], [1, 2]], q = [−3, −3]: x = [1, 1], both active.
        let k = [2.0, 1.0, 1.0, 2.0];
        let mut x = [0.0; 2];
        let mut active = [false; 2];
        let mut lcp = Lcp::with_capacity(2);
        lcp.solve(&k, 2, &[-3.0, -3.0], &mut x, &mut active)
            .unwrap();
        assert!((x[0] - 1.0).abs() < 1e-15 && (x[1] - 1.0).abs() < 1e-15);
        assert_eq!(active, [true, true]);
        // q = [−3, 3]: the second would be negative, so x = [1.5, 0], w_2 = 4.5.
        lcp.solve(&k, 2, &[-3.0, 3.0], &mut x, &mut active).unwrap();
        assert!((x[0] - 1.5).abs() < 1e-15 && x[1] == 0.0, "{x:?}");
        assert_eq!(active, [true, false]);
    }
}

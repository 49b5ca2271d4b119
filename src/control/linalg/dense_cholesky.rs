//! Cholesky factorization H = Uᵀ U of a dense symmetric positive definite matrix and its
//! solve, for the condensed MPC Hessian (n = 4M, 100 at M = 25), which every MPC step
//! factors for its unconstrained minimizer.
//!
//! The factor U (upper triangular, U = Lᵀ) is stored row-major and computed by blocks of
//! [`BLOCK`] pivot rows: the block's rows are factored among themselves, then every later
//! row i loses Σ_p U_{k+p,i} × row k+p over the block in one pass, a contiguous loop that
//! the compiler vectorizes (four multiplies per load and store of the updated row). The
//! loops are compiled for AVX2 where the CPU has it ([`crate::simd::with_avx2`]: the same
//! operations in the same order, so the same bits on every CPU).

use nalgebra::{DMatrix, DVector};

use crate::simd::with_avx2;

/// Pivot rows per block of the factorization.
const BLOCK: usize = 4;

/// The upper-triangular factor U of H = Uᵀ U.
#[derive(Clone, Debug)]
pub struct DenseCholesky {
    n: usize,
    /// U, row-major n × n: row i holds U_ij for j ≥ i, zeros left of the diagonal.
    u: Vec<f64>,
}

impl DenseCholesky {
    /// Factors the symmetric `h` (its lower triangle is read: column i from the diagonal
    /// down is row i of the upper one); `None` when `h` is not square or not positive
    /// definite (a pivot ≤ 0 or not finite).
    pub fn factor(h: &DMatrix<f64>) -> Option<Self> {
        let mut chol = Self::zeros(h.nrows());
        chol.refactor(h).then_some(chol)
    }

    /// An n × n factor of zeros, to be filled by [`DenseCholesky::refactor`].
    pub fn zeros(n: usize) -> Self {
        Self {
            n,
            u: vec![0.0; n * n],
        }
    }

    /// Factors `h` (n × n, as [`DenseCholesky::factor`]) into this factor's memory; false
    /// when `h` has another shape or is not positive definite (the factor is then
    /// meaningless until the next successful call).
    pub fn refactor(&mut self, h: &DMatrix<f64>) -> bool {
        let n = self.n;
        if h.nrows() != n || h.ncols() != n {
            return false;
        }
        let columns = h.as_slice();
        for i in 0..n {
            self.u[i * n + i..(i + 1) * n].copy_from_slice(&columns[i * n + i..(i + 1) * n]);
        }
        factor_in_place(&mut self.u, n)
    }

    /// The lower-triangular factor L = Uᵀ of H = L Lᵀ.
    pub fn l(&self) -> DMatrix<f64> {
        DMatrix::from_column_slice(self.n, self.n, &self.u)
    }

    /// x = H⁻¹ b (forward, then backward substitution).
    pub fn solve(&self, b: &DVector<f64>) -> DVector<f64> {
        assert_eq!(b.len(), self.n, "right-hand side of the wrong length");
        let mut x = b.clone();
        solve_in_place(&self.u, self.n, x.as_mut_slice());
        x
    }
}

/// y −= a x over equal-length slices.
#[inline(always)]
fn sub_scaled(y: &mut [f64], a: f64, x: &[f64]) {
    for (y, x) in y.iter_mut().zip(x) {
        *y -= a * x;
    }
}

/// y −= (a₀ x₀ + a₁ x₁) + (a₂ x₂ + a₃ x₃) over slices of y's length.
#[inline(always)]
fn sub_scaled4(y: &mut [f64], a: [f64; BLOCK], x: [&[f64]; BLOCK]) {
    let len = y.len();
    let (x0, x1, x2, x3) = (&x[0][..len], &x[1][..len], &x[2][..len], &x[3][..len]);
    for j in 0..len {
        y[j] -= (a[0] * x0[j] + a[1] * x1[j]) + (a[2] * x2[j] + a[3] * x3[j]);
    }
}

with_avx2!(
    /// Overwrites the upper triangle of the row-major `u` (n × n, holding H's upper
    /// triangle, zeros below) with its Cholesky factor; false when a pivot is ≤ 0 or not
    /// finite.
    factor_in_place => factor_rows(u: &mut [f64], n: usize) -> bool
);

#[inline(always)]
fn factor_rows(u: &mut [f64], n: usize) -> bool {
    let mut k = 0;
    while k < n {
        let b = BLOCK.min(n - k);
        let (done, rest) = u.split_at_mut((k + b) * n);
        let panel = &mut done[k * n..];
        // The block's own rows: row k+p loses the block's earlier rows, then is scaled by
        // its pivot.
        for p in 0..b {
            let (before, row) = panel.split_at_mut(p * n);
            let row = &mut row[..n];
            for q in 0..p {
                let earlier = &before[q * n..(q + 1) * n];
                let a = earlier[k + p];
                sub_scaled(&mut row[k + p..], a, &earlier[k + p..]);
            }
            let pivot = row[k + p];
            // Also false for a NaN pivot.
            if !(pivot > 0.0 && pivot.is_finite()) {
                return false;
            }
            let d = pivot.sqrt();
            let inv = 1.0 / d;
            for v in row[k + p + 1..].iter_mut() {
                *v *= inv;
            }
            row[k + p] = d;
        }
        // Every later row i loses the block: Σ_p U_{k+p,i} (U_{k+p,i}, …, U_{k+p,n−1}).
        if b == BLOCK {
            let rows: [&[f64]; BLOCK] = std::array::from_fn(|p| &panel[p * n..(p + 1) * n]);
            for i in k + b..n {
                let target = &mut rest[(i - k - b) * n + i..(i - k - b + 1) * n];
                let a = std::array::from_fn(|p| rows[p][i]);
                sub_scaled4(target, a, rows.map(|r| &r[i..]));
            }
        }
        k += b;
    }
    true
}

with_avx2!(
    /// Overwrites `x` (holding b) with (Uᵀ U)⁻¹ b for the row-major factor `u`.
    solve_in_place => solve_rows(u: &[f64], n: usize, x: &mut [f64])
);

#[inline(always)]
fn solve_rows(u: &[f64], n: usize, x: &mut [f64]) {
    // Uᵀ y = b: y_i is final once the earlier rows have been carried into it.
    for i in 0..n {
        let row = &u[i * n..(i + 1) * n];
        x[i] /= row[i];
        let (head, tail) = x.split_at_mut(i + 1);
        sub_scaled(tail, head[i], &row[i + 1..]);
    }
    // U x = y, from the last row up.
    for i in (0..n).rev() {
        let row = &u[i * n..(i + 1) * n];
        let mut s = x[i];
        for (uij, xj) in row[i + 1..].iter().zip(&x[i + 1..]) {
            s -= uij * xj;
        }
        x[i] = s / row[i];
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// A random symmetric positive definite matrix M Mᵀ + n I.
    fn spd(n: usize, seed: u64) -> DMatrix<f64> {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let m = DMatrix::from_fn(n, n, |_, _| rng.random_range(-1.0..1.0));
        &m * m.transpose() + DMatrix::identity(n, n) * n as f64
    }

    #[test]
    fn factor_and_solve_match_nalgebra_and_the_definition() {
        // Sizes below, at and between multiples of the block.
        for (n, seed) in [(1, 0), (3, 1), (4, 2), (7, 3), (9, 9), (100, 4), (101, 5)] {
            let h = spd(n, seed);
            let ours = DenseCholesky::factor(&h).unwrap();
            let l = ours.l();
            // L Lᵀ = H and L is lower triangular.
            assert!(
                (&l * l.transpose() - &h).amax() < 1e-12 * h.amax(),
                "n = {n}"
            );
            assert_eq!(l.upper_triangle(), DMatrix::from_diagonal(&l.diagonal()));
            let reference = h.clone().cholesky().unwrap();
            assert!((&l - reference.l()).amax() < 1e-12 * l.amax(), "n = {n}");
            let b = DVector::from_fn(n, |i, _| (i as f64 * 0.7).sin());
            let x = ours.solve(&b);
            assert!((&h * &x - &b).amax() < 1e-11 * b.amax().max(1.0), "n = {n}");
            assert!((x - reference.solve(&b)).amax() < 1e-12, "n = {n}");
        }
    }

    #[test]
    fn matrices_without_a_factor_are_refused() {
        let mut h = spd(6, 7);
        h[(3, 3)] = -1.0;
        assert!(DenseCholesky::factor(&h).is_none());
        let mut h = spd(6, 8);
        h[(5, 2)] = f64::NAN;
        h[(2, 5)] = f64::NAN;
        assert!(DenseCholesky::factor(&h).is_none());
        // A failed factor can be refactored from a good matrix.
        let mut chol = DenseCholesky::zeros(6);
        assert!(!chol.refactor(&h));
        let good = spd(6, 9);
        assert!(chol.refactor(&good));
        assert!((chol.l() - DenseCholesky::factor(&good).unwrap().l()).amax() == 0.0);
        assert!(!chol.refactor(&spd(5, 1)));
        // Semidefinite: a zero pivot.
        let v = DVector::from_fn(5, |i, _| i as f64 + 1.0);
        assert!(DenseCholesky::factor(&(&v * v.transpose())).is_none());
        assert!(DenseCholesky::factor(&DMatrix::zeros(3, 4)).is_none());
    }
}

//! Small fixed-size dense matrices for the per-step linear algebra of the SDRE and the NMPC
//! model update (12 states, 4 inputs): products, transposes, an LU solve with partial
//! pivoting, on plain column-major arrays (the exponential of these is [`super::expm`]).
//!
//! Every function is `#[inline(always)]` plain arithmetic: callers put a whole solve inside
//! one [`crate::simd::with_avx2`] function, so the loops over a column vectorize with AVX2
//! where the CPU has it. No multiply and add is fused, and every sum runs in a fixed order,
//! so the AVX2 and baseline builds give the same bits.

use nalgebra::{ArrayStorage, DMatrix, SMatrix};

/// An R × C matrix stored column by column: `m[j][i]` is row i of column j (nalgebra's
/// storage order, so conversion is a copy).
pub(crate) type Mat<const R: usize, const C: usize> = [[f64; R]; C];

/// The nalgebra matrix's entries.
#[inline(always)]
pub(crate) fn from_smatrix<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> Mat<R, C> {
    m.data.0
}

/// The nalgebra matrix of `m`.
#[inline(always)]
pub(crate) fn to_smatrix<const R: usize, const C: usize>(m: &Mat<R, C>) -> SMatrix<f64, R, C> {
    SMatrix::from_data(ArrayStorage(*m))
}

/// The dynamic nalgebra matrix of a fixed-size one.
pub(crate) fn to_dmatrix<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> DMatrix<f64> {
    DMatrix::from_fn(R, C, |i, j| m[(i, j)])
}

/// The identity.
#[inline(always)]
pub(crate) fn identity<const N: usize>() -> Mat<N, N> {
    let mut m = [[0.0; N]; N];
    for (j, col) in m.iter_mut().enumerate() {
        col[j] = 1.0;
    }
    m
}

/// A B: each column of the product accumulates A's columns in order.
#[inline(always)]
pub(crate) fn mul<const R: usize, const K: usize, const C: usize>(
    a: &Mat<R, K>,
    b: &Mat<K, C>,
) -> Mat<R, C> {
    let mut out = [[0.0; R]; C];
    for (col, b_col) in out.iter_mut().zip(b) {
        for (a_col, &bk) in a.iter().zip(b_col) {
            for (o, &ak) in col.iter_mut().zip(a_col) {
                *o += ak * bk;
            }
        }
    }
    out
}

/// A A.
#[inline(always)]
pub(crate) fn square<const N: usize>(a: &Mat<N, N>) -> Mat<N, N> {
    mul(a, a)
}

/// Aᵀ.
#[inline(always)]
pub(crate) fn transpose<const R: usize, const C: usize>(a: &Mat<R, C>) -> Mat<C, R> {
    let mut out = [[0.0; C]; R];
    for (j, col) in a.iter().enumerate() {
        for (i, &v) in col.iter().enumerate() {
            out[i][j] = v;
        }
    }
    out
}

/// A + B.
#[inline(always)]
pub(crate) fn add<const R: usize, const C: usize>(a: &Mat<R, C>, b: &Mat<R, C>) -> Mat<R, C> {
    let mut out = *a;
    for (o, b) in out.as_flattened_mut().iter_mut().zip(b.as_flattened()) {
        *o += b;
    }
    out
}

/// A − B.
#[inline(always)]
pub(crate) fn sub<const R: usize, const C: usize>(a: &Mat<R, C>, b: &Mat<R, C>) -> Mat<R, C> {
    let mut out = *a;
    for (o, b) in out.as_flattened_mut().iter_mut().zip(b.as_flattened()) {
        *o -= b;
    }
    out
}

/// s A.
#[inline(always)]
pub(crate) fn scale<const R: usize, const C: usize>(a: &Mat<R, C>, s: f64) -> Mat<R, C> {
    let mut out = *a;
    for o in out.as_flattened_mut() {
        *o *= s;
    }
    out
}

/// (A + Aᵀ) / 2.
#[inline(always)]
pub(crate) fn symmetric_part<const N: usize>(a: &Mat<N, N>) -> Mat<N, N> {
    scale(&add(a, &transpose(a)), 0.5)
}

/// The Frobenius norm.
#[inline(always)]
pub(crate) fn norm<const R: usize, const C: usize>(a: &Mat<R, C>) -> f64 {
    a.as_flattened().iter().map(|v| v * v).sum::<f64>().sqrt()
}

/// An LU factorization P A = L U with partial pivoting, stored by rows.
pub(crate) struct Lu<const N: usize> {
    /// Row i of L (below the diagonal, unit diagonal implied) and U (on and above it).
    rows: [[f64; N]; N],
    /// Row i of P A is row `perm[i]` of A.
    perm: [usize; N],
}

impl<const N: usize> Lu<N> {
    /// Factors `a`; `None` when a pivot is zero or not finite (a singular or non-finite A).
    #[inline(always)]
    pub(crate) fn new(a: &Mat<N, N>) -> Option<Self> {
        let mut rows = transpose(a);
        let mut perm: [usize; N] = std::array::from_fn(|i| i);
        for k in 0..N {
            let mut p = k;
            for i in k + 1..N {
                if rows[i][k].abs() > rows[p][k].abs() {
                    p = i;
                }
            }
            let pivot = rows[p][k];
            if !(pivot.abs() > 0.0 && pivot.is_finite()) {
                return None;
            }
            rows.swap(k, p);
            perm.swap(k, p);
            let pivot_row = rows[k];
            for row in &mut rows[k + 1..] {
                let f = row[k] / pivot;
                row[k] = f;
                for (v, &u) in row[k + 1..].iter_mut().zip(&pivot_row[k + 1..]) {
                    *v -= f * u;
                }
            }
        }
        Some(Self { rows, perm })
    }

    /// X with A X = B.
    #[inline(always)]
    pub(crate) fn solve<const C: usize>(&self, b: &Mat<N, C>) -> Mat<N, C> {
        let b_rows = transpose(b);
        let mut y: [[f64; C]; N] = std::array::from_fn(|i| b_rows[self.perm[i]]);
        for i in 0..N {
            for k in 0..i {
                let (l, yk) = (self.rows[i][k], y[k]);
                for (v, &w) in y[i].iter_mut().zip(&yk) {
                    *v -= l * w;
                }
            }
        }
        for i in (0..N).rev() {
            for k in i + 1..N {
                let (u, yk) = (self.rows[i][k], y[k]);
                for (v, &w) in y[i].iter_mut().zip(&yk) {
                    *v -= u * w;
                }
            }
            let d = self.rows[i][i];
            for v in &mut y[i] {
                *v /= d;
            }
        }
        transpose(&y)
    }
}

/// Random matrices and comparisons with nalgebra, for the tests of this module and of
/// [`super::expm`].
#[cfg(test)]
pub(super) mod test_matrices {
    use super::Mat;
    use nalgebra::DMatrix;
    use rand::Rng;

    /// Entries uniform in [−1, 1).
    pub(in crate::control::linalg) fn random<const R: usize, const C: usize>(
        rng: &mut impl Rng,
    ) -> Mat<R, C> {
        std::array::from_fn(|_| std::array::from_fn(|_| rng.random_range(-1.0..1.0)))
    }

    /// The same matrix as a `DMatrix`.
    pub(in crate::control::linalg) fn dynamic<const R: usize, const C: usize>(
        m: &Mat<R, C>,
    ) -> DMatrix<f64> {
        DMatrix::from_fn(R, C, |i, j| m[j][i])
    }

    /// The largest entry-wise difference of `a` and `b`.
    pub(in crate::control::linalg) fn max_diff<const R: usize, const C: usize>(
        a: &Mat<R, C>,
        b: &DMatrix<f64>,
    ) -> f64 {
        (0..R)
            .flat_map(|i| (0..C).map(move |j| (i, j)))
            .map(|(i, j)| (a[j][i] - b[(i, j)]).abs())
            .fold(0.0, f64::max)
    }
}

#[cfg(test)]
mod tests {
    use super::test_matrices::{dynamic, max_diff, random};
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn products_transposes_and_solves_match_nalgebra() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        for _ in 0..20 {
            let a: Mat<12, 12> = random(&mut rng);
            let b: Mat<12, 4> = random(&mut rng);
            let c: Mat<4, 12> = random(&mut rng);
            assert!(max_diff(&mul(&a, &b), &(dynamic(&a) * dynamic(&b))) < 1e-14);
            assert!(max_diff(&mul(&c, &a), &(dynamic(&c) * dynamic(&a))) < 1e-14);
            assert_eq!(dynamic(&transpose(&b)), dynamic(&b).transpose());
            assert!(max_diff(&sub(&a, &a), &DMatrix::zeros(12, 12)) == 0.0);
            assert_eq!(to_smatrix(&from_smatrix(&to_smatrix(&b))), to_smatrix(&b));
            // Solve against nalgebra's LU, and check the residual A X − B itself.
            let x = Lu::new(&a).unwrap().solve(&b);
            let reference = dynamic(&a).lu().solve(&dynamic(&b)).unwrap();
            assert!(max_diff(&x, &reference) < 1e-10 * reference.norm());
            assert!(max_diff(&mul(&a, &x), &dynamic(&b)) < 1e-12);
        }
        // A singular or non-finite matrix is refused.
        let mut singular = identity::<4>();
        singular[2] = singular[1];
        assert!(Lu::new(&singular).is_none());
        let mut nan = identity::<4>();
        nan[0][0] = f64::NAN;
        assert!(Lu::new(&nan).is_none());
    }
}

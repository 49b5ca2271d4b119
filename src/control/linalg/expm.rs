//! The matrix exponential, by scaling and squaring of the Taylor series: the argument is
//! scaled by 2^−s until its 1-norm is ≤ 1/4, the series is summed until the next term is
//! below 1e-18 of the sum, and the result is squared s times. One set of parameters serves
//! both forms: [`expm`] on a dynamic matrix and [`expm_fixed`] on a fixed-size one.

use nalgebra::DMatrix;

use super::small::{add, identity, mul, norm, scale, Mat};
use crate::error::{Error, Result};

/// The exponential's parameters, shared by [`expm`] and [`expm_fixed`]: the
/// argument is scaled to a 1-norm of at most `EXPM_SCALED_NORM`, at most
/// `EXPM_MAX_SQUARINGS` squarings are accepted, and the series stops after `EXPM_TERMS`
/// terms or at a term below `EXPM_TOL` of the sum.
const EXPM_SCALED_NORM: f64 = 0.25;
const EXPM_MAX_SQUARINGS: u32 = 1000;
const EXPM_TERMS: usize = 40;
const EXPM_TOL: f64 = 1e-18;

/// Squarings that bring a matrix of 1-norm `norm1` to [`EXPM_SCALED_NORM`].
fn expm_squarings(norm1: f64) -> u32 {
    if norm1 > EXPM_SCALED_NORM {
        (norm1 / EXPM_SCALED_NORM).log2().ceil() as u32
    } else {
        0
    }
}

/// Matrix exponential of a square matrix.
pub fn expm(m: &DMatrix<f64>) -> Result<DMatrix<f64>> {
    let n = m.nrows();
    if m.ncols() != n {
        return Err(Error::InvalidParameter(format!(
            "expm: matrix must be square, got {}x{}",
            m.nrows(),
            m.ncols()
        )));
    }
    if m.iter().any(|v| !v.is_finite()) {
        return Err(Error::Numerical(
            "expm: matrix has non-finite entries".into(),
        ));
    }
    let norm1 = (0..n)
        .map(|j| m.column(j).iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max);
    let s = expm_squarings(norm1);
    if s > EXPM_MAX_SQUARINGS {
        return Err(Error::Numerical("expm: matrix norm too large".into()));
    }
    let x = m * 2f64.powi(-(s as i32));
    let mut sum = DMatrix::<f64>::identity(n, n);
    let mut term = DMatrix::<f64>::identity(n, n);
    for k in 1..EXPM_TERMS {
        term = &term * &x / k as f64;
        sum += &term;
        if term.norm() <= EXPM_TOL * sum.norm() {
            break;
        }
    }
    for _ in 0..s {
        sum = &sum * &sum;
    }
    Ok(sum)
}

/// [`expm`] of a fixed-size matrix (the same algorithm and parameters, without
/// allocation; plain arithmetic for [`crate::simd::with_avx2`] callers, see
/// [`super::small`]); `None` for a non-finite M or too large a norm.
#[inline(always)]
pub(crate) fn expm_fixed<const N: usize>(m: &Mat<N, N>) -> Option<Mat<N, N>> {
    if m.as_flattened().iter().any(|v| !v.is_finite()) {
        return None;
    }
    let norm1 = m
        .iter()
        .map(|col| col.iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max);
    let squarings = expm_squarings(norm1);
    if squarings > EXPM_MAX_SQUARINGS {
        return None;
    }
    let x = scale(m, 2f64.powi(-(squarings as i32)));
    let mut sum = identity::<N>();
    let mut term = identity::<N>();
    for k in 1..EXPM_TERMS {
        term = scale(&mul(&term, &x), 1.0 / k as f64);
        sum = add(&sum, &term);
        if norm(&term) <= EXPM_TOL * norm(&sum) {
            break;
        }
    }
    for _ in 0..squarings {
        sum = mul(&sum, &sum);
    }
    Some(sum)
}

#[cfg(test)]
mod tests {
    use super::super::small::test_matrices::{dynamic, max_diff, random};
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn exponential_matches_the_dynamic_one_and_the_closed_form() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        for scale_ in [0.01, 0.3, 3.0] {
            let m: Mat<16, 16> = scale(&random(&mut rng), scale_);
            let e = expm_fixed(&m).unwrap();
            let reference = expm(&dynamic(&m)).unwrap();
            assert!(
                max_diff(&e, &reference) < 1e-12 * reference.norm(),
                "scale {scale_}"
            );
        }
        // A rotation generator: e^(θ J) = [[cos θ, −sin θ], [sin θ, cos θ]].
        let theta: f64 = 2.5;
        let e = expm_fixed(&[[0.0, theta], [-theta, 0.0]]).unwrap();
        let (s, c) = theta.sin_cos();
        assert!((e[0][0] - c).abs() < 1e-14 && (e[0][1] - s).abs() < 1e-14);
        assert!((e[1][0] + s).abs() < 1e-14 && (e[1][1] - c).abs() < 1e-14);
        assert!(expm_fixed(&[[f64::INFINITY]]).is_none());
    }

    #[test]
    fn expm_of_rotation_generator() {
        let t = 2.7_f64;
        let m = DMatrix::from_row_slice(2, 2, &[0.0, -t, t, 0.0]);
        let e = expm(&m).unwrap();
        let exact = DMatrix::from_row_slice(2, 2, &[t.cos(), -t.sin(), t.sin(), t.cos()]);
        assert!((e - exact).amax() < 1e-14);
        let nan = DMatrix::from_element(1, 1, f64::NAN);
        assert!(expm(&nan).is_err());
    }
}

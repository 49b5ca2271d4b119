//! Zero-order-hold discretization by the matrix exponential.
//!
//! For ẋ = A x + B u with u held over a period Ts, exp([[A, B], [0, 0]] Ts) =
//! [[A_d, B_d], [0, I]]. The exponential uses scaling and squaring with a Taylor series:
//! the argument is scaled by 2^−s until its 1-norm is ≤ 1/4, the series is summed until
//! the next term is below 1e-18 of the sum, and the result is squared s times.

use nalgebra::DMatrix;

use super::small::Mat;
use crate::error::{Error, Result};
use crate::model::sdc::{Mat12, Mat12x4};
use crate::simd::with_avx2;

/// The exponential's parameters, shared with the fixed-size [`super::small::expm`]: the
/// argument is scaled to a 1-norm of at most `EXPM_SCALED_NORM`, at most
/// `EXPM_MAX_SQUARINGS` squarings are accepted, and the series stops after `EXPM_TERMS`
/// terms or at a term below `EXPM_TOL` of the sum.
pub(super) const EXPM_SCALED_NORM: f64 = 0.25;
pub(super) const EXPM_MAX_SQUARINGS: u32 = 1000;
pub(super) const EXPM_TERMS: usize = 40;
pub(super) const EXPM_TOL: f64 = 1e-18;

/// Squarings that bring a matrix of 1-norm `norm1` to [`EXPM_SCALED_NORM`].
pub(super) fn expm_squarings(norm1: f64) -> u32 {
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

/// ZOH discretization of (A, B) over `ts` seconds: returns (A_d, B_d).
pub fn zoh(a: &DMatrix<f64>, b: &DMatrix<f64>, ts: f64) -> Result<(DMatrix<f64>, DMatrix<f64>)> {
    let n = a.nrows();
    let m = b.ncols();
    if a.ncols() != n || b.nrows() != n {
        return Err(Error::InvalidParameter(format!(
            "zoh: A must be n×n and B n×m, got {}x{} and {}x{}",
            a.nrows(),
            a.ncols(),
            b.nrows(),
            b.ncols()
        )));
    }
    if !(ts.is_finite() && ts > 0.0) {
        return Err(Error::InvalidParameter(format!(
            "zoh: Ts must be positive, got {ts}"
        )));
    }
    let mut aug = DMatrix::<f64>::zeros(n + m, n + m);
    aug.view_mut((0, 0), (n, n)).copy_from(&(a * ts));
    aug.view_mut((0, n), (n, m)).copy_from(&(b * ts));
    let e = expm(&aug)?;
    Ok((
        e.view((0, 0), (n, n)).into_owned(),
        e.view((0, n), (n, m)).into_owned(),
    ))
}

/// [`zoh`] of the quadrotor's 12-state, 4-input model (A, B) over `ts` seconds, on the
/// fixed-size matrices the controllers take: the same algorithm on a 16 × 16 array
/// ([`super::small::expm`]), without allocation, equal to [`zoh`] to rounding.
pub fn zoh_quadrotor(a: &Mat12, b: &Mat12x4, ts: f64) -> Result<(Mat12, Mat12x4)> {
    if !(ts.is_finite() && ts > 0.0) {
        return Err(Error::InvalidParameter(format!(
            "zoh: Ts must be positive, got {ts}"
        )));
    }
    let mut augmented = [[0.0; 16]; 16];
    for j in 0..12 {
        for i in 0..12 {
            augmented[j][i] = a[(i, j)] * ts;
        }
    }
    for j in 0..4 {
        for i in 0..12 {
            augmented[12 + j][i] = b[(i, j)] * ts;
        }
    }
    let e = exponential_16(&augmented).ok_or_else(|| {
        Error::Numerical("expm: matrix has non-finite entries or too large a norm".into())
    })?;
    Ok((
        Mat12::from_fn(|i, j| e[j][i]),
        Mat12x4::from_fn(|i, j| e[12 + j][i]),
    ))
}

with_avx2!(
    /// e^M of a 16 × 16 matrix (column-major).
    exponential_16 => small_expm_16(m: &Mat<16, 16>) -> Option<Mat<16, 16>>
);

#[inline(always)]
fn small_expm_16(m: &Mat<16, 16>) -> Option<Mat<16, 16>> {
    super::small::expm(m)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::test_support::{fixture_matrix, lqr_fixture};

    #[test]
    fn fixed_size_zoh_equals_the_dynamic_one() {
        let params = crate::model::QuadParams::default();
        let mut x = crate::model::State::zeros();
        for k in 0..12 {
            x[k] = 0.1 * (k as f64 + 1.0) * if k % 2 == 0 { 1.0 } else { -1.0 };
        }
        let (a, b) = crate::model::sdc::sdc_matrices(&params, &x);
        for ts in [0.01, 0.3] {
            let (ad, bd) = zoh_quadrotor(&a, &b, ts).unwrap();
            let (ad_ref, bd_ref) = zoh(
                &DMatrix::from_fn(12, 12, |i, j| a[(i, j)]),
                &DMatrix::from_fn(12, 4, |i, j| b[(i, j)]),
                ts,
            )
            .unwrap();
            let ad_err = (0..144)
                .map(|i| (ad[i] - ad_ref[i]).abs())
                .fold(0.0, f64::max);
            let bd_err = (0..48)
                .map(|i| (bd[i] - bd_ref[i]).abs())
                .fold(0.0, f64::max);
            // Rounding of the 16 × 16 exponential, whose norm is about ‖A_d‖.
            assert!(
                ad_err.max(bd_err) <= 1e-14 * ad_ref.norm(),
                "ts {ts}: {ad_err} {bd_err}"
            );
        }
        assert!(zoh_quadrotor(&(a * f64::NAN), &b, 0.01).is_err());
        assert!(zoh_quadrotor(&a, &b, 0.0).is_err());
    }

    #[test]
    fn zoh_matches_fixture() {
        let fx = lqr_fixture();
        let (ad, bd) = zoh(
            &fixture_matrix(&fx["A_c"]),
            &fixture_matrix(&fx["B_c"]),
            0.01,
        )
        .unwrap();
        let ad_ref = fixture_matrix(&fx["A_d"]);
        let bd_ref = fixture_matrix(&fx["B_d"]);
        assert!((&ad - &ad_ref).amax() < 1e-12, "{}", (&ad - &ad_ref).amax());
        assert!((&bd - &bd_ref).amax() < 1e-12, "{}", (&bd - &bd_ref).amax());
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

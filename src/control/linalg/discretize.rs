//! Zero-order-hold discretization by the matrix exponential.
//!
//! For ẋ = A x + B u with u held over a period Ts, exp([[A, B], [0, 0]] Ts) =
//! [[A_d, B_d], [0, I]], the exponential of [`super::expm`].

use nalgebra::DMatrix;

use super::expm::{expm, expm_fixed};
use super::small::Mat;
use crate::error::{Error, Result};
use crate::model::sdc::{Mat12, Mat12x4};
use crate::simd::with_avx2;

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
/// ([`super::expm::expm_fixed`]), without allocation, equal to [`zoh`] to rounding.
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
    expm_fixed(m)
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
}

//! Zero-order-hold discretization by the matrix exponential.
//!
//! For ẋ = A x + B u with u held over a period Ts, exp([[A, B], [0, 0]] Ts) =
//! [[A_d, B_d], [0, I]]. The exponential uses scaling and squaring with a Taylor series:
//! the argument is scaled by 2^−s until its 1-norm is ≤ 1/4, the series is summed until
//! the next term is below 1e-18 of the sum, and the result is squared s times.

use nalgebra::DMatrix;

use crate::error::{Error, Result};
use crate::model::sdc::{Mat12, Mat12x4};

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
    let mut s = 0u32;
    if norm1 > 0.25 {
        s = (norm1 / 0.25).log2().ceil() as u32;
    }
    if s > 1000 {
        return Err(Error::Numerical("expm: matrix norm too large".into()));
    }
    let x = m * 2f64.powi(-(s as i32));
    let mut sum = DMatrix::<f64>::identity(n, n);
    let mut term = DMatrix::<f64>::identity(n, n);
    for k in 1..40 {
        term = &term * &x / k as f64;
        sum += &term;
        if term.norm() <= 1e-18 * sum.norm() {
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
/// fixed-size matrices the controllers' QP takes.
pub fn zoh_quadrotor(a: &Mat12, b: &Mat12x4, ts: f64) -> Result<(Mat12, Mat12x4)> {
    let (ad, bd) = zoh(
        &DMatrix::from_fn(12, 12, |i, j| a[(i, j)]),
        &DMatrix::from_fn(12, 4, |i, j| b[(i, j)]),
        ts,
    )?;
    Ok((
        Mat12::from_fn(|i, j| ad[(i, j)]),
        Mat12x4::from_fn(|i, j| bd[(i, j)]),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::test_support::{fixture_matrix, lqr_fixture};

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

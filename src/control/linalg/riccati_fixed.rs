//! The DARE and LQR gain of the quadrotor model (4 inputs; 12 states, or 16 with the rotor
//! thrusts of a lagging motor model) on fixed-size arrays, which the SDRE solves at every
//! control step.
//!
//! The algorithm is [`super::riccati`]'s, step for step: structured doubling to a relative
//! change ≤ 1e-13, one Newton (Hewer) polish kept only when it lowers the residual, and the
//! check that A − B K is stable. Only the arithmetic differs: [`super::small`]'s loops,
//! the whole solve compiled once for AVX2 where the CPU has it (same bits as the baseline
//! build), with no allocation and no nalgebra call inside (the SDRE's step: 61 µs against
//! 107 µs on nalgebra's fixed-size matrices, `cargo bench --bench controllers -- act/sdre`).
//! The two agree to rounding (tested).

use nalgebra::SMatrix;

use super::riccati::{doubling_converged, failure, polished, squares_to_zero, MAX_DOUBLING};
use super::small::{
    add, from_smatrix, identity, mul, norm, square, sub, symmetric_part, to_smatrix, transpose, Lu,
    Mat,
};
use crate::error::Result;
use crate::simd::with_avx2;

/// Inputs (rotor thrusts).
const M: usize = 4;

/// The LQR gain K (4 × 12) and the stabilizing DARE solution P (12 × 12) of the discrete
/// model (`a`, `b`) with weights `q` (symmetric positive semidefinite) and `r` (symmetric
/// positive definite): u = −K x minimizes Σ x'Qx + u'Ru. The errors are those of
/// [`super::dare`] (non-finite input, singular R, no stabilizing solution).
pub fn lqr_quadrotor(
    a: &SMatrix<f64, 12, 12>,
    b: &SMatrix<f64, 12, M>,
    q: &SMatrix<f64, 12, 12>,
    r: &SMatrix<f64, M, M>,
) -> Result<(SMatrix<f64, M, 12>, SMatrix<f64, 12, 12>)> {
    lqr_fixed(a, b, q, r)
}

/// [`lqr_quadrotor`] for a model of `N` states (the 16-state model with rotor thrusts).
pub fn lqr_fixed<const N: usize>(
    a: &SMatrix<f64, N, N>,
    b: &SMatrix<f64, N, M>,
    q: &SMatrix<f64, N, N>,
    r: &SMatrix<f64, M, M>,
) -> Result<(SMatrix<f64, M, N>, SMatrix<f64, N, N>)> {
    let (k, p) = solve(
        &from_smatrix(a),
        &from_smatrix(b),
        &from_smatrix(q),
        &from_smatrix(r),
    )?;
    Ok((to_smatrix(&k), to_smatrix(&p)))
}

with_avx2!(
    /// (K, P) of [`lqr_quadrotor`] on column-major arrays.
    solve<const N: usize> => lqr(a: &Mat<N, N>, b: &Mat<N, M>, q: &Mat<N, N>, r: &Mat<M, M>) -> Result<(Mat<M, N>, Mat<N, N>)>
);

#[inline(always)]
fn lqr<const N: usize>(
    a: &Mat<N, N>,
    b: &Mat<N, M>,
    q: &Mat<N, N>,
    r: &Mat<M, M>,
) -> Result<(Mat<M, N>, Mat<N, N>)> {
    let finite = |m: &[f64]| m.iter().all(|v| v.is_finite());
    for (name, ok) in [
        ("A", finite(a.as_flattened())),
        ("B", finite(b.as_flattened())),
        ("Q", finite(q.as_flattened())),
        ("R", finite(r.as_flattened())),
    ] {
        if !ok {
            return Err(failure::non_finite(name));
        }
    }
    let hk = doubling(a, b, q, r)?;
    let p = polished(
        hk,
        norm(&hk),
        |p| norm(&residual(a, b, q, r, p)),
        |p| hewer_step(a, b, q, r, p),
    );
    let k = gain(a, b, r, &p).ok_or_else(failure::singular_gain)?;
    if !is_schur(&sub(a, &mul(b, &k))) {
        return Err(failure::not_stabilizing());
    }
    Ok((k, p))
}

/// The structured doubling iteration from A, B, Q, R: its converged iterate H_k, the
/// unpolished stabilizing DARE solution P.
#[inline(always)]
fn doubling<const N: usize>(
    a: &Mat<N, N>,
    b: &Mat<N, M>,
    q: &Mat<N, N>,
    r: &Mat<M, M>,
) -> Result<Mat<N, N>> {
    let r_inv_bt = Lu::new(r)
        .ok_or_else(failure::singular_r)?
        .solve(&transpose(b));
    let mut gk = symmetric_part(&mul(b, &r_inv_bt));
    let mut hk = symmetric_part(q);
    let mut ak = *a;
    let eye = identity::<N>();
    let mut converged = false;
    for _ in 0..MAX_DOUBLING {
        let lu = Lu::new(&add(&eye, &mul(&gk, &hk))).ok_or_else(failure::singular_doubling_step)?;
        let wa = lu.solve(&ak);
        let wg = lu.solve(&gk);
        let at = transpose(&ak);
        let h_next = add(&hk, &mul(&mul(&at, &hk), &wa));
        let g_next = add(&gk, &mul(&mul(&ak, &wg), &at));
        let a_next = mul(&ak, &wa);
        let dh = norm(&sub(&h_next, &hk));
        let hn = norm(&h_next);
        if !hn.is_finite() || !norm(&g_next).is_finite() {
            return Err(failure::diverged());
        }
        hk = symmetric_part(&h_next);
        gk = symmetric_part(&g_next);
        ak = a_next;
        if doubling_converged(dh, hn) {
            converged = true;
            break;
        }
    }
    if !converged {
        return Err(failure::not_converged());
    }
    Ok(hk)
}

/// (B'PB + R) and B'PA at `p`.
#[inline(always)]
fn gain_terms<const N: usize>(
    a: &Mat<N, N>,
    b: &Mat<N, M>,
    r: &Mat<M, M>,
    p: &Mat<N, N>,
) -> (Mat<M, M>, Mat<M, N>) {
    let pb = mul(p, b);
    let s = add(r, &mul(&transpose(b), &pb));
    (s, mul(&transpose(&pb), a))
}

/// K = (B'PB + R)⁻¹ B'PA; `None` when B'PB + R is singular.
#[inline(always)]
fn gain<const N: usize>(
    a: &Mat<N, N>,
    b: &Mat<N, M>,
    r: &Mat<M, M>,
    p: &Mat<N, N>,
) -> Option<Mat<M, N>> {
    let (s, bpa) = gain_terms(a, b, r, p);
    Some(Lu::new(&s)?.solve(&bpa))
}

/// A'PA − P − A'PB(B'PB + R)⁻¹B'PA + Q (NaN where B'PB + R is singular).
#[inline(always)]
fn residual<const N: usize>(
    a: &Mat<N, N>,
    b: &Mat<N, M>,
    q: &Mat<N, N>,
    r: &Mat<M, M>,
    p: &Mat<N, N>,
) -> Mat<N, N> {
    let (s, bpa) = gain_terms(a, b, r, p);
    let k = Lu::new(&s).map_or([[f64::NAN; M]; N], |lu| lu.solve(&bpa));
    let apa = mul(&mul(&transpose(a), p), a);
    add(&sub(&sub(&apa, p), &mul(&transpose(&bpa), &k)), q)
}

/// One Hewer step: P₁ solves P₁ = Acl' P₁ Acl + Q + K'RK (Smith doubling), K the gain of `p`.
#[inline(always)]
fn hewer_step<const N: usize>(
    a: &Mat<N, N>,
    b: &Mat<N, M>,
    q: &Mat<N, N>,
    r: &Mat<M, M>,
    p: &Mat<N, N>,
) -> Option<Mat<N, N>> {
    let k = gain(a, b, r, p)?;
    let mut ak = sub(a, &mul(b, &k));
    let mut x = add(q, &mul(&mul(&transpose(&k), r), &k));
    for _ in 0..MAX_DOUBLING {
        let dx = mul(&mul(&transpose(&ak), &x), &ak);
        let done = norm(&dx) <= 1e-17 * norm(&x);
        x = add(&x, &dx);
        ak = mul(&ak, &ak);
        if !norm(&x).is_finite() {
            return None;
        }
        if done {
            return Some(symmetric_part(&x));
        }
    }
    None
}

/// Whether every eigenvalue of `m` lies strictly inside the unit circle (‖M^(2^j)‖ → 0).
#[inline(always)]
fn is_schur<const N: usize>(m: &Mat<N, N>) -> bool {
    squares_to_zero(*m, norm, square)
}

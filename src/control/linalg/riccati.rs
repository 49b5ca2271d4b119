//! Discrete algebraic Riccati equation (thesis eq. 4.5) and the LQR gain (eq. 4.6).
//!
//! [`dare`] solves A'PA − P − A'PB(B'PB + R)⁻¹B'PA + Q = 0 for the stabilizing P with the
//! structured doubling algorithm (SDA): with G = B R⁻¹ B' and H = Q,
//!
//! ```text
//! W_k     = I + G_k H_k
//! A_{k+1} = A_k W_k⁻¹ A_k
//! G_{k+1} = G_k + A_k W_k⁻¹ G_k A_k'
//! H_{k+1} = H_k + A_k' H_k W_k⁻¹ A_k
//! ```
//!
//! H_k converges quadratically to P when (A, B) is stabilizable and (A, Q^½) detectable.
//! The iteration stops at a relative change ≤ 1e-13; one Newton (Hewer) step then polishes
//! the result when it lowers the residual.
//!
//! Every function is generic over nalgebra's dimensions; the Python binding calls them with
//! `DMatrix` of any size. The SDRE's per-step solve of the 12-state, 4-input model is
//! [`super::riccati_fixed`], the same algorithm on fixed-size arrays.

use nalgebra::allocator::Allocator;
use nalgebra::{DMatrix, DefaultAllocator, Dim, DimMin, OMatrix};

use crate::error::{Error, Result};

/// An n×n matrix (`D` = n).
type Square<D> = OMatrix<f64, D, D>;
/// An n×m matrix (`D` = n states, `M` = m inputs).
type Tall<D, M> = OMatrix<f64, D, M>;
/// An m×n matrix (`M` = m inputs, `D` = n states), such as the gain K.
type Wide<M, D> = OMatrix<f64, M, D>;

/// Maximum number of doubling steps; quadratic convergence needs far fewer (about
/// log2(1/(1 − ρ)) + 6 for a closed-loop spectral radius ρ).
pub(super) const MAX_DOUBLING: usize = 80;
/// Relative convergence tolerance of the doubling iteration.
const TOL: f64 = 1e-13;

/// The failures both Riccati solves ([`dare`] and [`super::riccati_fixed`]) report, worded once.
pub(super) mod failure {
    use crate::error::Error;

    pub(in crate::control) fn non_finite(name: &str) -> Error {
        Error::InvalidParameter(format!("dare: {name} has non-finite entries"))
    }
    pub(in crate::control) fn singular_r() -> Error {
        Error::Numerical("dare: R is singular; it must be positive definite".into())
    }
    pub(in crate::control) fn singular_doubling_step() -> Error {
        Error::Numerical("dare: doubling step hit a singular I + G H".into())
    }
    pub(in crate::control) fn diverged() -> Error {
        Error::Numerical(
            "dare: doubling iteration diverged; (A, B) is probably not stabilizable or (A, Q) not detectable".into(),
        )
    }
    pub(in crate::control) fn not_converged() -> Error {
        Error::Numerical(format!(
            "dare: doubling iteration did not converge in {} steps; (A, B) is probably not stabilizable or (A, Q) not detectable",
            super::MAX_DOUBLING
        ))
    }
    pub(in crate::control) fn singular_gain() -> Error {
        Error::Numerical("lqr: B'PB + R is singular".into())
    }
    pub(in crate::control) fn not_stabilizing() -> Error {
        Error::Numerical(
            "dare: the solution does not stabilize A − B K; (A, B) is not stabilizable".into(),
        )
    }
}

/// Whether the doubling iteration has converged: H changed by at most [`TOL`] of its norm.
pub(super) fn doubling_converged(change: f64, norm: f64) -> bool {
    change <= TOL * norm.max(f64::MIN_POSITIVE)
}

/// The Newton (Hewer) polish of a doubling solution `p` (Frobenius norm `p_norm`): tried
/// only when p's residual norm exceeds 1e-14 of `p_norm`, and kept only when it lowers it.
pub(super) fn polished<P>(
    p: P,
    p_norm: f64,
    residual_norm: impl Fn(&P) -> f64,
    hewer_step: impl FnOnce(&P) -> Option<P>,
) -> P {
    let res0 = residual_norm(&p);
    if res0 > 1e-14 * p_norm {
        if let Some(p1) = hewer_step(&p) {
            let res1 = residual_norm(&p1);
            if res1.is_finite() && res1 < res0 {
                return p1;
            }
        }
    }
    p
}

fn check_dims(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> Result<()> {
    let n = a.nrows();
    let m = b.ncols();
    if n == 0 || a.ncols() != n {
        return Err(Error::InvalidParameter(format!(
            "dare: A must be square and non-empty, got {}x{}",
            a.nrows(),
            a.ncols()
        )));
    }
    if b.nrows() != n || m == 0 {
        return Err(Error::InvalidParameter(format!(
            "dare: B must be {n}xm with m ≥ 1, got {}x{}",
            b.nrows(),
            b.ncols()
        )));
    }
    if q.shape() != (n, n) {
        return Err(Error::InvalidParameter(format!(
            "dare: Q must be {n}x{n}, got {}x{}",
            q.nrows(),
            q.ncols()
        )));
    }
    if r.shape() != (m, m) {
        return Err(Error::InvalidParameter(format!(
            "dare: R must be {m}x{m}, got {}x{}",
            r.nrows(),
            r.ncols()
        )));
    }
    Ok(())
}

fn check_finite<D: Dim, M: Dim>(
    a: &Square<D>,
    b: &Tall<D, M>,
    q: &Square<D>,
    r: &Square<M>,
) -> Result<()>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D, M> + Allocator<M, M>,
{
    let finite = |v: &f64| v.is_finite();
    for (name, ok) in [
        ("A", a.iter().all(finite)),
        ("B", b.iter().all(finite)),
        ("Q", q.iter().all(finite)),
        ("R", r.iter().all(finite)),
    ] {
        if !ok {
            return Err(failure::non_finite(name));
        }
    }
    Ok(())
}

/// Residual A'PA − P − A'PB(B'PB + R)⁻¹B'PA + Q of the DARE at `p`.
pub fn dare_residual<D, M>(
    a: &Square<D>,
    b: &Tall<D, M>,
    q: &Square<D>,
    r: &Square<M>,
    p: &Square<D>,
) -> Square<D>
where
    D: Dim,
    M: DimMin<M, Output = M>,
    DefaultAllocator:
        Allocator<D, D> + Allocator<D, M> + Allocator<M, D> + Allocator<M, M> + Allocator<M>,
{
    let (bpa, k) = gain_terms(a, b, r, p);
    let k = k.unwrap_or_else(|| {
        OMatrix::from_element_generic(b.shape_generic().1, a.shape_generic().1, f64::NAN)
    });
    a.transpose() * p * a - p - bpa.transpose() * k + q
}

/// Solves the discrete algebraic Riccati equation for the stabilizing solution P.
///
/// `a` is n×n, `b` n×m, `q` n×n symmetric positive semidefinite, `r` m×m symmetric
/// positive definite. Returns [`Error::InvalidParameter`] for mismatched shapes or
/// non-finite entries and [`Error::Numerical`] when R is singular, the doubling
/// iteration diverges or stalls (typically an unstabilizable (A, B) or undetectable
/// (A, Q) pair), or the result does not stabilize the closed loop.
pub fn dare(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> Result<DMatrix<f64>> {
    check_dims(a, b, q, r)?;
    dare_sized(a, b, q, r)
}

/// [`dare`] for matrices whose shapes their types fix (e.g. `SMatrix<f64, 12, 12>`).
pub fn dare_sized<D, M>(
    a: &Square<D>,
    b: &Tall<D, M>,
    q: &Square<D>,
    r: &Square<M>,
) -> Result<Square<D>>
where
    D: DimMin<D, Output = D>,
    M: DimMin<M, Output = M>,
    DefaultAllocator: Allocator<D, D>
        + Allocator<D, M>
        + Allocator<M, D>
        + Allocator<M, M>
        + Allocator<D>
        + Allocator<M>,
{
    check_finite(a, b, q, r)?;
    let hk = doubling(a, b, q, r)?;
    // Newton (Hewer) polish: solve the Stein equation of the current gain by one more
    // doubling (Smith) sweep; accept only if it lowers the residual.
    let p_norm = hk.norm();
    let p = polished(
        hk,
        p_norm,
        |p| dare_residual(a, b, q, r, p).norm(),
        |p| hewer_step(a, b, q, r, p),
    );
    // Stabilizing check: spectral radius of A − BK below 1 (via ‖(A − BK)^2^j‖ decay).
    let k = gain_from_p(a, b, r, &p)?;
    let acl = a - b * &k;
    if !is_schur(&acl) {
        return Err(failure::not_stabilizing());
    }
    Ok(p)
}

/// The doubling iteration of the DARE from A, B, Q, R (the shapes of [`dare_sized`]):
/// its converged iterate H_k, the unpolished stabilizing solution P.
fn doubling<D, M>(a: &Square<D>, b: &Tall<D, M>, q: &Square<D>, r: &Square<M>) -> Result<Square<D>>
where
    D: DimMin<D, Output = D>,
    M: DimMin<M, Output = M>,
    DefaultAllocator: Allocator<D, D>
        + Allocator<D, M>
        + Allocator<M, D>
        + Allocator<M, M>
        + Allocator<D>
        + Allocator<M>,
{
    let (n, _) = a.shape_generic();
    let r_inv_bt = r
        .clone()
        .lu()
        .solve(&b.transpose())
        .ok_or_else(failure::singular_r)?;
    let mut ak = a.clone();
    let mut gk = b * r_inv_bt;
    gk = (&gk + gk.transpose()) * 0.5;
    let mut hk = (q + q.transpose()) * 0.5;
    let eye = Square::<D>::identity_generic(n, n);
    let mut converged = false;
    for _ in 0..MAX_DOUBLING {
        let w = &eye + &gk * &hk;
        let lu = w.lu();
        let wa = lu.solve(&ak).ok_or_else(failure::singular_doubling_step)?;
        let wg = lu.solve(&gk).ok_or_else(failure::singular_doubling_step)?;
        let at = ak.transpose();
        let h_next = &hk + &at * &hk * &wa;
        let g_next = &gk + &ak * wg * &at;
        let a_next = &ak * &wa;
        let dh = (&h_next - &hk).norm();
        let hn = h_next.norm();
        if !hn.is_finite() || !g_next.norm().is_finite() {
            return Err(failure::diverged());
        }
        hk = (&h_next + h_next.transpose()) * 0.5;
        gk = (&g_next + g_next.transpose()) * 0.5;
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

/// One Hewer step: P₁ solves P₁ = Acl' P₁ Acl + Q + K'RK with K the gain of `p`.
fn hewer_step<D, M>(
    a: &Square<D>,
    b: &Tall<D, M>,
    q: &Square<D>,
    r: &Square<M>,
    p: &Square<D>,
) -> Option<Square<D>>
where
    D: Dim,
    M: DimMin<M, Output = M>,
    DefaultAllocator:
        Allocator<D, D> + Allocator<D, M> + Allocator<M, D> + Allocator<M, M> + Allocator<M>,
{
    let k = gain_from_p(a, b, r, p).ok()?;
    let acl = a - b * &k;
    let c = q + k.transpose() * r * &k;
    // Smith doubling for X = Acl' X Acl + C.
    let mut x = c;
    let mut ak = acl;
    for _ in 0..MAX_DOUBLING {
        let dx = ak.transpose() * &x * &ak;
        let done = dx.norm() <= 1e-17 * x.norm();
        x += dx;
        ak = &ak * &ak;
        if !x.norm().is_finite() {
            return None;
        }
        if done {
            return Some((&x + x.transpose()) * 0.5);
        }
    }
    None
}

fn gain_from_p<D, M>(
    a: &Square<D>,
    b: &Tall<D, M>,
    r: &Square<M>,
    p: &Square<D>,
) -> Result<OMatrix<f64, M, D>>
where
    D: Dim,
    M: DimMin<M, Output = M>,
    DefaultAllocator:
        Allocator<D, D> + Allocator<D, M> + Allocator<M, D> + Allocator<M, M> + Allocator<M>,
{
    gain_terms(a, b, r, p).1.ok_or_else(failure::singular_gain)
}

/// B'PA and the gain K = (B'PB + R)⁻¹ B'PA at `p` (`None` when B'PB + R is singular).
fn gain_terms<D, M>(
    a: &Square<D>,
    b: &Tall<D, M>,
    r: &Square<M>,
    p: &Square<D>,
) -> (Wide<M, D>, Option<Wide<M, D>>)
where
    D: Dim,
    M: DimMin<M, Output = M>,
    DefaultAllocator:
        Allocator<D, D> + Allocator<D, M> + Allocator<M, D> + Allocator<M, M> + Allocator<M>,
{
    let pb = p * b;
    let s = r + b.transpose() * &pb;
    let bpa = pb.transpose() * a;
    let k = s.lu().solve(&bpa);
    (bpa, k)
}

/// Whether every eigenvalue of `m` lies strictly inside the unit circle, decided by
/// repeated squaring (‖M^(2^j)‖ → 0 iff ρ(M) < 1).
pub fn is_schur<D: Dim>(m: &Square<D>) -> bool
where
    DefaultAllocator: Allocator<D, D>,
{
    squares_to_zero(m.clone(), |x| x.norm(), |x| x * x)
}

/// The test of [`is_schur`] for a matrix `m` of any form, given its Frobenius `norm` and its
/// `square`: true once ‖M^(2^j)‖ < 1e-3, false once it is not finite or above 1e150, or
/// after 40 squarings.
#[inline(always)]
pub(super) fn squares_to_zero<X>(m: X, norm: impl Fn(&X) -> f64, square: impl Fn(&X) -> X) -> bool {
    let mut x = m;
    for _ in 0..40 {
        let nrm = norm(&x);
        if !nrm.is_finite() || nrm > 1e150 {
            return false;
        }
        if nrm < 1e-3 {
            return true;
        }
        x = square(&x);
    }
    false
}

/// Discrete LQR gain K = (B'PB + R)⁻¹ B'PA with P from [`dare`]; the control law is
/// u = −K x. Returns (K, P).
pub fn lqr(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> Result<(DMatrix<f64>, DMatrix<f64>)> {
    check_dims(a, b, q, r)?;
    lqr_sized(a, b, q, r)
}

/// [`lqr`] for matrices whose shapes their types fix.
pub fn lqr_sized<D, M>(
    a: &Square<D>,
    b: &Tall<D, M>,
    q: &Square<D>,
    r: &Square<M>,
) -> Result<(OMatrix<f64, M, D>, Square<D>)>
where
    D: DimMin<D, Output = D>,
    M: DimMin<M, Output = M>,
    DefaultAllocator: Allocator<D, D>
        + Allocator<D, M>
        + Allocator<M, D>
        + Allocator<M, M>
        + Allocator<D>
        + Allocator<M>,
{
    let p = dare_sized(a, b, q, r)?;
    let k = gain_from_p(a, b, r, &p)?;
    Ok((k, p))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::test_support::{fixture_matrix, lqr_fixture};
    use rand::{Rng, SeedableRng};

    #[test]
    fn hover_fixture_p_and_k() {
        let fx = lqr_fixture();
        let a = fixture_matrix(&fx["A_d"]);
        let b = fixture_matrix(&fx["B_d"]);
        let q = fixture_matrix(&fx["Q"]);
        let r = fixture_matrix(&fx["R"]);
        let p_ref = fixture_matrix(&fx["P"]);
        let k_ref = fixture_matrix(&fx["K"]);
        let (k, p) = lqr(&a, &b, &q, &r).unwrap();
        assert!(
            (&p - &p_ref).norm() <= 1e-9 * p_ref.norm(),
            "P rel err {}",
            (&p - &p_ref).norm() / p_ref.norm()
        );
        assert!(
            (&k - &k_ref).norm() <= 1e-9 * k_ref.norm(),
            "K rel err {}",
            (&k - &k_ref).norm() / k_ref.norm()
        );
        assert!(dare_residual(&a, &b, &q, &r, &p).norm() < 1e-9);
    }

    #[test]
    fn fixed_size_solve_equals_the_dynamic_one() {
        // The SDRE's fixed-size solve and the binding's DMatrix one run the same algorithm
        // with differently ordered sums: equal to rounding, on the hover fixture and on
        // state-dependent models of the SDRE along a flight.
        use super::super::riccati_fixed::lqr_quadrotor;
        use nalgebra::SMatrix;
        let fx = lqr_fixture();
        let (q, r) = (fixture_matrix(&fx["Q"]), fixture_matrix(&fx["R"]));
        let q12 = SMatrix::<f64, 12, 12>::from_fn(|i, j| q[(i, j)]);
        let r4 = SMatrix::<f64, 4, 4>::from_fn(|i, j| r[(i, j)]);
        let params = crate::model::QuadParams::default();
        let mut models = vec![(fixture_matrix(&fx["A_d"]), fixture_matrix(&fx["B_d"]))];
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        for _ in 0..10 {
            let x = crate::model::State::from_fn(|i, _| match i {
                3 | 4 => rng.random_range(-0.6..0.6),
                5 => rng.random_range(-3.0..3.0),
                _ => rng.random_range(-2.0..2.0),
            });
            let (a, b) = crate::model::sdc::sdc_matrices(&params, &x);
            let (ad, bd) = super::super::discretize::zoh_quadrotor(&a, &b, params.dt).unwrap();
            models.push((
                super::super::small::to_dmatrix(&ad),
                super::super::small::to_dmatrix(&bd),
            ));
        }
        for (a, b) in &models {
            let (k, p) = lqr(a, b, &q, &r).unwrap();
            let a12 = SMatrix::<f64, 12, 12>::from_fn(|i, j| a[(i, j)]);
            let b4 = SMatrix::<f64, 12, 4>::from_fn(|i, j| b[(i, j)]);
            let (k_s, p_s) = lqr_quadrotor(&a12, &b4, &q12, &r4).unwrap();
            let p_err = (0..144).map(|i| (p_s[i] - p[i]).abs()).fold(0.0, f64::max);
            let k_err = (0..48).map(|i| (k_s[i] - k[i]).abs()).fold(0.0, f64::max);
            assert!(p_err <= 1e-10 * p.norm(), "P differs by {p_err}");
            assert!(k_err <= 1e-10 * k.norm(), "K differs by {k_err}");
            assert!(
                dare_residual(a, b, &q, &r, &super::super::small::to_dmatrix(&p_s)).norm() < 1e-9
            );
        }
        let (a12, b4) = (
            SMatrix::<f64, 12, 12>::from_fn(|i, j| models[0].0[(i, j)]),
            SMatrix::<f64, 12, 4>::from_fn(|i, j| models[0].1[(i, j)]),
        );
        assert!(matches!(
            lqr_quadrotor(&a12, &(b4 * f64::NAN), &q12, &r4),
            Err(Error::InvalidParameter(_))
        ));
        assert!(matches!(
            lqr_quadrotor(&a12, &b4, &q12, &SMatrix::zeros()),
            Err(Error::Numerical(_))
        ));
        // An unreachable unstable mode: no stabilizing solution.
        let mut unstable = a12;
        unstable.row_mut(0).fill(0.0);
        unstable.column_mut(0).fill(0.0);
        unstable[(0, 0)] = 1.5;
        let mut b_cut = b4;
        b_cut.row_mut(0).fill(0.0);
        assert!(matches!(
            lqr_quadrotor(&unstable, &b_cut, &q12, &r4),
            Err(Error::Numerical(_))
        ));
    }

    #[test]
    fn scalar_closed_form() {
        // a² p − p − a² p² b² /(b² p + r) + q = 0  ⇒  b² p² + (r − a² r − q b²) p − q r = 0.
        for &(a, b, q, r) in &[
            (1.2_f64, 0.5_f64, 1.0_f64, 2.0_f64),
            (0.5, 1.0, 3.0, 0.1),
            (-2.0, 0.3, 0.7, 0.4),
        ] {
            let bb = b * b;
            let c1 = r - a * a * r - q * bb;
            let p_exact = (-c1 + (c1 * c1 + 4.0 * bb * q * r).sqrt()) / (2.0 * bb);
            let p = dare(
                &DMatrix::from_element(1, 1, a),
                &DMatrix::from_element(1, 1, b),
                &DMatrix::from_element(1, 1, q),
                &DMatrix::from_element(1, 1, r),
            )
            .unwrap()[(0, 0)];
            assert!((p - p_exact).abs() <= 1e-12 * p_exact, "{p} vs {p_exact}");
        }
    }

    #[test]
    fn random_stabilizable_systems() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        for trial in 0..40 {
            let n = 2 + trial % 7;
            let m = 1 + trial % 3;
            let a = DMatrix::from_fn(n, n, |_, _| rng.random_range(-1.0..1.0) * 0.9);
            let b = DMatrix::from_fn(n, m, |_, _| rng.random_range(-1.0..1.0));
            let l = DMatrix::from_fn(n, n, |_, _| rng.random_range(-1.0..1.0));
            let q = &l * l.transpose() + DMatrix::identity(n, n) * 0.1;
            let r = DMatrix::identity(m, m) * rng.random_range(0.01..2.0);
            let (k, p) = lqr(&a, &b, &q, &r).unwrap();
            let res = dare_residual(&a, &b, &q, &r, &p).norm();
            assert!(
                res <= 1e-10 * p.norm().max(1.0),
                "trial {trial}: residual {res}"
            );
            assert!(
                is_schur(&(&a - &b * &k)),
                "trial {trial}: closed loop unstable"
            );
            // P symmetric positive definite.
            assert!(p.clone().cholesky().is_some());
        }
    }

    #[test]
    fn unstabilizable_pair_is_refused() {
        // Unstable mode 2.0 not reachable from the input.
        let a = DMatrix::from_row_slice(2, 2, &[2.0, 0.0, 0.0, 0.5]);
        let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
        let q = DMatrix::identity(2, 2);
        let r = DMatrix::identity(1, 1);
        match dare(&a, &b, &q, &r) {
            Err(Error::Numerical(msg)) => assert!(msg.contains("stabiliz"), "{msg}"),
            other => panic!("expected a numerical error, got {other:?}"),
        }
        let bad = DMatrix::from_row_slice(1, 1, &[f64::NAN]);
        assert!(matches!(
            dare(&bad, &bad, &bad, &bad),
            Err(Error::InvalidParameter(_))
        ));
        assert!(matches!(
            dare(&a, &b, &q, &DMatrix::zeros(1, 1)),
            Err(Error::Numerical(_))
        ));
    }
}

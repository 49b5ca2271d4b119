//! State-dependent coefficient (SDC) form ẋ = A(x) x + B(x) (F − F_h 1) of the analytic
//! model, and its hover linearization (thesis eq. 2.27).
//!
//! State order `[x y z φ θ ψ u v w p q r]` (NED world position, ZYX Euler angles, FRD body
//! velocity and rates); input ΔF = F − F_h with F_h = m g / 4 the hover thrust of each
//! rotor, N. The factorization is EXACT: A(x) x + B ΔF = `derivative(x, F)` for every
//! state with |θ| < π/2 and every thrust (see the tests).
//!
//! Derivation (s = sin, c = cos, t = tan; sinc(a) = sin a / a, versc(a) = (1 − cos a)/a,
//! both continuous at 0):
//!
//! - Position: ṗ = R_b^I(φ, θ, ψ) (u, v, w) ⇒ the 3×3 block A[xyz, uvw] = R_b^I. The
//!   position columns of A are zero (the dynamics do not depend on position).
//! - Euler angles (eq. 2.7): φ̇ = p + tθ sφ q + tθ cφ r, θ̇ = cφ q − sφ r,
//!   ψ̇ = (sφ q + cφ r)/cθ: linear in (p, q, r) with angle-dependent coefficients.
//! - Body velocity (eq. 2.15): v̇ = −ΣF/m e_z + g (−sθ, sφ cθ, cφ cθ) − ω × v.
//!   * u̇ = −g sθ − q w + r v: A[u, θ] = −g sinc θ, A[u, v] = r, A[u, w] = −q (the ω × v
//!     products may also be split between the velocity and the rate columns,
//!     [`sdc_matrices_split`]; the NMPC puts a quarter of each on the rate columns).
//!   * v̇ = g sφ cθ − r u + p w: A[v, φ] = g cθ sinc φ, A[v, u] = −r, A[v, w] = p.
//!   * ẇ = −ΣF/m + g cφ cθ − p v + q u. With ΣF = 4F_h + ΣΔF and 4F_h/m = g:
//!     ẇ = −ΣΔF/m + g (cφ cθ − 1) − p v + q u, and
//!     cφ cθ − 1 = −cθ (1 − cφ) − (1 − cθ) = −cθ versc(φ) φ − versc(θ) θ, so
//!     A[w, φ] = −g cθ versc φ, A[w, θ] = −g versc θ, A[w, u] = q, A[w, v] = −p, and
//!     B[w, ·] = −1/m (the physical sign: thrust pushes up, z is down).
//! - Body rates (eq. 2.24): I ω̇ = M − ω × (I ω). The hover thrusts give no moment, so
//!   the moments are B ΔF; the gyroscopic terms are factored as
//!   A[p, r] = −(Iz − Iy) q / Ix, A[q, p] = −(Ix − Iz) r / Iy, A[r, q] = −(Iy − Ix) p / Iz.
//!
//! B(x) is constant and matches thesis eq. 4.9 (permuted to our order) with −1/m in the
//! w row. At hover A(x) reduces to the hover linearization (sinc 0 = 1, versc 0 = 0).

use nalgebra::SMatrix;

use super::params::QuadParams;
use super::state::{body_to_world, idx, State};

/// 12×12 state matrix.
pub type Mat12 = SMatrix<f64, 12, 12>;
/// 12×4 input matrix.
pub type Mat12x4 = SMatrix<f64, 12, 4>;

/// sin(a)/a, continuous at 0.
pub fn sinc(a: f64) -> f64 {
    if a.abs() < 1e-4 {
        let a2 = a * a;
        1.0 - a2 / 6.0 + a2 * a2 / 120.0
    } else {
        a.sin() / a
    }
}

/// (1 − cos a)/a, continuous at 0 (value 0).
pub fn versc(a: f64) -> f64 {
    if a.abs() < 1e-3 {
        let a2 = a * a;
        a / 2.0 - a * a2 / 24.0 + a * a2 * a2 / 720.0
    } else {
        // 1 − cos a = 2 sin²(a/2), without cancellation.
        let h = (a / 2.0).sin();
        2.0 * h * h / a
    }
}

/// The constant input matrix B (N → state derivative): rows w, p, q, r of thesis eq. 4.9
/// with the physical sign on the w row.
///
/// The moment rows are the layout's allocation matrix ([`QuadParams::allocation`]) divided
/// by the principal inertias, so B serves either rotor layout.
pub fn input_matrix(params: &QuadParams) -> Mat12x4 {
    let m = params.mass;
    let [ix, iy, iz] = params.inertia;
    let alloc = params.allocation();
    let mut b = Mat12x4::zeros();
    for j in 0..4 {
        b[(idx::W, j)] = -alloc[(0, j)] / m;
        b[(idx::P, j)] = alloc[(1, j)] / ix;
        b[(idx::Q, j)] = alloc[(2, j)] / iy;
        b[(idx::R, j)] = alloc[(3, j)] / iz;
    }
    b
}

/// Hover linearization (A_c, B_c) of thesis eq. 2.27, in our state order, with
/// dw/dt = −ΣΔF/m. Units: A_c in 1/s (and g for the attitude→velocity terms), B_c in
/// state units per N per s.
pub fn hover_linearization(params: &QuadParams) -> (Mat12, Mat12x4) {
    let g = params.gravity;
    let mut a = Mat12::zeros();
    for i in 0..3 {
        a[(idx::X + i, idx::U + i)] = 1.0;
        a[(idx::PHI + i, idx::P + i)] = 1.0;
    }
    a[(idx::U, idx::THETA)] = -g;
    a[(idx::V, idx::PHI)] = g;
    (a, input_matrix(params))
}

/// SDC matrices (A(x), B(x)) at state `x`, see the module docs. Valid for |θ| < π/2.
/// The ω × v terms sit on the velocity columns ([`sdc_matrices_split`] with share 1).
pub fn sdc_matrices(params: &QuadParams, x: &State) -> (Mat12, Mat12x4) {
    sdc_matrices_split(params, x, 1.0)
}

/// [`sdc_matrices`] with the ω × v terms of the body-velocity rows shared between the
/// velocity columns (`velocity_share`, e.g. A[u, w] = −k q) and the rate columns
/// (1 − `velocity_share`, e.g. A[u, q] = −(1 − k) w). Every share gives an exact
/// factorization (A(x) x is the same vector); they differ in how a model frozen at x
/// predicts away from x: with share 1 a rate change moves no velocity in the prediction,
/// with share 0 a velocity change rotates no velocity.
pub fn sdc_matrices_split(params: &QuadParams, x: &State, velocity_share: f64) -> (Mat12, Mat12x4) {
    let g = params.gravity;
    let [ix, iy, iz] = params.inertia;
    let (phi, theta, psi) = (x[idx::PHI], x[idx::THETA], x[idx::PSI]);
    let (p, q, r) = (x[idx::P], x[idx::Q], x[idx::R]);
    let (sf, cf) = phi.sin_cos();
    let (st, ct) = theta.sin_cos();
    let tt = st / ct;
    let mut a = Mat12::zeros();
    let rot = body_to_world(phi, theta, psi);
    a.fixed_view_mut::<3, 3>(idx::X, idx::U).copy_from(&rot);
    // Euler kinematics.
    a[(idx::PHI, idx::P)] = 1.0;
    a[(idx::PHI, idx::Q)] = tt * sf;
    a[(idx::PHI, idx::R)] = tt * cf;
    a[(idx::THETA, idx::Q)] = cf;
    a[(idx::THETA, idx::R)] = -sf;
    a[(idx::PSI, idx::Q)] = sf / ct;
    a[(idx::PSI, idx::R)] = cf / ct;
    // Translational dynamics.
    a[(idx::U, idx::THETA)] = -g * sinc(theta);
    // −ω × v = (r v − q w, p w − r u, q u − p v): each product k·(velocity column) plus
    // (1 − k)·(rate column).
    let (u, v, w) = (x[idx::U], x[idx::V], x[idx::W]);
    let (k, rest) = (velocity_share, 1.0 - velocity_share);
    a[(idx::U, idx::V)] = k * r;
    a[(idx::U, idx::W)] = -k * q;
    a[(idx::U, idx::R)] = rest * v;
    a[(idx::U, idx::Q)] = -rest * w;
    a[(idx::V, idx::PHI)] = g * ct * sinc(phi);
    a[(idx::V, idx::U)] = -k * r;
    a[(idx::V, idx::W)] = k * p;
    a[(idx::V, idx::R)] = -rest * u;
    a[(idx::V, idx::P)] = rest * w;
    a[(idx::W, idx::PHI)] = -g * ct * versc(phi);
    a[(idx::W, idx::THETA)] = -g * versc(theta);
    a[(idx::W, idx::U)] = k * q;
    a[(idx::W, idx::V)] = -k * p;
    a[(idx::W, idx::Q)] = rest * u;
    a[(idx::W, idx::P)] = -rest * v;
    // Rotational dynamics (gyroscopic coupling).
    a[(idx::P, idx::R)] = -(iz - iy) * q / ix;
    a[(idx::Q, idx::P)] = -(ix - iz) * r / iy;
    a[(idx::R, idx::Q)] = -(iy - ix) * p / iz;
    (a, input_matrix(params))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{derivative, Thrust};

    #[test]
    fn sdc_at_hover_is_the_hover_linearization() {
        let params = QuadParams::default();
        let mut x = State::zeros();
        x[idx::X] = 3.0;
        x[idx::Z] = -2.0;
        let (a, b) = sdc_matrices(&params, &x);
        let (ah, bh) = hover_linearization(&params);
        assert!((a - ah).amax() < 1e-15);
        assert!((b - bh).amax() < 1e-15);
        // Continuity: a tiny perturbation changes A(x) only slightly.
        x[idx::PHI] = 1e-7;
        x[idx::THETA] = -1e-7;
        let (a2, _) = sdc_matrices(&params, &x);
        assert!((a2 - ah).amax() < 1e-5);
    }

    #[test]
    fn hover_linearization_matches_finite_differences() {
        let params = QuadParams::default();
        let fh = params.hover_thrust();
        let x0 = State::zeros();
        let f0 = Thrust::repeat(fh);
        let (a, b) = hover_linearization(&params);
        let h = 1e-6;
        for j in 0..12 {
            let mut xp = x0;
            let mut xm = x0;
            xp[j] += h;
            xm[j] -= h;
            let col = (derivative(&params, &xp, &f0) - derivative(&params, &xm, &f0)) / (2.0 * h);
            assert!((col - a.column(j)).amax() < 1e-7, "A column {j}");
        }
        for j in 0..4 {
            let mut fp = f0;
            let mut fm = f0;
            fp[j] += h;
            fm[j] -= h;
            let col = (derivative(&params, &x0, &fp) - derivative(&params, &x0, &fm)) / (2.0 * h);
            assert!((col - b.column(j)).amax() < 1e-6, "B column {j}");
        }
    }

    #[test]
    fn hover_linearization_matches_fixture() {
        let params = QuadParams::default();
        let fx = crate::control::test_support::lqr_fixture();
        let ac = crate::control::test_support::fixture_matrix(&fx["A_c"]);
        let bc = crate::control::test_support::fixture_matrix(&fx["B_c"]);
        let (a, b) = hover_linearization(&params);
        for i in 0..12 {
            for j in 0..12 {
                assert!((a[(i, j)] - ac[(i, j)]).abs() < 1e-12, "A_c[{i},{j}]");
            }
            for j in 0..4 {
                assert!((b[(i, j)] - bc[(i, j)]).abs() < 1e-9, "B_c[{i},{j}]");
            }
        }
    }
}

//! Allocation of a collective thrust and body moments onto the four rotors, with
//! saturation priority. Units: collective T in N along −z_body, moments (L, M, N) in N·m
//! about the FRD body axes, rotor thrusts in N.

use nalgebra::{Matrix4, Vector3, Vector4};

use crate::model::{QuadParams, Thrust};

/// Rotor thrusts (N) that produce `collective` T (N) and `moments` (L, M, N) (N·m, body FRD)
/// through the allocation A of `params`: F = A⁻¹ [T, L, M, N], saturated into [0, f_max]
/// with the priority roll/pitch moments, then collective, then yaw:
///
/// 1. if A⁻¹ [T, L, M, N] lies in [0, f_max]⁴ it is returned as is;
/// 2. otherwise (L, M) are kept whole if some collective fits them with N = 0, else scaled
///    down by the largest common factor λ ∈ [0, 1] that some collective fits (their ratio,
///    i.e. the tilt direction, is kept);
/// 3. the collective is the value nearest to the requested T among those that fit λ (L, M);
/// 4. at that collective, yaw is scaled by the largest s ∈ [0, 1] that keeps all rotors in
///    [0, f_max].
///
/// Every step solves its linear constraints exactly (no iteration). The result is always
/// finite and in [0, f_max]; a non-finite input gives hover thrust m g / 4 on each rotor.
pub fn allocate(params: &QuadParams, collective: f64, moments: &Vector3<f64>) -> Thrust {
    match params.allocation().try_inverse() {
        Some(inv) => allocate_with(&inv, params, collective, moments),
        None => Thrust::repeat(params.hover_thrust()),
    }
}

pub(super) fn allocate_with(
    inv: &Matrix4<f64>,
    params: &QuadParams,
    collective: f64,
    moments: &Vector3<f64>,
) -> Thrust {
    let f_max = params.f_max;
    if !(collective.is_finite() && moments.iter().all(|m| m.is_finite())) {
        return Thrust::repeat(params.hover_thrust());
    }
    let full = inv * Vector4::new(collective, moments[0], moments[1], moments[2]);
    if full.iter().all(|f| (0.0..=f_max).contains(f)) {
        return full;
    }
    let u: Vector4<f64> = inv.column(0).into_owned(); // per newton of collective
    if u.iter().any(|ui| *ui <= 0.0) {
        return full.map(|f| f.clamp(0.0, f_max));
    }
    // Roll/pitch part a and yaw part b of the rotor thrusts.
    let a = inv * Vector4::new(0.0, moments[0], moments[1], 0.0);
    let b = inv * Vector4::new(0.0, 0.0, 0.0, moments[2]);
    // Rotor i fits for T in [−λ a_i / u_i, (f_max − λ a_i) / u_i]; all intervals meet iff
    // λ (a_j/u_j − a_i/u_i) ≤ f_max/u_j for every pair (i, j).
    let mut lambda: f64 = 1.0;
    for i in 0..4 {
        for j in 0..4 {
            let beta = a[j] / u[j] - a[i] / u[i];
            if beta > 0.0 {
                lambda = lambda.min(f_max / (u[j] * beta));
            }
        }
    }
    let lambda = lambda.max(0.0);
    let lo = (0..4)
        .map(|i| -lambda * a[i] / u[i])
        .fold(f64::MIN, f64::max);
    let hi = (0..4)
        .map(|i| (f_max - lambda * a[i]) / u[i])
        .fold(f64::MAX, f64::min);
    let t = if lo <= hi {
        collective.clamp(lo, hi)
    } else {
        0.5 * (lo + hi) // λ at its bound: the interval is one point up to rounding
    };
    let g = a * lambda + u * t;
    let mut s: f64 = 1.0;
    for i in 0..4 {
        if b[i] > 0.0 {
            s = s.min((f_max - g[i]) / b[i]);
        } else if b[i] < 0.0 {
            s = s.min(-g[i] / b[i]);
        }
    }
    (g + b * s.max(0.0)).map(|f| f.clamp(0.0, f_max))
}

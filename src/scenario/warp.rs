//! The time warp shared by the curved scenarios (DESIGN §3), and the chain rule that turns a
//! curve parametrised by warped time into a [`RefPoint`] in real time.

use super::RefPoint;
use nalgebra::Vector3;

/// Time constant τ of the warp s(t) = t − τ(1 − e^(−t/τ)), s.
pub const WARP_TAU: f64 = 0.5;

/// The warped time and its derivatives at real time `t` (s, clamped to t ≥ 0).
///
/// Returns `[s, ds/dt, d²s/dt²]` in s, 1 (dimensionless) and 1/s:
/// s = t − τ(1 − e^(−t/τ)), ds/dt = 1 − e^(−t/τ), d²s/dt² = e^(−t/τ)/τ.
/// At t = 0, s = 0 and ds/dt = 0, so a curve evaluated at s(t) starts at rest.
pub fn time_warp(t: f64) -> [f64; 3] {
    let t = t.max(0.0);
    let e = (-t / WARP_TAU).exp();
    [t - WARP_TAU * (1.0 - e), 1.0 - e, e / WARP_TAU]
}

/// Chain rule: a curve q(s) with derivatives q'(s), q''(s) (NED, m, m per unit s, …)
/// evaluated at warped time gives p(t) = q(s), ṗ = q'·ṡ, p̈ = q''·ṡ² + q'·s̈.
pub(crate) fn lift(
    q: Vector3<f64>,
    dq: Vector3<f64>,
    ddq: Vector3<f64>,
    warp: [f64; 3],
) -> RefPoint {
    let [_, ds, dds] = warp;
    RefPoint {
        position: q,
        velocity: dq * ds,
        acceleration: ddq * (ds * ds) + dq * dds,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn warp_derivatives_match_finite_differences() {
        let h = 1e-5;
        for i in 0..=200 {
            let t = 0.01 + i as f64 * 0.05;
            let [_, ds, dds] = time_warp(t);
            let fd1 = (time_warp(t + h)[0] - time_warp(t - h)[0]) / (2.0 * h);
            let fd2 = (time_warp(t + h)[1] - time_warp(t - h)[1]) / (2.0 * h);
            assert!((ds - fd1).abs() < 1e-8, "t={t}: {ds} vs {fd1}");
            assert!((dds - fd2).abs() < 1e-8, "t={t}: {dds} vs {fd2}");
        }
    }

    #[test]
    fn warp_starts_at_rest_and_approaches_shifted_time() {
        let [s, ds, dds] = time_warp(0.0);
        assert_eq!(s, 0.0);
        assert_eq!(ds, 0.0);
        assert!((dds - 1.0 / WARP_TAU).abs() < 1e-12);
        let [s, ds, _] = time_warp(20.0);
        assert!((s - (20.0 - WARP_TAU)).abs() < 1e-12);
        assert!((ds - 1.0).abs() < 1e-12);
    }
}

//! Shared checks for the scenario tests.

use super::{start_position, Scenario};
use nalgebra::Vector3;

/// Step of the central finite differences, s.
pub const H: f64 = 1e-5;

fn close(a: Vector3<f64>, b: Vector3<f64>, tol: f64) -> bool {
    (a - b).norm() <= tol * (1.0 + b.norm())
}

/// Checks velocity and acceleration against central differences of position and velocity
/// at every time in `times` (each must be at least `H` away from any kink).
pub fn check_derivatives(sc: &dyn Scenario, times: impl IntoIterator<Item = f64>) {
    let mut n = 0;
    for t in times {
        let (lo, mid, hi) = (sc.reference(t - H), sc.reference(t), sc.reference(t + H));
        let fd_v = (hi.position - lo.position) / (2.0 * H);
        let fd_a = (hi.velocity - lo.velocity) / (2.0 * H);
        assert!(
            close(mid.velocity, fd_v, 1e-5),
            "{} t={t}: velocity {:?} vs finite difference {:?}",
            sc.name(),
            mid.velocity,
            fd_v
        );
        assert!(
            close(mid.acceleration, fd_a, 1e-5),
            "{} t={t}: acceleration {:?} vs finite difference {:?}",
            sc.name(),
            mid.acceleration,
            fd_a
        );
        n += 1;
    }
    assert!(n > 0, "no sample times");
}

/// Times in (0, duration): dense inside the warp transient, then a regular grid offset from
/// multiples of 0.5 s (so that `lines` corners are avoided).
pub fn sample_times(duration: f64) -> Vec<f64> {
    let mut v: Vec<f64> = (1..40).map(|i| i as f64 * 0.025).collect();
    let mut t = 0.13;
    while t < duration - 0.01 {
        v.push(t);
        t += 0.17;
    }
    v.retain(|t| ((t / 2.5).round() * 2.5 - t).abs() > 1e-3);
    v
}

/// Checks the scenario starts at rest at p0 (position and velocity exact to 1e-12).
pub fn check_starts_at_rest(sc: &dyn Scenario) {
    let r = sc.reference(0.0);
    assert!(
        (r.position - start_position()).norm() < 1e-12,
        "{}: starts at {:?}",
        sc.name(),
        r.position
    );
    assert!(
        r.velocity.norm() < 1e-12,
        "{}: starts with velocity {:?}",
        sc.name(),
        r.velocity
    );
}

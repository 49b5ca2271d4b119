//! The `spiral` scenario (DESIGN §3): a spiral up the surface of a sphere.

use super::warp::{lift, time_warp};
use super::RefPoint;
use nalgebra::Vector3;
use std::f64::consts::PI;

/// `spiral`: p(s) = c + R(sin α cos β, sin α sin β, −cos α) NED, m, with c = (0, 0, −2.5),
/// R = 1.5 m, α = π(1 − s/20), β = 2π·5·s/20 (rad) and warped time s(t)
/// ([`super::time_warp`]). Starts at the bottom of the sphere, (0, 0, −1). Lasts 20 s; after
/// that the reference holds the final point at rest.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Spiral;

impl Spiral {
    /// Sphere radius R, m.
    pub const RADIUS: f64 = 1.5;
    /// Sphere centre altitude, m (the centre is at NED (0, 0, −2.5)).
    pub const CENTRE_ALTITUDE: f64 = 2.5;
    /// Number of turns of β over the 20 units of warped time.
    pub const TURNS: f64 = 5.0;
    /// Duration, s.
    pub const DURATION: f64 = 20.0;

    fn at(t: f64) -> RefPoint {
        let w = time_warp(t);
        let s = w[0];
        let r = Self::RADIUS;
        let da = -PI / 20.0;
        let db = 2.0 * PI * Self::TURNS / 20.0;
        let (sa, ca) = (PI * (1.0 - s / 20.0)).sin_cos();
        let (sb, cb) = (db * s).sin_cos();
        let c = Vector3::new(0.0, 0.0, -Self::CENTRE_ALTITUDE);
        let q = c + r * Vector3::new(sa * cb, sa * sb, -ca);
        let dq = r * Vector3::new(
            ca * cb * da - sa * sb * db,
            ca * sb * da + sa * cb * db,
            sa * da,
        );
        let k = da * da + db * db;
        let ddq = r * Vector3::new(
            -sa * cb * k - 2.0 * ca * sb * da * db,
            -sa * sb * k + 2.0 * ca * cb * da * db,
            ca * da * da,
        );
        lift(q, dq, ddq, w)
    }
}

super::analytic_scenario!(Spiral, "spiral");

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::testutil::*;
    use crate::scenario::Scenario;

    #[test]
    fn derivatives_match_finite_differences() {
        check_derivatives(&Spiral, sample_times(Spiral::DURATION));
    }

    #[test]
    fn starts_at_rest_and_lasts_20_s() {
        check_starts_at_rest(&Spiral);
        assert_eq!(Spiral.duration(), 20.0);
        assert_eq!(Spiral.name(), "spiral");
    }

    #[test]
    fn position_matches_design_formula() {
        for i in 0..=200 {
            let t = i as f64 * 0.1;
            let s = t - 0.5 * (1.0 - (-t / 0.5).exp());
            let a = PI * (1.0 - s / 20.0);
            let b = 2.0 * PI * 5.0 * s / 20.0;
            let want = Vector3::new(0.0, 0.0, -2.5)
                + 1.5 * Vector3::new(a.sin() * b.cos(), a.sin() * b.sin(), -a.cos());
            assert!(
                (Spiral.reference(t).position - want).norm() < 1e-12,
                "t={t}"
            );
        }
    }

    #[test]
    fn stays_on_the_sphere_and_above_half_a_metre() {
        let c = Vector3::new(0.0, 0.0, -2.5);
        for i in 0..=400 {
            let p = Spiral.reference(i as f64 * 0.05).position;
            assert!(((p - c).norm() - 1.5).abs() < 1e-12);
            assert!(-p.z >= 0.5);
        }
    }
}

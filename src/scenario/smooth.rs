//! The `smooth` scenario (DESIGN §3): a figure-of-eight with a gentle climb.

use super::warp::{lift, time_warp};
use super::RefPoint;
use nalgebra::Vector3;
use std::f64::consts::PI;

/// `smooth`: p(s) = (2 sin ωs, sin 2ωs, −1 − 0.5(1 − cos ωs)) NED, m, with ω = 2π/6 rad/s
/// and warped time s(t) ([`super::time_warp`]). Lasts 10 s; after that the reference
/// holds the final point at rest.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Smooth;

impl Smooth {
    /// Angular frequency ω, rad/s (per unit of warped time).
    pub const OMEGA: f64 = 2.0 * PI / 6.0;
    /// Duration, s.
    pub const DURATION: f64 = 10.0;

    fn at(t: f64) -> RefPoint {
        let w = time_warp(t);
        let (s, om) = (w[0], Self::OMEGA);
        let (s1, c1) = (om * s).sin_cos();
        let (s2, c2) = (2.0 * om * s).sin_cos();
        let q = Vector3::new(2.0 * s1, s2, -1.0 - 0.5 * (1.0 - c1));
        let dq = Vector3::new(2.0 * om * c1, 2.0 * om * c2, -0.5 * om * s1);
        let ddq = Vector3::new(
            -2.0 * om * om * s1,
            -4.0 * om * om * s2,
            -0.5 * om * om * c1,
        );
        lift(q, dq, ddq, w)
    }
}

super::analytic_scenario!(Smooth, "smooth");

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::testutil::*;
    use crate::scenario::Scenario;

    #[test]
    fn derivatives_match_finite_differences() {
        check_derivatives(&Smooth, sample_times(Smooth::DURATION));
    }

    #[test]
    fn starts_at_rest_and_lasts_10_s() {
        check_starts_at_rest(&Smooth);
        assert_eq!(Smooth.duration(), 10.0);
        assert_eq!(Smooth.name(), "smooth");
    }

    #[test]
    fn position_matches_design_formula() {
        let w = 2.0 * PI / 6.0;
        for i in 0..=100 {
            let t = i as f64 * 0.1;
            let s = t - 0.5 * (1.0 - (-t / 0.5).exp());
            let want = Vector3::new(
                2.0 * (w * s).sin(),
                (2.0 * w * s).sin(),
                -1.0 - 0.5 * (1.0 - (w * s).cos()),
            );
            assert!(
                (Smooth.reference(t).position - want).norm() < 1e-12,
                "t={t}"
            );
        }
    }

    #[test]
    fn holds_final_point_at_rest_after_duration() {
        let end = Smooth.reference(10.0).position;
        let r = Smooth.reference(12.0);
        assert_eq!(r, RefPoint::at_rest(end));
    }
}

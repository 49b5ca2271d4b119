//! The `helix` scenario (DESIGN §3): a climbing circle.

use super::warp::{lift, time_warp};
use super::RefPoint;
use nalgebra::Vector3;
use std::f64::consts::PI;

/// `helix`: p(s) = (1.5(cos ωs − 1), 1.5 sin ωs, −1 − 0.2 s) NED, m, with ω = 2π/4 rad/s
/// and warped time s(t) ([`super::time_warp`]); climbs 0.2 m per unit s. Lasts 10 s; after
/// that the reference holds the final point at rest.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Helix;

impl Helix {
    /// Angular frequency ω, rad/s (per unit of warped time).
    pub const OMEGA: f64 = 2.0 * PI / 4.0;
    /// Circle radius, m.
    pub const RADIUS: f64 = 1.5;
    /// Climb rate, m/s (per unit of warped time).
    pub const CLIMB: f64 = 0.2;
    /// Duration, s.
    pub const DURATION: f64 = 10.0;

    fn at(t: f64) -> RefPoint {
        let w = time_warp(t);
        let (s, om, r) = (w[0], Self::OMEGA, Self::RADIUS);
        let (sn, cs) = (om * s).sin_cos();
        let q = Vector3::new(r * (cs - 1.0), r * sn, -1.0 - Self::CLIMB * s);
        let dq = Vector3::new(-r * om * sn, r * om * cs, -Self::CLIMB);
        let ddq = Vector3::new(-r * om * om * cs, -r * om * om * sn, 0.0);
        lift(q, dq, ddq, w)
    }
}

super::analytic_scenario!(Helix, "helix");

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::testutil::*;
    use crate::scenario::Scenario;

    #[test]
    fn derivatives_match_finite_differences() {
        check_derivatives(&Helix, sample_times(Helix::DURATION));
    }

    #[test]
    fn starts_at_rest_and_lasts_10_s() {
        check_starts_at_rest(&Helix);
        assert_eq!(Helix.duration(), 10.0);
        assert_eq!(Helix.name(), "helix");
    }

    #[test]
    fn position_matches_design_formula() {
        let w = 2.0 * PI / 4.0;
        for i in 0..=100 {
            let t = i as f64 * 0.1;
            let s = t - 0.5 * (1.0 - (-t / 0.5).exp());
            let want = Vector3::new(
                1.5 * ((w * s).cos() - 1.0),
                1.5 * (w * s).sin(),
                -1.0 - 0.2 * s,
            );
            assert!((Helix.reference(t).position - want).norm() < 1e-12, "t={t}");
        }
    }

    #[test]
    fn holds_final_point_at_rest_after_duration() {
        let end = Helix.reference(10.0).position;
        assert_eq!(Helix.reference(11.0), RefPoint::at_rest(end));
    }
}

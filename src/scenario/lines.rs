//! The `lines` scenario (DESIGN §3): eight straight legs around a 2 m cube's faces.

use super::{RefPoint, Scenario};
use nalgebra::Vector3;

/// The nine waypoints of `lines`, NED, m.
pub const LINES_WAYPOINTS: [[f64; 3]; 9] = [
    [0.0, 0.0, -1.0],
    [2.0, 0.0, -1.0],
    [2.0, 2.0, -1.0],
    [0.0, 2.0, -1.0],
    [0.0, 2.0, -2.0],
    [2.0, 2.0, -2.0],
    [2.0, 0.0, -2.0],
    [0.0, 0.0, -2.0],
    [0.0, 0.0, -1.0],
];

/// `lines`: straight legs at constant speed through [`LINES_WAYPOINTS`], 2.5 s per leg,
/// 20 s in all, no time warp. Velocity (m/s) is constant in a leg and jumps at the corners;
/// acceleration is 0 in a leg (the corners' impulses are not represented). At a corner
/// t = 2.5 k the next leg's velocity is returned. From t = 20 s on, the reference is at rest
/// at the last waypoint.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Lines;

impl Lines {
    /// Time per leg, s.
    pub const LEG_TIME: f64 = 2.5;
    /// Duration, s.
    pub const DURATION: f64 = 20.0;
}

fn waypoint(k: usize) -> Vector3<f64> {
    Vector3::from(LINES_WAYPOINTS[k])
}

impl Scenario for Lines {
    fn name(&self) -> &str {
        "lines"
    }
    fn duration(&self) -> f64 {
        Self::DURATION
    }
    fn reference(&self, t: f64) -> RefPoint {
        let t = t.max(0.0);
        let legs = LINES_WAYPOINTS.len() - 1;
        if t >= Self::DURATION {
            return RefPoint::at_rest(waypoint(legs));
        }
        // t is finite and in [0, 20) here (NaN became 0 above), so the cast is exact.
        let k = ((t / Self::LEG_TIME).floor() as usize).min(legs - 1);
        let (a, b) = (waypoint(k), waypoint(k + 1));
        let velocity = (b - a) / Self::LEG_TIME;
        RefPoint {
            position: a + velocity * (t - k as f64 * Self::LEG_TIME),
            velocity,
            acceleration: Vector3::zeros(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::testutil::*;

    #[test]
    fn derivatives_match_finite_differences_away_from_corners() {
        check_derivatives(&Lines, sample_times(Lines::DURATION));
    }

    #[test]
    fn passes_the_waypoints_every_2_5_s() {
        let want = [
            (0.0, 0.0, -1.0),
            (2.0, 0.0, -1.0),
            (2.0, 2.0, -1.0),
            (0.0, 2.0, -1.0),
            (0.0, 2.0, -2.0),
            (2.0, 2.0, -2.0),
            (2.0, 0.0, -2.0),
            (0.0, 0.0, -2.0),
            (0.0, 0.0, -1.0),
        ];
        for (k, &(x, y, z)) in want.iter().enumerate() {
            let p = Lines.reference(2.5 * k as f64).position;
            assert!((p - Vector3::new(x, y, z)).norm() < 1e-12, "k={k}: {p:?}");
        }
    }

    #[test]
    fn constant_speed_in_each_leg_and_continuous_position_at_corners() {
        for k in 0..8 {
            let t0 = 2.5 * k as f64;
            let v = Lines.reference(t0 + 1.0).velocity;
            // every leg is 1 m or 2 m long, so speed is 0.8 or 0.4 m/s
            let len = (waypoint(k + 1) - waypoint(k)).norm();
            assert!((v.norm() - len / 2.5).abs() < 1e-12);
            if k > 0 {
                let before = Lines.reference(t0 - 1e-9).position;
                let after = Lines.reference(t0 + 1e-9).position;
                assert!((before - after).norm() < 1e-8);
            }
        }
    }

    #[test]
    fn starts_at_p0_lasts_20_s_and_ends_at_rest() {
        let r = Lines.reference(0.0);
        assert!((r.position - crate::scenario::start_position()).norm() < 1e-12);
        assert_eq!(Lines.duration(), 20.0);
        assert_eq!(Lines.name(), "lines");
        assert_eq!(
            Lines.reference(25.0),
            RefPoint::at_rest(Vector3::new(0.0, 0.0, -1.0))
        );
        assert!(Lines
            .reference(f64::NAN)
            .position
            .iter()
            .all(|v| v.is_finite()));
    }
}

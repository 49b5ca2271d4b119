//! The Hover task: reach and hold a set point from a random start.

use super::{RefPoint, Scenario};
use crate::error::{Error, Result};
use crate::model::state::{idx, State};
use nalgebra::Vector3;
use rand::Rng;

/// The Hover set-point task: a reference at rest at a fixed set point (NED, m), named
/// `"hover"`, lasting [`HoverTask::DURATION`] = 5 s (and at rest there for every t).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HoverTask {
    set_point: Vector3<f64>,
}

impl HoverTask {
    /// Duration, s.
    pub const DURATION: f64 = 5.0;
    /// Horizontal range of a sampled set point, m: |x|, |y| ≤ this.
    pub const SET_POINT_HORIZONTAL: f64 = 2.0;
    /// Altitude (−z) range of a sampled set point, m.
    pub const SET_POINT_ALTITUDE: (f64, f64) = (1.0, 3.0);
    /// Sampled start position offset from the set point, m per axis (at most).
    pub const START_OFFSET: f64 = 1.0;
    /// Lowest sampled start altitude, m.
    pub const START_MIN_ALTITUDE: f64 = 0.6;
    /// Sampled start roll and pitch bound, rad.
    pub const START_TILT: f64 = 0.3;
    /// Sampled start yaw bound, rad.
    pub const START_YAW: f64 = 0.5;
    /// Sampled start body-velocity bound (u, v, w), m/s.
    pub const START_SPEED: f64 = 0.5;
    /// Sampled start body-rate bound (p, q, r), rad/s.
    pub const START_RATE: f64 = 0.5;

    /// A task holding `set_point` (NED, m). Refused unless finite with altitude −z ≥ 0.5 m.
    pub fn new(set_point: Vector3<f64>) -> Result<Self> {
        if set_point.iter().any(|v| !v.is_finite()) {
            return Err(Error::InvalidParameter(format!(
                "hover set point {set_point:?} must be finite"
            )));
        }
        if -set_point.z < 0.5 {
            return Err(Error::InvalidParameter(format!(
                "hover set point altitude −z = {} m must be at least 0.5 m (NED: z = −altitude)",
                -set_point.z
            )));
        }
        Ok(Self { set_point })
    }

    /// The set point, NED, m.
    pub fn set_point(&self) -> Vector3<f64> {
        self.set_point
    }

    /// Draws a random task and a random start state, see [`sample_hover`].
    pub fn sample(rng: &mut impl Rng) -> (Self, State) {
        sample_hover(rng)
    }
}

impl Scenario for HoverTask {
    fn name(&self) -> &str {
        "hover"
    }
    fn duration(&self) -> f64 {
        Self::DURATION
    }
    fn reference(&self, _t: f64) -> RefPoint {
        RefPoint::at_rest(self.set_point)
    }
}

fn sym(rng: &mut impl Rng, bound: f64) -> f64 {
    rng.random_range(-bound..=bound)
}

/// Draws a Hover task and a start state from `rng`.
///
/// Set point (NED, m): |x|, |y| ≤ 2, altitude −z in [1, 3]. Start state (the public
/// 12-vector): position within ±1 m per axis of the set point with altitude ≥ 0.6 m
/// (drawn uniformly in the allowed interval, not clamped); roll and pitch within ±0.3 rad;
/// yaw within ±0.5 rad; body velocities within ±0.5 m/s; body rates within ±0.5 rad/s.
pub fn sample_hover(rng: &mut impl Rng) -> (HoverTask, State) {
    type H = HoverTask;
    let (lo, hi) = H::SET_POINT_ALTITUDE;
    let set_point = Vector3::new(
        sym(rng, H::SET_POINT_HORIZONTAL),
        sym(rng, H::SET_POINT_HORIZONTAL),
        -rng.random_range(lo..=hi),
    );
    let mut s = State::zeros();
    s[idx::X] = set_point.x + sym(rng, H::START_OFFSET);
    s[idx::Y] = set_point.y + sym(rng, H::START_OFFSET);
    // z ∈ [zs − 1, min(zs + 1, −0.6)]; non-empty since zs ≤ −1.
    let z_hi = (set_point.z + H::START_OFFSET).min(-H::START_MIN_ALTITUDE);
    s[idx::Z] = rng.random_range(set_point.z - H::START_OFFSET..=z_hi);
    s[idx::PHI] = sym(rng, H::START_TILT);
    s[idx::THETA] = sym(rng, H::START_TILT);
    s[idx::PSI] = sym(rng, H::START_YAW);
    for i in [idx::U, idx::V, idx::W] {
        s[i] = sym(rng, H::START_SPEED);
    }
    for i in [idx::P, idx::Q, idx::R] {
        s[i] = sym(rng, H::START_RATE);
    }
    (HoverTask { set_point }, s)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::testutil::check_derivatives;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn reference_is_at_rest_at_the_set_point() {
        let sp = Vector3::new(1.0, -0.5, -2.0);
        let task = HoverTask::new(sp).expect("valid set point");
        assert_eq!(task.name(), "hover");
        assert_eq!(task.duration(), 5.0);
        for t in [0.0, 1.0, 4.99, 7.0] {
            assert_eq!(task.reference(t), RefPoint::at_rest(sp));
        }
        check_derivatives(&task, [0.5, 2.0, 4.5]);
    }

    #[test]
    fn new_refuses_bad_set_points() {
        assert!(matches!(
            HoverTask::new(Vector3::new(0.0, 0.0, -0.2)),
            Err(Error::InvalidParameter(_))
        ));
        assert!(matches!(
            HoverTask::new(Vector3::new(f64::NAN, 0.0, -1.0)),
            Err(Error::InvalidParameter(_))
        ));
    }

    #[test]
    fn samples_stay_in_their_ranges_and_are_seeded() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for _ in 0..2000 {
            let (task, s) = sample_hover(&mut rng);
            let sp = task.set_point();
            assert!(sp.x.abs() <= 2.0 && sp.y.abs() <= 2.0);
            assert!((1.0..=3.0).contains(&-sp.z));
            for i in [idx::X, idx::Y, idx::Z] {
                assert!((s[i] - sp[i]).abs() <= 1.0);
            }
            assert!(-s[idx::Z] >= 0.6);
            assert!(s[idx::PHI].abs() <= 0.3 && s[idx::THETA].abs() <= 0.3);
            assert!(s[idx::PSI].abs() <= 0.5);
            for i in [idx::U, idx::V, idx::W, idx::P, idx::Q, idx::R] {
                assert!(s[i].abs() <= 0.5);
            }
        }
        let a = sample_hover(&mut ChaCha8Rng::seed_from_u64(9));
        let b = sample_hover(&mut ChaCha8Rng::seed_from_u64(9));
        let c = sample_hover(&mut ChaCha8Rng::seed_from_u64(10));
        assert_eq!(a, b);
        assert_ne!(a, c);
    }
}

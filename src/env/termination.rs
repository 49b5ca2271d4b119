//! Termination rules: when an episode ends early.
//!
//! An episode terminates when any of these holds after a step:
//! - the quadrotor touches the ground (an active rapier contact with the z = 0 plane);
//! - it leaves the flight volume: |x| > `half_width` or |y| > `half_width` (m), or its
//!   altitude −z exceeds `ceiling` (m);
//! - it is farther than `max_tracking_error` (m) from the reference position;
//! - the state is not finite.

use nalgebra::Vector3;

use crate::model::state::{position, State};

/// The flight volume and the tracking-loss limit (NED world, m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlightVolume {
    /// Half width of the square horizontal extent: |x|, |y| ≤ this, m.
    pub half_width: f64,
    /// Highest allowed altitude −z, m.
    pub ceiling: f64,
    /// Largest allowed distance to the reference position, m.
    pub max_tracking_error: f64,
}

impl Default for FlightVolume {
    fn default() -> Self {
        Self {
            half_width: 8.0,
            ceiling: 10.0,
            max_tracking_error: 5.0,
        }
    }
}

/// Why an episode terminated.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TerminationCause {
    /// Contact with the ground.
    GroundContact,
    /// Outside the flight volume.
    OutOfBounds,
    /// Too far from the reference.
    LostReference,
    /// Non-finite state.
    NonFinite,
}

impl TerminationCause {
    /// Short name used in `info`.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::GroundContact => "ground_contact",
            Self::OutOfBounds => "out_of_bounds",
            Self::LostReference => "lost_reference",
            Self::NonFinite => "non_finite",
        }
    }
}

impl FlightVolume {
    /// The termination cause for `state`, if any.
    pub fn check(
        &self,
        state: &State,
        ground_contact: bool,
        reference: &Vector3<f64>,
    ) -> Option<TerminationCause> {
        if state.iter().any(|v| !v.is_finite()) {
            return Some(TerminationCause::NonFinite);
        }
        if ground_contact {
            return Some(TerminationCause::GroundContact);
        }
        let p = position(state);
        if p.x.abs() > self.half_width || p.y.abs() > self.half_width || -p.z > self.ceiling {
            return Some(TerminationCause::OutOfBounds);
        }
        if (p - reference).norm() > self.max_tracking_error {
            return Some(TerminationCause::LostReference);
        }
        None
    }

    /// Refuses non-positive or non-finite limits.
    pub fn validate(&self) -> crate::Result<()> {
        for (name, v) in [
            ("half_width", self.half_width),
            ("ceiling", self.ceiling),
            ("max_tracking_error", self.max_tracking_error),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(crate::Error::InvalidParameter(format!(
                    "flight volume {name} must be positive and finite, got {v}"
                )));
            }
        }
        Ok(())
    }
}

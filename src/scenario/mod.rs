//! Reference trajectories: the four thesis scenarios of DESIGN §3, a seeded random smooth
//! reference, and the Hover set-point task.
//!
//! All positions are NED world coordinates in metres (altitude is −z); velocities in m/s,
//! accelerations in m/s². The reference yaw is 0 throughout.

use nalgebra::Vector3;

/// One sample of a reference trajectory at a given time, NED world frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RefPoint {
    /// Reference position, m.
    pub position: Vector3<f64>,
    /// Reference velocity, m/s (time derivative of `position`).
    pub velocity: Vector3<f64>,
    /// Reference acceleration, m/s² (time derivative of `velocity`).
    pub acceleration: Vector3<f64>,
}

impl RefPoint {
    /// A reference at rest at `position`.
    pub fn at_rest(position: Vector3<f64>) -> Self {
        Self {
            position,
            velocity: Vector3::zeros(),
            acceleration: Vector3::zeros(),
        }
    }
}

/// A reference trajectory p(t) with analytic derivatives.
///
/// Implementations are cheap to evaluate (no allocation) and defined for every t ≥ 0;
/// beyond [`Scenario::duration`] they hold a value that keeps the derivatives consistent.
pub trait Scenario: Send + Sync {
    /// The scenario's name, e.g. `"helix"`.
    fn name(&self) -> &str;
    /// Length of the scenario, s. An episode is truncated at this time.
    fn duration(&self) -> f64;
    /// Reference position, velocity and acceleration at time `t` (s, from the episode start).
    fn reference(&self, t: f64) -> RefPoint;
}

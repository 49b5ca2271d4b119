//! The plant of one episode: everything domain randomization can change
//! (`randomize=`, `reset(options={"plant": ...})`), and its dict and vector forms.

use crate::model::QuadParams;
use crate::physics::PlantEffects;

/// The plant one episode flies: physical parameters, effects, sensor noise and delay.
#[derive(Clone, Debug, PartialEq)]
pub struct Plant {
    /// Physical parameters (mass, inertia, arm, yaw coefficient, f_max, ...).
    pub params: QuadParams,
    /// Motor lag, drag, wind and turbulence.
    pub effects: PlantEffects,
    /// Sensor-noise scale (0 = off; 1 = 1 cm, 0.5°, 2 cm/s, 0.02 rad/s).
    pub sensor_noise: f64,
    /// Transport delay of the action, whole control steps.
    pub action_delay: usize,
}

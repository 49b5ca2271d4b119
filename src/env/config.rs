//! Environment configuration: task, plant, physics, reward and limits.

use crate::error::{Error, Result};
use crate::model::QuadParams;
use crate::physics::PhysicsConfig;
use crate::scenario::ScenarioName;

use super::reward::RewardWeights;
use super::termination::FlightVolume;

/// What the quadrotor is asked to do.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Task {
    /// Track a scenario's reference trajectory from its start; truncated at its end.
    Track(ScenarioName),
    /// Reach and hold a random set point from a random start; truncated after 5 s.
    Hover,
}

impl Task {
    /// Parses `"hover"` or a scenario name.
    pub fn parse(name: &str) -> Result<Self> {
        if name == "hover" {
            Ok(Self::Hover)
        } else {
            Ok(Self::Track(name.parse()?))
        }
    }
}

/// Standard deviations of the additive Gaussian sensor noise on the measured state
/// (off by default). The noisy measurement replaces the true state in the observation and
/// is what an expert sees; `info["state"]` stays the true state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SensorNoise {
    /// Position noise, m.
    pub position: f64,
    /// Euler-angle noise, rad.
    pub attitude: f64,
    /// Body-velocity noise, m/s.
    pub velocity: f64,
    /// Body-rate noise, rad/s.
    pub rates: f64,
}

impl SensorNoise {
    /// A typical indoor motion-capture + IMU level, multiplied by `scale`:
    /// 1 cm, 0.5°, 2 cm/s and 0.02 rad/s at scale 1.
    pub fn scaled(scale: f64) -> Self {
        Self {
            position: 0.01 * scale,
            attitude: 0.5f64.to_radians() * scale,
            velocity: 0.02 * scale,
            rates: 0.02 * scale,
        }
    }

    /// Standard deviation of each state component, in state order.
    pub fn per_component(&self) -> [f64; 12] {
        let (p, a, v, w) = (self.position, self.attitude, self.velocity, self.rates);
        [p, p, p, a, a, a, v, v, v, w, w, w]
    }
}

/// Full configuration of an environment.
#[derive(Clone, Debug, PartialEq)]
pub struct EnvConfig {
    /// The task.
    pub task: Task,
    /// The plant.
    pub params: QuadParams,
    /// Physics time stepping.
    pub physics: PhysicsConfig,
    /// Reward weights.
    pub reward: RewardWeights,
    /// Flight volume and tracking-loss limit.
    pub volume: FlightVolume,
    /// Sensor noise, off by default.
    pub sensor_noise: Option<SensorNoise>,
}

impl EnvConfig {
    /// The default configuration for a task.
    pub fn new(task: Task) -> Self {
        Self {
            task,
            params: QuadParams::default(),
            physics: PhysicsConfig::default(),
            reward: RewardWeights::default(),
            volume: FlightVolume::default(),
            sensor_noise: None,
        }
    }

    /// Validates every part.
    pub fn validate(&self) -> Result<()> {
        self.params.validate()?;
        self.physics.validate()?;
        self.reward.validate()?;
        self.volume.validate()?;
        if let Some(noise) = &self.sensor_noise {
            if noise
                .per_component()
                .iter()
                .any(|s| !s.is_finite() || *s < 0.0)
            {
                return Err(Error::InvalidParameter(format!(
                    "sensor noise standard deviations must be finite and ≥ 0, got {noise:?}"
                )));
            }
        }
        Ok(())
    }
}

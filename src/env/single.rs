//! The single environment: one quadrotor in its own rapier world.

use crate::error::Result;
use crate::model::{State, Thrust};
use crate::physics::QuadWorld;

use super::config::EnvConfig;
use super::episode::{Episode, Snapshot, StepReport};

/// A Gymnasium-style quadrotor environment: `reset` then `step` until terminated or
/// truncated.
pub struct Env {
    episode: Episode,
    world: QuadWorld,
    last_thrust: Thrust,
}

impl Env {
    /// Builds an environment; `seed` seeds resets that are not given one.
    pub fn new(config: EnvConfig, seed: u64) -> Result<Self> {
        let world = QuadWorld::new(&config.params, &config.physics, 1)?;
        let episode = Episode::new(config, seed)?;
        Ok(Self {
            episode,
            world,
            last_thrust: Thrust::zeros(),
        })
    }

    /// Starts an episode (see [`Episode::reset`]).
    pub fn reset(&mut self, seed: Option<u64>, initial_state: Option<State>) -> Snapshot {
        let start = self.episode.reset(seed, initial_state);
        self.world.set_state(0, &start);
        self.last_thrust = Thrust::zeros();
        self.snapshot(start)
    }

    /// Applies a normalized action for one control period. On error nothing changes.
    pub fn step(&mut self, action: &[f32]) -> Result<(Snapshot, StepReport)> {
        let (action, thrust) = self.episode.prepare_step(action)?;
        Ok(self.step_thrust(&action, thrust))
    }

    /// Applies rotor thrusts (N, already within [0, F_max]) for one control period, with
    /// `action` the normalized action they came from. The episode must be running.
    pub(crate) fn step_thrust(
        &mut self,
        action: &[f32; 4],
        thrust: Thrust,
    ) -> (Snapshot, StepReport) {
        self.world.step(std::slice::from_ref(&thrust));
        let state = self.world.state(0);
        let contact = self.world.ground_contact(0);
        let report = self.episode.finish_step(action, &state, contact);
        self.last_thrust = self.world.applied_thrust(0);
        (self.snapshot(state), report)
    }

    fn snapshot(&mut self, state: State) -> Snapshot {
        self.episode.snapshot(state, self.last_thrust)
    }

    /// The episode driver (reference, time, configuration).
    pub fn episode(&self) -> &Episode {
        &self.episode
    }
}

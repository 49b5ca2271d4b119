//! Recording environment episodes: drives a [`Recorder`] from an environment's resets and
//! steps. An episode begins at reset (with its full reference path) and ends at the next
//! reset or at [`EnvRecording::close`]; one frame is recorded per step, for the state the
//! step started from, exactly as [`crate::rollout::rollout`] records.

use nalgebra::Vector3;

use crate::error::{Error, Result};
use crate::log::{EpisodeMeta, Frame, Recorder};
use crate::model::{State, Thrust};

use super::episode::Episode;

/// The reference path of the episode's current reference, NED m, sampled at the control
/// rate from t = 0 to the truncation time (`max_steps + 1` points).
pub fn reference_path(episode: &Episode) -> Vec<Vector3<f64>> {
    let dt = episode.config().params.dt;
    let reference = episode.reference();
    (0..=episode.max_steps())
        .map(|k| reference.reference(k as f64 * dt).position)
        .collect()
}

/// A recorder attached to an environment.
pub struct EnvRecording {
    recorder: Box<dyn Recorder + Send + Sync>,
    open: bool,
    error: Option<Error>,
}

impl EnvRecording {
    /// Attaches `recorder`; nothing is recorded before the next reset.
    pub fn new(recorder: Box<dyn Recorder + Send + Sync>) -> Self {
        Self {
            recorder,
            open: false,
            error: None,
        }
    }

    /// Ends the open episode, if any, keeping its error for [`Self::close`].
    fn end(&mut self) {
        if self.open {
            self.open = false;
            if let Err(e) = self.recorder.finish() {
                self.error.get_or_insert(e);
            }
        }
    }

    /// Starts recording the episode `episode` has just reset to; `seed` is the last seed
    /// the environment was given.
    pub fn begin(&mut self, episode: &Episode, seed: u64) {
        self.end();
        let path = reference_path(episode);
        self.recorder.begin(&EpisodeMeta {
            scenario: episode.reference().name(),
            controller: "policy",
            seed,
            params: &episode.config().params,
            reference_path: &path,
        });
        self.open = true;
    }

    /// Records the step `step` taken from `state` at time `t` (s) with reference position
    /// `reference` (NED, m), rotor thrusts `thrust` (N) and reward `reward`.
    pub fn record(
        &mut self,
        step: u64,
        t: f64,
        state: &State,
        reference: &Vector3<f64>,
        thrust: &Thrust,
        reward: f64,
    ) {
        if self.open {
            self.recorder.record(&Frame {
                step,
                t,
                state,
                reference,
                thrust,
                reward,
                solve_time: None,
            });
        }
    }

    /// Ends the open episode and returns the first recording error since attaching.
    pub fn close(&mut self) -> Result<()> {
        self.end();
        match self.error.take() {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }
}

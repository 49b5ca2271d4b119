//! Experts at scale: one expert per environment of a batch, labelling every environment's
//! state in parallel, and many whole expert episodes flown in parallel.
//!
//! Both run on rayon's pool (all cores) and give, environment by environment, exactly the
//! floats of their one-at-a-time counterparts ([`ExpertPolicy`], [`rollout_expert`]): each
//! environment's expert is its own controller, and the order of the work does not enter the
//! arithmetic.

use std::sync::Arc;

use rayon::prelude::*;

use super::{rollout_expert, ExpertPolicy, RolloutData};
use crate::control::{Controller, ControllerOptions};
use crate::env::{BatchEnv, EnvConfig, Episode};
use crate::error::{Error, Result};
use crate::model::{State, Thrust};

/// One expert ([`ExpertPolicy`]) per environment of a [`BatchEnv`]: the batch's labels in
/// one call, computed on all cores. Environment i's action equals, bit for bit, that of a
/// single expert asked about environment i alone (episode starts, applied inputs and
/// fallbacks included).
pub struct BatchExpert {
    policies: Vec<ExpertPolicy>,
}

/// Inputs of one [`BatchExpert::act`] call, row-major per environment.
pub struct BatchStates<'a> {
    /// (Measured) states `[x y z φ θ ψ u v w p q r]`, `num_envs × 12` (NED m, rad, FRD m/s,
    /// rad/s); any values, NaN included (the controllers fall back on what they cannot act on).
    pub state: &'a [f64],
    /// Episode times, s, `num_envs`.
    pub t: &'a [f64],
    /// Rotor thrusts applied over the last step (N, `num_envs × 4`; `info["thrust"]`), or
    /// `None` to keep what each expert was told by [`BatchExpert::observe`] or, failing
    /// that, its own last output.
    pub applied: Option<&'a [f64]>,
    /// Rotor speeds now (rad/s, `num_envs × 4`; `info["rotor_speed"]`), or `None`: on a
    /// plant with lagging motors each expert plans from them (see
    /// [`ExpertPolicy::measure_rotor_speed`]).
    pub rotor_speed: Option<&'a [f64]>,
}

/// Outputs of one [`BatchExpert::act`] call, row-major per environment.
pub struct BatchActions<'a> {
    /// Actions in the environment's action mode, each in [−1, 1], `num_envs × 4`.
    pub action: &'a mut [f32],
    /// The planned rotor thrusts behind them, N, `num_envs × 4`.
    pub plan: &'a mut [f64],
}

fn rows(what: &str, len: usize, n: usize, width: usize) -> Result<()> {
    if len == n * width {
        Ok(())
    } else {
        Err(Error::InvalidParameter(format!(
            "{what} must hold {n} environments × {width} values, got {len} values"
        )))
    }
}

impl BatchExpert {
    /// `num_envs` experts `name` for environments of `config` (see [`ExpertPolicy::new`]).
    pub fn new(
        name: &str,
        config: &EnvConfig,
        options: &ControllerOptions,
        known_plant: bool,
        num_envs: usize,
    ) -> Result<Self> {
        let policies = (0..num_envs)
            .into_par_iter()
            .map(|_| ExpertPolicy::new(name, config, options, known_plant))
            .collect::<Result<Vec<_>>>()?;
        Ok(Self { policies })
    }

    /// Number of environments (one expert each).
    pub fn num_envs(&self) -> usize {
        self.policies.len()
    }

    /// Every environment's action for its state in `states`, tracking the reference of its
    /// current episode in `env`, written into `out`. Each expert starts afresh at its
    /// environment's episode start, as [`ExpertPolicy::act`] does.
    pub fn act(
        &mut self,
        env: &BatchEnv,
        states: &BatchStates,
        out: &mut BatchActions,
    ) -> Result<()> {
        let n = self.policies.len();
        if env.num_envs() != n {
            return Err(Error::InvalidParameter(format!(
                "the expert was made for {n} environments, the batch has {}",
                env.num_envs()
            )));
        }
        rows("states", states.state.len(), n, 12)?;
        rows("times", states.t.len(), n, 1)?;
        if let Some(applied) = states.applied {
            rows("applied thrusts", applied.len(), n, 4)?;
        }
        if let Some(speed) = states.rotor_speed {
            rows("rotor speeds", speed.len(), n, 4)?;
        }
        rows("actions", out.action.len(), n, 4)?;
        rows("plans", out.plan.len(), n, 4)?;
        let episodes: Vec<&Episode> = env.episodes().collect();
        self.policies
            .par_iter_mut()
            .zip(episodes.par_iter())
            .zip(out.action.par_chunks_mut(4))
            .zip(out.plan.par_chunks_mut(4))
            .enumerate()
            .try_for_each(|(i, (((policy, episode), action), plan))| {
                let state = State::from_column_slice(&states.state[i * 12..(i + 1) * 12]);
                let applied = states
                    .applied
                    .map(|a| Thrust::from_column_slice(&a[i * 4..(i + 1) * 4]));
                if let Some(speed) = states.rotor_speed {
                    let w = &speed[i * 4..(i + 1) * 4];
                    policy.measure_rotor_speed(&[w[0], w[1], w[2], w[3]]);
                }
                let (a, p) = policy.act_applied(episode, &state, states.t[i], applied)?;
                action.copy_from_slice(&a);
                plan.copy_from_slice(p.as_slice());
                Ok(())
            })
    }

    /// Reports the rotor thrusts (N, `num_envs × 4`) applied since the last action (see
    /// [`ExpertPolicy::observe`]).
    pub fn observe(&mut self, applied: &[f64]) -> Result<()> {
        rows("applied thrusts", applied.len(), self.policies.len(), 4)?;
        for (policy, f) in self.policies.iter_mut().zip(applied.chunks_exact(4)) {
            policy.observe(&Thrust::from_column_slice(f));
        }
        Ok(())
    }

    /// Forgets every expert's previous input, estimate and diagnostics.
    pub fn reset(&mut self) {
        self.policies.iter_mut().for_each(ExpertPolicy::reset);
    }

    /// Environment i's controller (its diagnostics), in batch order.
    pub fn controllers(&self) -> impl Iterator<Item = &dyn Controller> {
        self.policies.iter().map(ExpertPolicy::controller)
    }
}

/// One whole expert episode to fly: the environment configuration and the seed.
#[derive(Clone, Debug)]
pub struct RolloutJob {
    /// The environment (task, scenario, plant); shared between the jobs that fly it.
    pub config: Arc<EnvConfig>,
    /// The episode's seed (as [`rollout_expert`] takes it).
    pub seed: u64,
}

/// Flies every job with a fresh expert `name` on all cores; result k equals, bit for bit,
/// `rollout_expert(&jobs[k].config, name, options, jobs[k].seed)` (solve times, which are
/// wall-clock measurements, aside).
pub fn rollout_many(
    jobs: &[RolloutJob],
    name: &str,
    options: &ControllerOptions,
) -> Result<Vec<RolloutData>> {
    jobs.par_iter()
        .with_max_len(1)
        .map(|job| rollout_expert(&job.config, name, options, job.seed))
        .collect()
}

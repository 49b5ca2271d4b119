//! Experts acting in environments: whole expert episodes inside Rust (an environment, a
//! controller and a recorder), one at a time or many in parallel, and experts that label
//! the states of a single environment or of a whole batch.

mod batch;
mod policy;
mod stack;

pub use batch::{rollout_many, BatchActions, BatchExpert, BatchStates, RolloutJob};
pub use policy::{make_expert, ExpertActions, ExpertPolicy};
pub use stack::StackedRollouts;

use nalgebra::Vector3;

use crate::control::{Controller, ControllerOptions};
use crate::env::recording::reference_path;
use crate::env::{thrust_to_action, Env, EnvConfig, Episode, Snapshot, StepReport};
use crate::error::{Error, Result};
use crate::flight::ActionMode;
use crate::log::{EpisodeMeta, Frame, NullRecorder, Recorder};
use crate::model::{State, Thrust};

/// Per-step arrays of one rollout. Row k holds the state at t_k = k Ts, the reference
/// there, the thrust the controller applied from it, the reward of that step and the
/// controller's solve time.
#[derive(Clone, Debug, Default)]
pub struct RolloutData {
    /// Times t_k, s.
    pub t: Vec<f64>,
    /// True states at t_k.
    pub state: Vec<State>,
    /// Reference positions at t_k, NED, m.
    pub reference: Vec<Vector3<f64>>,
    /// Applied rotor thrusts from t_k, N.
    pub thrust: Vec<Thrust>,
    /// Rewards of the steps from t_k.
    pub reward: Vec<f64>,
    /// Controller solve times, s.
    pub solve_time: Vec<f64>,
    /// The state after the last step.
    pub final_state: State,
    /// Whether the episode terminated early (crash, volume, tracking loss).
    pub terminated: bool,
    /// Why, if it did.
    pub termination: Option<&'static str>,
    /// Number of steps where the controller fell back to its safe law.
    pub fallbacks: usize,
}

impl RolloutData {
    /// RMS position error per axis (m), over every sample.
    pub fn rms(&self) -> [f64; 3] {
        let n = self.t.len().max(1) as f64;
        let mut sum = [0.0; 3];
        for (s, r) in self.state.iter().zip(&self.reference) {
            for (k, acc) in sum.iter_mut().enumerate() {
                *acc += (s[k] - r[k]).powi(2);
            }
        }
        sum.map(|v| (v / n).sqrt())
    }

    /// Appends the step from `snap` (the state and reference at t_k) to `next`: the thrust
    /// applied over it (N), its reward and the controller's `solve_time` (s). Returns
    /// whether it ended the episode early, recording why.
    fn push_step(
        &mut self,
        snap: &Snapshot,
        next: &Snapshot,
        report: &StepReport,
        solve_time: f64,
    ) -> bool {
        self.t.push(snap.t);
        self.state.push(snap.state);
        self.reference.push(snap.reference);
        self.thrust.push(next.thrust);
        self.reward.push(report.reward);
        self.solve_time.push(solve_time);
        if report.terminated {
            self.terminated = true;
            self.termination = report.cause.map(|c| c.as_str());
        }
        report.terminated
    }
}

/// Begins `recorder`'s episode of `env` (just reset with `seed`) flown by `controller`.
fn begin_recording(
    env: &Env,
    config: &EnvConfig,
    controller: &dyn Controller,
    seed: u64,
    recorder: &mut dyn Recorder,
) {
    let path = reference_path(env.episode());
    recorder.begin(&EpisodeMeta {
        scenario: env.episode().reference().name(),
        controller: controller.name(),
        seed,
        params: &config.params,
        reference_path: &path,
    });
}

/// The rotor thrusts (N) `controller` plans from the measured state of `snap` at its time
/// t (s) on `episode`'s reference; refuses a non-finite thrust.
fn finite_act(
    controller: &mut dyn Controller,
    snap: &Snapshot,
    episode: &Episode,
) -> Result<Thrust> {
    let thrust = controller.act(&snap.measurement, snap.t, episode.reference());
    if thrust.iter().any(|f| !f.is_finite()) {
        return Err(Error::Numerical(format!(
            "controller {} produced a non-finite thrust at t = {} s",
            controller.name(),
            snap.t
        )));
    }
    Ok(thrust)
}

/// Flies one episode of `config` with `controller` from the task's own start (seeded by
/// `seed`), recording every step.
pub fn rollout(
    config: &EnvConfig,
    controller: &mut dyn Controller,
    seed: u64,
    recorder: &mut dyn Recorder,
) -> Result<RolloutData> {
    let mut env = Env::new(config.clone(), seed)?;
    let mut snap = env.reset(Some(seed), None);
    controller.reset();
    let steps = env.episode().max_steps() as usize;
    begin_recording(&env, config, controller, seed, recorder);
    let mut data = RolloutData::default();
    // The default plant in motor mode takes the planned thrusts exactly; other modes, a
    // delay or a randomized plant go through the environment's action path.
    let direct = config.action.mode == ActionMode::Motor
        && config.action_delay == 0
        && config.randomization.is_empty();
    let mut actions = ExpertActions::new(config);
    for step in 0..steps {
        let thrust = finite_act(controller, &snap, env.episode())?;
        let diag = controller.diagnostics();
        let (next, report) = if direct {
            env.step_thrust(&thrust_to_action(&thrust, config.params.f_max), thrust)
        } else {
            env.step(&actions.action_for(controller, &thrust, &snap.measurement, 1.0))?
        };
        recorder.record(&Frame {
            step: step as u64,
            t: snap.t,
            state: &snap.state,
            reference: &snap.reference,
            thrust: &next.thrust,
            reward: report.reward,
            solve_time: Some(diag.last_solve_time),
        });
        let ended = data.push_step(&snap, &next, &report, diag.last_solve_time);
        // What the rotors really did is the controller's previous input.
        controller.observe(&next.thrust);
        snap = next;
        if ended {
            break;
        }
    }
    data.final_state = snap.state;
    data.fallbacks = controller.diagnostics().fallback_count;
    recorder.finish()?;
    Ok(data)
}

/// One episode of `config` (seeded by `seed`) flown by an [`ExpertPolicy`] through the
/// environment's action path, told the rotor thrusts applied over each step: what a user's
/// `action = expert(obs, info)` loop does. With `known_plant` the expert plans on each
/// episode's true (randomized) plant, otherwise on the nominal one. Solve times are not
/// recorded (zero).
pub fn rollout_policy(
    config: &EnvConfig,
    name: &str,
    options: &ControllerOptions,
    known_plant: bool,
    seed: u64,
) -> Result<RolloutData> {
    fly_policy(config, name, options, known_plant, seed, false)
}

/// [`rollout_policy`] as a user's `action = expert(obs, info)` loop flies it: before each
/// action the expert is also told the rotor speeds now (`info["rotor_speed"]`,
/// [`ExpertPolicy::measure_rotor_speed`]), which on lagging motors it plans from.
pub fn rollout_user_loop(
    config: &EnvConfig,
    name: &str,
    options: &ControllerOptions,
    known_plant: bool,
    seed: u64,
) -> Result<RolloutData> {
    fly_policy(config, name, options, known_plant, seed, true)
}

/// The loop of [`rollout_policy`] and [`rollout_user_loop`]: `rotor_speeds` tells the
/// expert the rotor speeds before each action.
fn fly_policy(
    config: &EnvConfig,
    name: &str,
    options: &ControllerOptions,
    known_plant: bool,
    seed: u64,
    rotor_speeds: bool,
) -> Result<RolloutData> {
    let mut policy = ExpertPolicy::new(name, config, options, known_plant)?;
    let mut env = Env::new(config.clone(), seed)?;
    let mut snap = env.reset(Some(seed), None);
    let mut data = RolloutData::default();
    let mut applied = None;
    for _ in 0..env.episode().max_steps() {
        if rotor_speeds {
            policy.measure_rotor_speed(&snap.rotor_speed);
        }
        let (action, _) = policy.act_applied(env.episode(), &snap.measurement, snap.t, applied)?;
        let (next, report) = env.step(&action)?;
        let ended = data.push_step(&snap, &next, &report, 0.0);
        applied = Some(next.thrust);
        snap = next;
        if ended {
            break;
        }
    }
    data.final_state = snap.state;
    data.fallbacks = policy.controller().diagnostics().fallback_count;
    Ok(data)
}

/// [`rollout`] with the expert built by name and no recording.
pub fn rollout_expert(
    config: &EnvConfig,
    name: &str,
    options: &ControllerOptions,
    seed: u64,
) -> Result<RolloutData> {
    let mut controller = make_expert(name, config, options)?;
    rollout(config, controller.as_mut(), seed, &mut NullRecorder)
}

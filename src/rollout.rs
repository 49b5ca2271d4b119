//! Whole expert episodes inside Rust: an environment, a controller and a recorder.

use nalgebra::Vector3;

use crate::control::{make_controller, Controller, ControllerOptions, Observed};
use crate::env::recording::reference_path;
use crate::env::{thrust_to_action, Env, EnvConfig, Task};
use crate::error::{Error, Result};
use crate::flight::{plan_to_action, ActionMode, FlightController};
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
}

/// An expert acting in an environment: the controller, the mapping of its plan onto the
/// environment's action mode and, for a privileged expert (`known_plant`), a controller
/// rebuilt on each episode's true plant instead of the nominal one.
///
/// **Episodes.** The expert starts afresh by itself at every new episode: when it is asked
/// to act at the first step of an episode (the episode's step counter is 0), or when the
/// step counter or the time went back since its last call (the environment was reset), it
/// resets its controller first — previous input, state estimate and solve-time record — so
/// its first action equals a freshly made expert's, bit for bit.
///
/// **Applied input.** Within an episode the input applied over the last step (reported
/// by [`ExpertPolicy::observe`] or passed to [`ExpertPolicy::act_applied`]; under DAgger a
/// student's) replaces the expert's own last output as its previous input and as its
/// observer's prediction input (see [`Controller::observe`]). Ask it once per step.
pub struct ExpertPolicy {
    name: String,
    options: ControllerOptions,
    config: EnvConfig,
    known_plant: bool,
    /// The plant the controller was built on.
    plant: crate::model::QuadParams,
    controller: Box<dyn Controller>,
    actions: ExpertActions,
    /// (episode step counter, t) of the last call.
    last_call: Option<(u64, f64)>,
    /// Applied thrust (N, the episode's plant) reported since the last call.
    applied: Option<Thrust>,
}

impl ExpertPolicy {
    /// The expert `name` for environments of `config`; with `known_plant` it plans on each
    /// episode's true plant (a privileged expert), otherwise on the nominal plant.
    pub fn new(
        name: &str,
        config: &EnvConfig,
        options: &ControllerOptions,
        known_plant: bool,
    ) -> Result<Self> {
        Ok(Self {
            name: name.to_string(),
            options: options.clone(),
            config: config.clone(),
            known_plant,
            plant: config.params.clone(),
            controller: make_expert(name, config, options)?,
            actions: ExpertActions::new(config),
            last_call: None,
            applied: None,
        })
    }

    /// The (normalized action, planned thrust in N) for the (measured) `state` at `t` (s) in
    /// `episode`, tracking its reference. Every state gives a finite action in [−1, 1]⁴: a
    /// state the controller cannot act on (non-finite, beyond its pitch guard) gets the
    /// fallback law's, counted in the diagnostics.
    pub fn act(
        &mut self,
        episode: &crate::env::Episode,
        state: &State,
        t: f64,
    ) -> Result<([f32; 4], Thrust)> {
        let true_params = &episode.plant().params;
        if self.known_plant && *true_params != self.plant {
            let mut config = self.config.clone();
            config.params = true_params.clone();
            self.controller = make_expert(&self.name, &config, &self.options)?;
            self.plant = true_params.clone();
        }
        let step = episode.steps();
        let new_episode = match self.last_call {
            None => true,
            Some((last_step, last_t)) => step == 0 || step < last_step || t < last_t,
        };
        let applied = self.applied.take();
        if new_episode {
            // Nothing has been applied in this episode yet.
            self.controller.reset();
        } else if let Some(f) = applied {
            // The applied thrust in the newtons of the plant the controller plans on (the
            // action is the fraction of the true plant's f_max).
            let scale = self.plant.f_max / true_params.f_max;
            self.controller
                .observe(&if scale != 1.0 { f * scale } else { f });
        }
        self.last_call = Some((step, t));
        let plan = self.controller.act(state, t, episode.reference());
        // Commands are fractions of the thrust bound: a plan in the true plant's newtons
        // maps onto the nominal scale the action modes use.
        let nominal_plan = if self.plant.f_max != self.config.params.f_max {
            plan * (self.config.params.f_max / self.plant.f_max)
        } else {
            plan
        };
        let mut action = self.actions.action(&nominal_plan, state);
        for a in &mut action {
            *a = if a.is_finite() {
                a.clamp(-1.0, 1.0)
            } else {
                0.0
            };
        }
        Ok((action, plan))
    }

    /// [`ExpertPolicy::act`] after reporting `applied`, the rotor thrusts (N) applied over
    /// the last step (e.g. `info["thrust"]`); `None` keeps what was reported by
    /// [`ExpertPolicy::observe`] or, failing that, the expert's own last output.
    pub fn act_applied(
        &mut self,
        episode: &crate::env::Episode,
        state: &State,
        t: f64,
        applied: Option<Thrust>,
    ) -> Result<([f32; 4], Thrust)> {
        if let Some(f) = applied {
            self.observe(&f);
        }
        self.act(episode, state, t)
    }

    /// Reports the rotor thrusts (N, in the episode's plant) applied since the last action
    /// (a student's under DAgger); the next action within the episode takes them as the
    /// previous input. Ignored at the first step of an episode.
    pub fn observe(&mut self, applied: &Thrust) {
        if applied.iter().all(|v| v.is_finite()) {
            self.applied = Some(*applied);
        }
    }

    /// Forgets the previous input, the estimate and the diagnostics.
    pub fn reset(&mut self) {
        self.controller.reset();
        self.last_call = None;
        self.applied = None;
    }

    /// The controller.
    pub fn controller(&self) -> &dyn Controller {
        self.controller.as_ref()
    }
}

/// Turns an expert's planned rotor thrusts into the action of the environment's action
/// mode that makes its inner loops reproduce the plan (see [`plan_to_action`]).
#[derive(Clone, Debug)]
pub struct ExpertActions {
    mode: ActionMode,
    limits: crate::flight::CommandLimits,
    inner_loops: FlightController,
}

impl ExpertActions {
    /// The mapping for environments of `config`.
    pub fn new(config: &EnvConfig) -> Self {
        Self {
            mode: config.action.mode,
            limits: config.action.limits,
            inner_loops: FlightController::new(
                &config.params,
                &config.action.gains,
                config.params.dt / config.physics.substeps as f64,
            ),
        }
    }

    /// The action (each in [−1, 1]) for the planned thrusts `plan` (N) from `state`.
    pub fn action(&self, plan: &Thrust, state: &State) -> [f32; 4] {
        match self.mode {
            ActionMode::Motor => thrust_to_action(plan, self.inner_loops.params().f_max),
            mode => plan_to_action(mode, &self.limits, &self.inner_loops, plan, state),
        }
    }
}

/// Builds the expert `name` for the environment configuration `config`: the controller
/// with its per-scenario defaults and `options`, behind a Kalman observer when the
/// environment has sensor noise.
pub fn make_expert(
    name: &str,
    config: &EnvConfig,
    options: &ControllerOptions,
) -> Result<Box<dyn Controller>> {
    let scenario = match config.task {
        Task::Track(s) => s.as_str(),
        Task::Hover => "hover",
    };
    let controller = make_controller(name, scenario, &config.params, options)?;
    Ok(match &config.noise() {
        Some(noise) => Box::new(Observed::new(
            controller,
            &config.params,
            &noise.per_component(),
        )?),
        None => controller,
    })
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
    let path = reference_path(env.episode());
    recorder.begin(&EpisodeMeta {
        scenario: env.episode().reference().name(),
        controller: controller.name(),
        seed,
        params: &config.params,
        reference_path: &path,
    });
    let mut data = RolloutData::default();
    // The default plant in motor mode takes the planned thrusts exactly; other modes, a
    // delay or a randomized plant go through the environment's action path.
    let direct = config.action.mode == ActionMode::Motor
        && config.action_delay == 0
        && config.randomization.is_empty();
    let actions = ExpertActions::new(config);
    for step in 0..steps {
        let thrust = controller.act(&snap.measurement, snap.t, env.episode().reference());
        if thrust.iter().any(|f| !f.is_finite()) {
            return Err(Error::Numerical(format!(
                "controller {} produced a non-finite thrust at t = {} s",
                controller.name(),
                snap.t
            )));
        }
        let diag = controller.diagnostics();
        let (next, report) = if direct {
            env.step_thrust(&thrust_to_action(&thrust, config.params.f_max), thrust)
        } else {
            env.step(&actions.action(&thrust, &snap.measurement))?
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
        data.t.push(snap.t);
        data.state.push(snap.state);
        data.reference.push(snap.reference);
        data.thrust.push(next.thrust);
        data.reward.push(report.reward);
        data.solve_time.push(diag.last_solve_time);
        // What the rotors really did is the controller's previous input.
        controller.observe(&next.thrust);
        snap = next;
        if report.terminated {
            data.terminated = true;
            data.termination = report.cause.map(|c| c.as_str());
            break;
        }
    }
    data.final_state = snap.state;
    data.fallbacks = controller.diagnostics().fallback_count;
    recorder.finish()?;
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

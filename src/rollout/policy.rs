//! One expert acting in an environment's action space, episode after episode.

use crate::control::{make_controller_for, Actuators, Controller, ControllerOptions, Observed};
use crate::env::plant::Plant;
use crate::env::{thrust_to_action, EnvConfig};
use crate::error::Result;
use crate::flight::{
    plan_to_action, plan_to_firmware_action, ActionMode, FirmwareTracker, FlightController,
};
use crate::model::{State, Thrust};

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
///
/// **Measured rotor speeds.** On a plant with lagging motors the rotor speeds reported by
/// [`ExpertPolicy::measure_rotor_speed`] (`info["rotor_speed"]`), turned into thrusts with
/// the episode's thrust coefficient (F = k_f ω²), replace the controller's own estimate of
/// the rotor thrusts ([`Controller::set_rotor_thrust`]): under DAgger it plans from the
/// plant's rotors, not from the echo of its own commands. At an episode's first step the
/// rotors are at the hover the controller starts from, and the report is not used. Under
/// `inner_loop="crazyflie"` (ctbr, attitude) only their collective, roll and pitch moments
/// replace the estimate's ([`ExpertActions::firmware_yaw`]).
pub struct ExpertPolicy {
    name: String,
    options: ControllerOptions,
    config: EnvConfig,
    known_plant: bool,
    /// The plant the controller was built on.
    plant: crate::model::QuadParams,
    /// The actuators the controller was built on.
    plant_actuators: Actuators,
    controller: Box<dyn Controller>,
    actions: ExpertActions,
    /// (episode step counter, t) of the last call.
    last_call: Option<(u64, f64)>,
    /// Applied thrust (N, the episode's plant) reported since the last call.
    applied: Option<Thrust>,
    /// Rotor speeds (rad/s, now) reported since the last call.
    rotor_speed: Option<[f64; 4]>,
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
            plant_actuators: nominal_actuators(config),
            controller: make_expert(name, config, options)?,
            actions: ExpertActions::new(config),
            last_call: None,
            applied: None,
            rotor_speed: None,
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
        let true_plant = episode.plant();
        let true_params = &true_plant.params;
        let true_actuators = actuators_of(true_plant);
        if self.known_plant
            && (*true_params != self.plant || true_actuators != self.plant_actuators)
        {
            self.rebuild_on(true_params, true_actuators)?;
        }
        let step = episode.steps();
        self.take_reports(step, t, true_params, true_actuators);
        if step > 0 {
            // The firmware's memory follows the action the environment took.
            self.actions.report_applied(episode.last_action());
        }
        self.last_call = Some((step, t));
        let plan = self.controller.act(state, t, episode.reference());
        Ok((self.action_of(&plan, state), plan))
    }

    /// Rebuilds the controller on the true plant `params` with `actuators` (a privileged
    /// expert meeting a new randomized plant).
    fn rebuild_on(
        &mut self,
        params: &crate::model::QuadParams,
        actuators: Actuators,
    ) -> Result<()> {
        let mut config = self.config.clone();
        config.params = params.clone();
        config.physics.effects.motor_time_constant = actuators.motor_time_constant;
        config.action_delay = actuators.action_delay;
        self.controller = make_expert(&self.name, &config, &self.options)?;
        self.plant = params.clone();
        self.plant_actuators = actuators;
        Ok(())
    }

    /// Hands the controller what was reported since the last call, before it acts at
    /// episode step `step` and time `t` (s) on the plant `true_params` with
    /// `true_actuators`: at a new episode it starts afresh; within one it takes the applied
    /// thrust and, on lagging motors, the measured rotor thrusts (F = k_f ω²), both in the
    /// newtons of the plant it plans on.
    fn take_reports(
        &mut self,
        step: u64,
        t: f64,
        true_params: &crate::model::QuadParams,
        true_actuators: Actuators,
    ) {
        let new_episode = match self.last_call {
            None => true,
            Some((last_step, last_t)) => step == 0 || step < last_step || t < last_t,
        };
        let applied = self.applied.take();
        let rotor_speed = self.rotor_speed.take();
        // Thrusts of the episode's plant in the newtons of the plant the controller plans
        // on (the action is the fraction of the true plant's f_max).
        let to_planning = self.plant.f_max / true_params.f_max;
        let planning = |f: Thrust| {
            if to_planning != 1.0 {
                f * to_planning
            } else {
                f
            }
        };
        if new_episode {
            // Nothing has been applied in this episode yet.
            self.controller.reset();
            self.actions.reset();
        } else if let Some(f) = applied {
            self.controller.observe(&planning(f));
        }
        let kf = true_params.thrust_coefficient;
        if let Some(w) = rotor_speed.filter(|_| step > 0 && true_actuators.lags() && kf > 0.0) {
            let rotor = planning(Thrust::from_fn(|i, _| kf * w[i] * w[i]));
            if self.actions.firmware_yaw() {
                self.controller.set_rotor_thrust_keeping_yaw(&rotor);
            } else {
                self.controller.set_rotor_thrust(&rotor);
            }
        }
    }

    /// The normalized action in [−1, 1]⁴ for the plan `plan` (N, the plant the controller
    /// plans on) made from `state`: the plan on the nominal thrust scale through the
    /// action mode, clamped, and 0 where not finite.
    fn action_of(&mut self, plan: &Thrust, state: &State) -> [f32; 4] {
        // Commands are fractions of the thrust bound: a plan in the true plant's newtons
        // maps onto the nominal scale the action modes use.
        let nominal_plan = if self.plant.f_max != self.config.params.f_max {
            plan * (self.config.params.f_max / self.plant.f_max)
        } else {
            *plan
        };
        let scale = self.config.params.f_max / self.plant.f_max;
        let mut action =
            self.actions
                .action_for(self.controller.as_ref(), &nominal_plan, state, scale);
        for a in &mut action {
            *a = if a.is_finite() {
                a.clamp(-1.0, 1.0)
            } else {
                0.0
            };
        }
        action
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

    /// Reports the rotor speeds (rad/s) measured now, at the state of the next action
    /// (`info["rotor_speed"]`); on a plant with lagging motors the next action within the
    /// episode plans from them (see the type's documentation). Non-finite speeds are
    /// ignored.
    pub fn measure_rotor_speed(&mut self, omega: &[f64; 4]) {
        if omega.iter().all(|v| v.is_finite()) {
            self.rotor_speed = Some(*omega);
        }
    }

    /// Forgets the previous input, the estimate and the diagnostics.
    pub fn reset(&mut self) {
        self.controller.reset();
        self.actions.reset();
        self.last_call = None;
        self.applied = None;
        self.rotor_speed = None;
    }

    /// The controller.
    pub fn controller(&self) -> &dyn Controller {
        self.controller.as_ref()
    }
}

/// Turns an expert's planned rotor thrusts into the action of the environment's action
/// mode that makes its inner loops reproduce the plan (see [`plan_to_action`]).
///
/// Under `inner_loop="crazyflie"` (ctbr and attitude) it follows the firmware controller's
/// memory from the actions it sends ([`FirmwareTracker`]) and inverts the firmware with it
/// ([`plan_to_firmware_action`]); it then holds one episode's history: [`Self::reset`] it
/// at an episode's start, and ask it once per step.
#[derive(Clone, Debug)]
pub struct ExpertActions {
    mode: ActionMode,
    limits: crate::flight::CommandLimits,
    inner_loops: FlightController,
    /// The firmware controller's memory, under `inner_loop="crazyflie"` (not in motor mode).
    firmware: Option<FirmwareTracker>,
}

impl ExpertActions {
    /// The mapping for environments of `config`, through the inner loops it flies
    /// (`inner_loop=`).
    pub fn new(config: &EnvConfig) -> Self {
        let a = &config.action;
        let substep = config.params.dt / config.physics.substeps as f64;
        let inner_loops = FlightController::with_loop(
            a.inner_loop,
            &config.params,
            &a.gains,
            &a.firmware,
            substep,
        )
        // Only a plus-layout airframe refuses the firmware's loop, and a validated
        // configuration has none: keep rotorgym's loops if it ever did.
        .unwrap_or_else(|_| FlightController::new(&config.params, &a.gains, substep));
        let firmware = (inner_loops.kind() == crate::flight::InnerLoop::Crazyflie
            && a.mode != ActionMode::Motor)
            .then(|| FirmwareTracker::new(&inner_loops, a.mode, config.action_delay));
        Self {
            mode: a.mode,
            limits: a.limits,
            inner_loops,
            firmware,
        }
    }

    /// Whether the rotors' yaw moment is the Crazyflie firmware's own (its yaw-angle loop,
    /// `inner_loop="crazyflie"` in ctbr and attitude), not the plan's: the expert then
    /// plans from the measured rotors' collective, roll and pitch moments only
    /// ([`Controller::set_rotor_thrust_keeping_yaw`]).
    pub fn firmware_yaw(&self) -> bool {
        self.firmware.is_some()
    }

    /// Forgets the episode's history (the firmware's memory as followed).
    pub fn reset(&mut self) {
        if let Some(f) = &mut self.firmware {
            f.reset();
        }
    }

    /// Reports the action the environment took at the last step (a student's under
    /// DAgger), for the firmware's memory to follow it instead of this mapping's own.
    pub fn report_applied(&mut self, action: &[f32; 4]) {
        if let Some(f) = &mut self.firmware {
            f.report_applied(action);
        }
    }

    /// The action (each in [−1, 1]) for the planned thrusts `plan` (N) from `state`, for
    /// instantaneous thrust.
    pub fn action(&mut self, plan: &Thrust, state: &State) -> [f32; 4] {
        self.inverse(plan, state, state, None)
    }

    /// The action for the plan `plan` (N, on the nominal thrust scale) that `controller`
    /// has just made from `state`: for a controller planning with lagging motors, the
    /// inverse at the (predicted) state and rotor thrusts it planned for
    /// ([`Controller::planned_for`]; its thrusts times `scale` put them on the nominal scale).
    pub fn action_for(
        &mut self,
        controller: &dyn Controller,
        plan: &Thrust,
        state: &State,
        scale: f64,
    ) -> [f32; 4] {
        match (self.mode, controller.planned_for()) {
            (ActionMode::Motor, _) | (_, None) => self.action(plan, state),
            (_, Some((x, rotor))) => {
                let rotor = if scale != 1.0 { rotor * scale } else { rotor };
                self.inverse(plan, state, &x, Some(&rotor))
            }
        }
    }

    /// The inverse of the plan `plan` at the state `x` it was planned for (with the rotor
    /// thrusts `rotor` of lagging motors), `state` being the state measured now.
    fn inverse(
        &mut self,
        plan: &Thrust,
        state: &State,
        x: &State,
        rotor: Option<&Thrust>,
    ) -> [f32; 4] {
        let (mode, limits, fc) = (self.mode, &self.limits, &self.inner_loops);
        match (mode, &mut self.firmware) {
            (ActionMode::Motor, _) => thrust_to_action(plan, fc.params().f_max),
            (_, None) => plan_to_action(mode, limits, fc, plan, x, rotor),
            (_, Some(fw)) => {
                fw.catch_up(fc, mode, limits, state);
                let a = plan_to_firmware_action(mode, limits, fc, plan, x, rotor, fw.memory());
                fw.sent(state, &a);
                a
            }
        }
    }
}

/// The actuators of `plant`: its motor time constant and action delay.
pub fn actuators_of(plant: &Plant) -> Actuators {
    Actuators {
        motor_time_constant: plant.effects.motor_time_constant,
        action_delay: plant.action_delay,
    }
}

/// The actuators of the nominal plant of `config`.
fn nominal_actuators(config: &EnvConfig) -> Actuators {
    actuators_of(&config.nominal_plant())
}

/// The plant the experts plan on: the nominal one, with its rotor thrust bound lowered to
/// what the Crazyflie firmware's controller lets a rotor give on average under
/// `inner_loop="crazyflie"` (its largest thrust set point, 60000 of 65535 × `THRUST_MAX`).
fn planning_params(config: &EnvConfig) -> crate::model::QuadParams {
    let mut params = config.params.clone();
    if config.action.inner_loop == crate::flight::InnerLoop::Crazyflie
        && config.action.mode != ActionMode::Motor
    {
        let fw = &config.action.firmware;
        let ceiling = fw.thrust_max * crate::flight::crazyflie::SETPOINT_THRUST_MAX
            / crate::flight::crazyflie::MOTOR_COMMAND_MAX;
        params.f_max = params.f_max.min(ceiling);
    }
    params
}

/// Builds the expert `name` for the environment configuration `config`: the controller
/// with its per-scenario defaults and `options`, planning with the configuration's motor
/// lag and action delay ([`make_controller_for`]), behind a Kalman observer when the
/// environment has sensor noise.
pub fn make_expert(
    name: &str,
    config: &EnvConfig,
    options: &ControllerOptions,
) -> Result<Box<dyn Controller>> {
    let controller = make_controller_for(
        name,
        config.task.as_str(),
        &planning_params(config),
        &nominal_actuators(config),
        options,
    )?;
    Ok(match &config.noise() {
        Some(noise) => Box::new(Observed::new(
            controller,
            &config.params,
            &noise.per_component(),
        )?),
        None => controller,
    })
}

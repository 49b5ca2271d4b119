//! Environment configuration: task, plant, physics, reward and limits.

use rand::SeedableRng;

use crate::airframe::airframe;
use crate::error::{Error, Result};
use crate::flight::{
    ActionMode, CommandLimits, CrazyflieGains, InnerLoop, InnerLoopGains, LoopVariation,
};
use crate::model::state::idx;
use crate::model::QuadParams;
use crate::physics::battery::BatterySpec;
use crate::physics::PhysicsConfig;
use crate::scenario::RandomLimits;
use crate::sensing::{EstimatorSpec, ImuSpec};

use super::plant::Plant;
use super::randomize::Randomization;

use super::reward::RewardWeights;
use super::task::Task;
use super::termination::FlightVolume;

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

/// How actions are interpreted and tracked (`action_mode=` and the inner loops).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ActionConfig {
    /// The action mode.
    pub mode: ActionMode,
    /// What an action of ±1 means in `ctbr` and `attitude`.
    pub limits: CommandLimits,
    /// Inner-loop gains of `ctbr` and `attitude` (rotorgym's loops).
    pub gains: InnerLoopGains,
    /// Which inner loops track `ctbr` and `attitude` (`inner_loop=`).
    pub inner_loop: InnerLoop,
    /// The Crazyflie firmware controller's settings (`inner_loop="crazyflie"`).
    pub firmware: CrazyflieGains,
}

/// Full configuration of an environment.
#[derive(Clone, Debug, PartialEq)]
pub struct EnvConfig {
    /// The task.
    pub task: Task,
    /// The airframe preset the plant started from (`"thesis"` or `"cf2x"`).
    pub airframe: &'static str,
    /// The nominal plant.
    pub params: QuadParams,
    /// Physics time stepping and the nominal plant effects.
    pub physics: PhysicsConfig,
    /// Reward weights.
    pub reward: RewardWeights,
    /// Flight volume and tracking-loss limit.
    pub volume: FlightVolume,
    /// Sensor-noise scale of [`SensorNoise::scaled`] (0 = off, the default).
    pub sensor_noise: f64,
    /// Action mode, limits and inner-loop gains.
    pub action: ActionConfig,
    /// Transport delay of the action, whole control steps (0 = none).
    pub action_delay: usize,
    /// Latency of the observation, whole control steps (0 = none): the observation returned
    /// after step k is the one of step k − d (the reset's until then); `info` stays the
    /// truth of step k. At most [`MAX_OBSERVATION_DELAY`].
    pub observation_delay: usize,
    /// The IMU (`imu=`; `None` = the inner loops and the observation read the true body
    /// rates, the default).
    pub imu: Option<ImuSpec>,
    /// The state estimator (`estimator=`; `None` = the observation is built from the true
    /// state, or the `sensor_noise` measurement, the default).
    pub estimator: Option<EstimatorSpec>,
    /// The battery (`battery=`; `None` = the rotors' thrust bound is `f_max` alone, the
    /// default).
    pub battery: Option<BatterySpec>,
    /// Domain randomization of each episode's plant (empty by default).
    pub randomization: Randomization,
    /// The envelope `random` references are drawn within (Track `random` only).
    pub random_limits: RandomLimits,
}

/// Largest observation delay, control steps (1 s at the thesis's 10 ms step).
pub const MAX_OBSERVATION_DELAY: usize = 100;

/// Largest number of environments in one batch.
pub const MAX_NUM_ENVS: usize = 1 << 17;
/// Hover must stay feasible with this margin for every plant randomization can draw:
/// 4 f_max > margin · m g.
pub const HOVER_MARGIN: f64 = 1.2;

impl EnvConfig {
    /// The default configuration for a task: the thesis airframe.
    pub fn new(task: Task) -> Self {
        Self::for_airframe(task, "thesis").expect("the thesis preset exists")
    }

    /// The configuration of the airframe preset `name` for a task.
    pub fn for_airframe(task: Task, name: &str) -> Result<Self> {
        let a = airframe(name)?;
        let mut physics = PhysicsConfig {
            substeps: a.substeps,
            solver_iterations: a.solver_iterations,
            ..Default::default()
        };
        physics.effects.motor_time_constant = a.motor_time_constant;
        physics.effects.motor_fall_time_constant = a.motor_fall_time_constant;
        Ok(Self {
            task,
            airframe: a.name,
            params: a.params,
            physics,
            reward: RewardWeights::default(),
            volume: FlightVolume::default(),
            sensor_noise: 0.0,
            action: ActionConfig {
                mode: ActionMode::Motor,
                limits: a.limits,
                gains: a.gains,
                inner_loop: InnerLoop::Rotorgym,
                firmware: a.firmware,
            },
            action_delay: 0,
            observation_delay: 0,
            imu: None,
            estimator: None,
            battery: None,
            randomization: Randomization::default(),
            random_limits: RandomLimits::default(),
        })
    }

    /// The substeps the plant's own time scales call for in the configured action mode
    /// ([`crate::physics::substeps`]): [`motor_substeps`] of the nominal plant in `motor`
    /// mode, [`inner_loop_substeps`] with the inner-loop gains and motor time constant in
    /// `ctbr` and `attitude`, or, under `inner_loop="crazyflie"`, whole substeps per
    /// firmware update as its loop's damping asks ([`Self::firmware_substeps`]). Used
    /// whenever `substeps=` is not given.
    ///
    /// [`motor_substeps`]: crate::physics::substeps::motor_substeps
    /// [`inner_loop_substeps`]: crate::physics::substeps::inner_loop_substeps
    pub fn default_substeps(&self) -> usize {
        use crate::physics::substeps::{inner_loop_substeps, motor_substeps};
        match (self.action.mode, self.action.inner_loop) {
            (ActionMode::Motor, _) => motor_substeps(&self.params),
            (_, InnerLoop::Crazyflie) => self.firmware_substeps(),
            _ => inner_loop_substeps(
                &self.params,
                &self.action.gains,
                self.physics.effects.motor_time_constant,
            ),
        }
    }

    /// [`firmware_loop_substeps`] of the firmware's loop on the nominal plant, with the
    /// slower of the motor's rise and fall time constants. Where the firmware's loop cannot
    /// be built (a plus-layout airframe, which [`Self::validate`] refuses), one substep per
    /// firmware update, at least [`motor_substeps`].
    ///
    /// [`firmware_loop_substeps`]: crate::physics::substeps::firmware_loop_substeps
    /// [`motor_substeps`]: crate::physics::substeps::motor_substeps
    fn firmware_substeps(&self) -> usize {
        use crate::physics::substeps::{firmware_loop_substeps, motor_substeps};
        let firmware = &self.action.firmware;
        let e = &self.physics.effects;
        let tau = e.motor_time_constant.max(e.fall_time_constant());
        match crate::flight::CrazyflieLoop::new(&self.params, firmware) {
            Ok(cf) => {
                let gains = cf.equivalent_gains(&self.params);
                firmware_loop_substeps(&self.params, &gains, firmware.loop_rate, tau)
            }
            Err(_) => motor_substeps(&self.params)
                .max((firmware.loop_rate * self.params.dt - 1e-9).ceil() as usize),
        }
    }

    /// The sensor noise, `None` when off.
    pub fn noise(&self) -> Option<SensorNoise> {
        (self.sensor_noise > 0.0).then(|| SensorNoise::scaled(self.sensor_noise))
    }

    /// Whether observations come from a noisy measurement (sensor noise on or randomized,
    /// an IMU or an estimator).
    pub fn has_measurement(&self) -> bool {
        self.sensor_noise > 0.0
            || self.randomization.names().contains(&"sensor_noise")
            || self.imu.is_some()
            || self.estimator.is_some()
    }

    /// Refuses a bad battery model, and one whose rotors cannot lift the nominal plant at
    /// its initial charge (the thrust bound of the battery's thrust curve at the voltage under
    /// the hover load at most the hover thrust).
    fn validate_battery(&self) -> Result<()> {
        let Some(b) = &self.battery else {
            return Ok(());
        };
        b.validate()?;
        let hover = self.params.hover_thrust();
        let v = b.terminal_voltage(b.initial_charge, b.power(4.0 * hover));
        let bound = b.thrust_bound(v);
        if bound <= hover {
            return Err(Error::InvalidParameter(format!(
                "battery: at its initial charge ({v:.2} V under the hover load) each rotor \
                 gives at most {bound:.4} N, not the {hover:.4} N this airframe needs to \
                 hover (the cf2x preset's thrust curve is the Crazyflie's: use \
                 airframe=\"cf2x\" or give battery a thrust_curve)"
            )));
        }
        Ok(())
    }

    /// Refuses bad IMU and estimator models, and either of them with `sensor_noise` (the
    /// older scale keyword is a measurement model of its own; one of the two must be
    /// chosen).
    fn validate_sensing(&self) -> Result<()> {
        if let Some(imu) = &self.imu {
            imu.validate()?;
        }
        if let Some(estimator) = &self.estimator {
            estimator.validate()?;
        }
        let scale_noise =
            self.sensor_noise > 0.0 || self.randomization.names().contains(&"sensor_noise");
        if scale_noise && (self.imu.is_some() || self.estimator.is_some()) {
            return Err(Error::InvalidParameter(
                "sensor_noise cannot be combined with imu= or estimator=: sensor_noise is a \
                 measurement model of its own (white noise on every state component); use \
                 imu= and estimator= alone, or sensor_noise alone"
                    .into(),
            ));
        }
        Ok(())
    }

    /// Whether rotor speeds are known (the thrust coefficient is set).
    pub fn has_rotor_speed(&self) -> bool {
        self.params.thrust_coefficient > 0.0
    }

    /// Steps at which an episode is truncated: the task's duration over the control period.
    pub fn max_steps(&self) -> u64 {
        (self.task.duration() / self.params.dt).round() as u64
    }

    /// The nominal plant: what every episode flies without randomization.
    pub fn nominal_plant(&self) -> Plant {
        Plant {
            params: self.params.clone(),
            effects: self.physics.effects,
            sensor_noise: self.sensor_noise,
            action_delay: self.action_delay,
            inner_loop: LoopVariation::nominal(self.loop_rate()),
        }
    }

    /// Rate of the inner loops, Hz: the firmware's loop rate for `inner_loop="crazyflie"`,
    /// else the physics substep rate (rotorgym's loops run at every substep).
    pub fn loop_rate(&self) -> f64 {
        match self.action.inner_loop {
            InnerLoop::Crazyflie => self.action.firmware.loop_rate,
            InnerLoop::Rotorgym => self.physics.substeps as f64 / self.params.dt,
        }
    }

    /// Validates every part and the checks across parameters.
    pub fn validate(&self) -> Result<()> {
        // The nominal plant: parameters, effects, sensor noise and action delay.
        let nominal = self.nominal_plant();
        nominal.validate()?;
        self.physics.validate()?;
        self.reward.validate()?;
        self.volume.validate()?;
        self.action.limits.validate()?;
        self.action.gains.validate()?;
        self.action.firmware.validate()?;
        if self.action.inner_loop == InnerLoop::Crazyflie
            && self.params.layout != crate::model::RotorLayout::X
        {
            return Err(Error::InvalidParameter(
                "inner_loop=\"crazyflie\" needs rotor_layout=\"x\" (the firmware's legacy \
                 mixer is the X mixer)"
                    .into(),
            ));
        }
        self.validate_sensing()?;
        self.validate_battery()?;
        if self.observation_delay > MAX_OBSERVATION_DELAY {
            return Err(Error::InvalidParameter(format!(
                "observation_delay = {} steps exceeds the maximum of {MAX_OBSERVATION_DELAY}",
                self.observation_delay
            )));
        }
        let lagless = self.physics.effects.motor_time_constant == 0.0;
        if self.action.mode != ActionMode::Motor
            && lagless
            && self.action.gains.rate_damping.iter().any(|d| *d >= 1.0)
        {
            return Err(Error::InvalidParameter(format!(
                "rate_damping {:?} ≥ 1 destabilizes the sampled rate loop when the motors do not \
                 lag (motor_time_constant = 0): use rate_damping < 1 or a motor lag",
                self.action.gains.rate_damping
            )));
        }
        self.randomization.validate(&nominal, HOVER_MARGIN)?;
        self.random_limits.validate()?;
        self.check_volume_holds_the_task()
    }

    /// Refuses a flight volume that does not contain the task's starts and references
    /// (checked on 16 seeded draws of the task, at 200 instants each).
    fn check_volume_holds_the_task(&self) -> Result<()> {
        let v = &self.volume;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
        for _ in 0..16 {
            let (reference, start) = self.task.draw(&self.random_limits, &mut rng);
            let inside = |p: &nalgebra::Vector3<f64>| {
                p.x.abs() <= v.half_width && p.y.abs() <= v.half_width && -p.z <= v.ceiling
            };
            let p0 = nalgebra::Vector3::new(start[idx::X], start[idx::Y], start[idx::Z]);
            if !inside(&p0) {
                return Err(Error::InvalidParameter(format!(
                    "the flight volume (half_width = {} m, ceiling = {} m) does not contain the \
                     start {p0:?} of the {} task",
                    v.half_width,
                    v.ceiling,
                    reference.name()
                )));
            }
            let duration = reference.duration();
            for k in 0..=200 {
                let t = duration * k as f64 / 200.0;
                let p = reference.reference(t).position;
                if !inside(&p) {
                    return Err(Error::InvalidParameter(format!(
                        "the flight volume (half_width = {} m, ceiling = {} m) does not contain \
                         the {} reference at t = {t:.2} s, {p:?}",
                        v.half_width,
                        v.ceiling,
                        reference.name()
                    )));
                }
            }
        }
        Ok(())
    }
}

/// The rapier world of `count` quadrotors of `config`, with the inner loops of its action
/// mode installed.
pub(crate) fn build_world(config: &EnvConfig, count: usize) -> Result<crate::physics::QuadWorld> {
    let mut world = crate::physics::QuadWorld::new(&config.params, &config.physics, count)?;
    if config.action.mode != ActionMode::Motor {
        world.set_flight_controller(Some(crate::flight::FlightController::with_loop(
            config.action.inner_loop,
            &config.params,
            &config.action.gains,
            &config.action.firmware,
            world.substep(),
        )?));
    }
    Ok(world)
}

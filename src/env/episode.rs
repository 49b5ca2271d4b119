//! Per-environment episode logic, independent of where the physics runs: seeding, the
//! reference, action checking, observation, reward, termination and truncation. The
//! single [`super::Env`] and the batched env both drive it.

use std::collections::VecDeque;

use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::error::{Error, Result};
use crate::flight::{action_to_command, hover_action, RotorCommand};
use crate::keywords::ParamValue;
use crate::model::state::{body_rates, body_to_world, idx, position, State};
use crate::model::Thrust;
use crate::physics::BodyReading;
use crate::scenario::{RefPoint, Scenario};
use crate::sensing::{Estimator, ImuReading};

use std::sync::Arc;

use super::config::{EnvConfig, SensorNoise};
use super::observation::{write_observation, OBS_DIM};
use super::plant::Plant;
use super::randomize::Randomization;
use super::reward::{RewardInputs, RewardTerms};
use super::termination::TerminationCause;

/// What a step reports besides the observation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepReport {
    /// Total reward.
    pub reward: f64,
    /// Reward by term.
    pub terms: RewardTerms,
    /// Episode ended early (see [`super::termination`]).
    pub terminated: bool,
    /// Episode reached its time limit.
    pub truncated: bool,
    /// Why it terminated, if it did.
    pub cause: Option<TerminationCause>,
}

/// Everything a step or reset returns besides the report.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Snapshot {
    /// Observation (see [`super::observation`]).
    pub observation: [f32; OBS_DIM],
    /// True public state.
    pub state: State,
    /// Measured state (equals `state` without sensor noise).
    pub measurement: State,
    /// Simulated time since the episode start, s.
    pub t: f64,
    /// Reference position now, NED, m.
    pub reference: Vector3<f64>,
    /// Rotor thrusts applied during the last step, N (zero after a reset).
    pub thrust: Thrust,
    /// Attitude quaternion (body FRD → world NED), `[w, x, y, z]`.
    pub quaternion: [f64; 4],
    /// Rotor speeds now, rad/s (NaN where the thrust coefficient is unknown).
    pub rotor_speed: [f64; 4],
    /// The IMU's latest sample (gyro rad/s, specific force m/s², body FRD), with an IMU.
    pub imu: Option<ImuReading>,
    /// The battery's terminal voltage, V, with a battery.
    pub battery_voltage: Option<f64>,
}

/// The body-to-world rotation of a stepped body, from its quaternion `attitude` (cheaper
/// than the Euler angles' trigonometry, and exact through θ = ±π/2 where roll and yaw lose
/// precision).
pub fn attitude_matrix(attitude: &UnitQuaternion<f64>) -> Matrix3<f64> {
    attitude.to_rotation_matrix().into_inner()
}

/// Episode bookkeeping of one environment.
pub struct Episode {
    /// Shared by every episode of a batch (read-only, and one copy keeps a large batch's
    /// per-environment memory small).
    config: Arc<EnvConfig>,
    rng: ChaCha8Rng,
    noise_rng: ChaCha8Rng,
    randomization: Randomization,
    /// The plant of the current episode.
    plant: Plant,
    /// Sensor noise of the current episode.
    noise: Option<SensorNoise>,
    /// Seed of the current episode's turbulence (drawn at reset when turbulence is on).
    gust_seed: u64,
    /// Seed of the current episode's IMU noise (drawn at reset when an IMU is fitted).
    imu_seed: u64,
    /// Seed of the current episode's motor noise.
    motor_noise_seed: u64,
    /// The state estimator, when one is configured.
    estimator: Option<Estimator>,
    /// Actions waiting out the transport delay, oldest first.
    delayed: VecDeque<[f32; 4]>,
    /// Observations waiting out the observation delay, oldest first.
    latent: VecDeque<[f32; OBS_DIM]>,
    reference: Box<dyn Scenario>,
    t: f64,
    steps: u64,
    max_steps: u64,
    last_action: [f32; 4],
    status: Status,
    /// The reference at `t`, evaluated once per step.
    now: RefPoint,
    /// Body-to-world rotation of the last stepped true state (reused by its observation).
    rotation: Option<(State, Matrix3<f64>)>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Status {
    NotReset,
    Running,
    Ended,
}

impl Episode {
    /// Hints the CPU to fetch this episode and its reference (no effect on results; see
    /// `simd::prefetch`).
    pub(crate) fn prefetch(&self) {
        crate::simd::prefetch(self);
        crate::simd::prefetch(&*self.reference);
    }
}

/// Normalized action in [−1, 1] → rotor thrust F = (a + 1)/2 · F_max, after clipping
/// (`action_mode="motor"`).
pub fn action_to_thrust(action: &[f32; 4], f_max: f64) -> Thrust {
    Thrust::from_fn(|i, _| (f64::from(action[i].clamp(-1.0, 1.0)) + 1.0) * 0.5 * f_max)
}

/// Rotor thrust (N) → normalized action, the inverse of [`action_to_thrust`] on [0, F_max].
pub fn thrust_to_action(thrust: &Thrust, f_max: f64) -> [f32; 4] {
    std::array::from_fn(|i| ((2.0 * thrust[i] / f_max - 1.0).clamp(-1.0, 1.0)) as f32)
}

/// Checks an action's length and finiteness and copies it.
pub fn check_action(action: &[f32]) -> Result<[f32; 4]> {
    let a: [f32; 4] = action.try_into().map_err(|_| {
        Error::InvalidAction(format!(
            "expected 4 normalized rotor thrusts, got {} values",
            action.len()
        ))
    })?;
    if let Some(i) = a.iter().position(|v| !v.is_finite()) {
        return Err(Error::InvalidAction(format!(
            "action[{i}] is {}: actions must be finite",
            a[i]
        )));
    }
    Ok(a)
}

fn seeded(seed: u64) -> (ChaCha8Rng, ChaCha8Rng) {
    let rng = ChaCha8Rng::seed_from_u64(seed);
    let mut noise = ChaCha8Rng::seed_from_u64(seed);
    noise.set_stream(1);
    (rng, noise)
}

impl Episode {
    /// A new episode driver; `seed` seeds the generator used by resets without a seed.
    /// The configuration's randomization draws each episode's plant around its nominal one.
    pub fn new(config: EnvConfig, seed: u64) -> Result<Self> {
        config.validate()?;
        Ok(Self::validated(Arc::new(config), seed))
    }

    /// [`Episode::new`] for a configuration already validated (the batch validates once
    /// for all of its environments).
    pub(crate) fn validated(config: Arc<EnvConfig>, seed: u64) -> Self {
        let plant = config.nominal_plant();
        let randomization = config.randomization.clone();
        let (mut rng, noise_rng) = seeded(seed);
        let reference = config.task.draw(&config.random_limits, &mut rng).0;
        let estimator = config.estimator.map(Estimator::new);
        Self {
            noise: config.noise(),
            config,
            rng,
            noise_rng,
            randomization,
            plant,
            gust_seed: 0,
            imu_seed: 0,
            motor_noise_seed: 0,
            estimator,
            delayed: VecDeque::new(),
            latent: VecDeque::new(),
            reference,
            t: 0.0,
            steps: 0,
            max_steps: 0,
            last_action: [0.0; 4],
            status: Status::NotReset,
            now: RefPoint::at_rest(Vector3::zeros()),
            rotation: None,
        }
    }

    /// Starts a new episode and returns its initial state.
    ///
    /// `seed` reseeds the generator (Gymnasium semantics: without a seed the generator
    /// continues). `initial_state` overrides the start exactly.
    pub fn reset(&mut self, seed: Option<u64>, initial_state: Option<State>) -> State {
        self.reset_with_plant(seed, initial_state, &[])
            .expect("no fixed plant values to refuse")
    }

    /// [`Episode::reset`] with plant values fixed for this episode (`options={"plant":
    /// {...}}`). The episode's plant is drawn (randomization) from the seeded stream after
    /// the reference, then `fixed` overrides it. On error nothing changes.
    pub fn reset_with_plant(
        &mut self,
        seed: Option<u64>,
        initial_state: Option<State>,
        fixed: &[(String, ParamValue)],
    ) -> Result<State> {
        let (mut rng, mut noise_rng) = (self.rng.clone(), self.noise_rng.clone());
        if let Some(seed) = seed {
            (rng, noise_rng) = seeded(seed);
        }
        let (reference, start) = self.config.task.draw(&self.config.random_limits, &mut rng);
        let nominal = self.config.nominal_plant();
        let mut plant = self.randomization.draw(&nominal, &mut rng);
        if !fixed.is_empty() {
            plant = plant.with_fixed(fixed)?;
            plant.validate()?;
            if 4.0 * plant.params.f_max <= plant.params.mass * plant.params.gravity {
                return Err(Error::InvalidParameter(format!(
                    "the fixed plant cannot hover: 4 f_max = {} N ≤ m g = {} N",
                    4.0 * plant.params.f_max,
                    plant.params.mass * plant.params.gravity
                )));
            }
        }
        if plant.effects.turbulence > 0.0 {
            self.gust_seed = rng.random();
        }
        if self.config.imu.is_some() {
            self.imu_seed = rng.random();
        }
        if plant.effects.motor_noise > 0.0 {
            self.motor_noise_seed = rng.random();
        }
        if let Some(e) = &mut self.estimator {
            e.reset();
        }
        (self.rng, self.noise_rng) = (rng, noise_rng);
        self.noise = (plant.sensor_noise > 0.0).then(|| SensorNoise::scaled(plant.sensor_noise));
        self.delayed.clear();
        let hold = hover_action(self.config.action.mode, &plant.params);
        self.delayed
            .extend(std::iter::repeat_n(hold, plant.action_delay));
        self.plant = plant;
        self.reference = reference;
        self.t = 0.0;
        self.steps = 0;
        self.max_steps = (self.reference.duration() / self.config.params.dt).round() as u64;
        debug_assert_eq!(self.max_steps, self.config.max_steps());
        self.last_action = [0.0; 4];
        self.status = Status::Running;
        self.now = self.reference.reference(0.0);
        self.rotation = None;
        Ok(initial_state.unwrap_or(start))
    }

    /// The action of the last step (zeros after a reset), as given to it.
    pub fn last_action(&self) -> &[f32; 4] {
        &self.last_action
    }

    /// Validates an action, refusing to step an episode that was never reset or has ended.
    /// Nothing changes on error.
    pub fn prepare_step(&self, action: &[f32]) -> Result<[f32; 4]> {
        match self.status {
            Status::NotReset => return Err(Error::NotReset),
            Status::Ended => return Err(Error::EpisodeEnded),
            Status::Running => {}
        }
        check_action(action)
    }

    /// The command the physics holds this step for the validated `action`: the action of
    /// `action_delay` steps ago (the hover action during the first steps), mapped by the
    /// action mode onto the nominal plant's thrust scale.
    pub fn command(&mut self, action: &[f32; 4]) -> RotorCommand {
        let applied = if self.delayed.is_empty() {
            *action
        } else {
            self.delayed.push_back(*action);
            self.delayed.pop_front().expect("non-empty")
        };
        let a = &self.config.action;
        action_to_command(a.mode, &a.limits, &applied, self.config.params.f_max)
    }

    /// Books a step that the physics has just taken with `action` and returns the report;
    /// `body` is what the physics reports of the quadrotor now.
    pub fn finish_step(&mut self, action: &[f32; 4], body: &BodyReading) -> StepReport {
        let state = &body.state;
        let ground_contact = body.ground_contact;
        self.steps += 1;
        self.t = self.steps as f64 * self.config.params.dt;
        self.now = self.reference.reference(self.t);
        let now = self.now;
        let cause = self
            .config
            .volume
            .check(state, ground_contact, &now.position);
        let terminated = cause.is_some();
        let truncated = self.steps >= self.max_steps;
        let r = attitude_matrix(&body.attitude);
        self.rotation = Some((*state, r));
        let v_world = r * Vector3::new(state[idx::U], state[idx::V], state[idx::W]);
        let terms = self.config.reward.evaluate(&RewardInputs {
            position_error: position(state) - now.position,
            velocity_error: v_world - now.velocity,
            rates: body_rates(state),
            cos_tilt: r[(2, 2)],
            action,
            previous_action: &self.last_action,
            terminated,
        });
        self.last_action = *action;
        if terminated || truncated {
            self.status = Status::Ended;
        }
        StepReport {
            reward: terms.total(),
            terms,
            terminated,
            truncated,
            cause,
        }
    }

    /// The state as measured: the true state plus sensor noise when it is configured.
    pub fn measure(&mut self, state: &State) -> State {
        match &self.noise {
            None => *state,
            Some(noise) => {
                use rand_distr::{Distribution, StandardNormal};
                let sd = noise.per_component();
                State::from_fn(|i, _| {
                    let z: f64 = StandardNormal.sample(&mut self.noise_rng);
                    state[i] + sd[i] * z
                })
            }
        }
    }

    /// The state as sensed from the body's reading: the estimator's estimate (else the
    /// true state with any `sensor_noise`), with the IMU's gyro as the body rates where an
    /// IMU is fitted. The estimator's drift steps on every step but a reset's.
    fn sense(&mut self, body: &BodyReading, after_reset: bool) -> State {
        let mut sensed = match &mut self.estimator {
            None => self.measure(&body.state),
            Some(e) => {
                let r = attitude_matrix(&body.attitude);
                let dt = self.config.params.dt;
                e.estimate(&body.state, &r, dt, !after_reset, &mut self.noise_rng)
            }
        };
        if let Some(imu) = &body.imu {
            sensed.fixed_rows_mut::<3>(idx::P).copy_from(&imu.gyro);
        }
        sensed
    }

    /// Writes the observation of the measured state into `out`.
    pub fn observe(&self, measured: &State, out: &mut [f32; OBS_DIM]) {
        let same_attitude = |s: &State| (idx::PHI..idx::PHI + 3).all(|k| s[k] == measured[k]);
        let rotation = match &self.rotation {
            // Where the measured attitude is the state just stepped's: reuse its rotation
            // instead of evaluating the Euler angles' trigonometry again.
            Some((state, r)) if same_attitude(state) => *r,
            _ => body_to_world(measured[idx::PHI], measured[idx::THETA], measured[idx::PSI]),
        };
        write_observation(
            out,
            measured,
            &rotation,
            self.t,
            &self.now,
            self.reference.as_ref(),
            &self.last_action,
        );
    }

    /// Replaces `observation` by the one `observation_delay` steps old: after a reset the
    /// queue is filled with the reset's observation.
    fn delay_observation(&mut self, observation: &mut [f32; OBS_DIM], after_reset: bool) {
        let delay = self.config.observation_delay;
        if delay == 0 {
            return;
        }
        if after_reset {
            self.latent.clear();
            self.latent.extend(std::iter::repeat_n(*observation, delay));
            return;
        }
        self.latent.push_back(*observation);
        if let Some(old) = self.latent.pop_front() {
            *observation = old;
        }
    }

    /// Measures the body's state and builds the snapshot returned to the user; after a
    /// reset the reported thrust is zero.
    pub fn snapshot(&mut self, body: &BodyReading, after_reset: bool) -> Snapshot {
        let state = body.state;
        let measurement = self.sense(body, after_reset);
        let mut observation = [0.0f32; OBS_DIM];
        self.observe(&measurement, &mut observation);
        self.delay_observation(&mut observation, after_reset);
        let q = body.attitude.quaternion();
        Snapshot {
            observation,
            state,
            measurement,
            t: self.t,
            reference: self.reference_position(),
            thrust: if after_reset {
                Thrust::zeros()
            } else {
                body.thrust
            },
            quaternion: [q.w, q.i, q.j, q.k],
            rotor_speed: body.rotor_speed,
            imu: body.imu,
            battery_voltage: body.battery_voltage,
        }
    }

    /// The plant of the current episode.
    pub fn plant(&self) -> &Plant {
        &self.plant
    }

    /// Seed of the current episode's turbulence.
    pub fn gust_seed(&self) -> u64 {
        self.gust_seed
    }

    /// Seeds of the current episode's turbulence and motor noise.
    pub fn plant_seeds(&self) -> crate::physics::PlantSeeds {
        crate::physics::PlantSeeds {
            gust: self.gust_seed,
            motor_noise: self.motor_noise_seed,
        }
    }

    /// Seed of the current episode's IMU noise.
    pub fn imu_seed(&self) -> u64 {
        self.imu_seed
    }

    /// The state estimator, when one is configured.
    pub fn estimator(&self) -> Option<&Estimator> {
        self.estimator.as_ref()
    }

    /// Simulated time since the episode start, s.
    pub fn time(&self) -> f64 {
        self.t
    }

    /// Steps taken in this episode.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Steps at which the episode is truncated.
    pub fn max_steps(&self) -> u64 {
        self.max_steps
    }

    /// The current reference trajectory.
    pub fn reference(&self) -> &dyn Scenario {
        self.reference.as_ref()
    }

    /// The reference position now, NED, m.
    pub fn reference_position(&self) -> Vector3<f64> {
        self.now.position
    }

    /// The configuration.
    pub fn config(&self) -> &EnvConfig {
        &self.config
    }

    /// Whether the episode has been reset and has not ended.
    pub fn is_running(&self) -> bool {
        self.status == Status::Running
    }
}

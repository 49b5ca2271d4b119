//! Manoeuvres used to validate the rapier physics against the analytic model (fine-step
//! RK4): open-loop ones, each an initial state and a thrust schedule F(t) held per control
//! period ([`compare`]), and closed-loop ones, each an initial state and a rate or attitude
//! command schedule tracked by the inner loops at every substep ([`compare_closed_loop`]),
//! seeded random open-loop ones with the motor lag of the plant ([`random_maneuver`],
//! [`compare_random`]), and seeded random closed-loop ones under any inner loops, the
//! Crazyflie firmware's included ([`random_closed_loop_maneuver`],
//! [`compare_random_closed_loop`]).

use ::nalgebra::{UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::error::{Error, Result};
use crate::flight::{FlightController, LoopMemory, RotorCommand};
use crate::model::state::{body_rates, body_to_world, idx};
use crate::model::{derivative, rk4_integrate, QuadParams, State, Thrust};

use super::{PhysicsConfig, PlantEffects, QuadWorld};

mod random_closed_loop;
pub use random_closed_loop::{
    closed_loop_peak_tilt, compare_random_closed_loop, random_closed_loop_maneuver,
    RandomClosedLoopManeuver, RANDOM_ANGLE_COMMAND, RANDOM_COLLECTIVE_STEP, RANDOM_COMMANDED_TILT,
    RANDOM_RATE_COMMAND, RANDOM_YAW_RATE_COMMAND,
};

/// An open-loop test manoeuvre.
pub struct Maneuver {
    /// Short name.
    pub name: &'static str,
    /// Initial public state.
    pub initial: State,
    /// Thrust schedule: rotor thrusts (N) during control period `k`.
    pub thrust: fn(&QuadParams, usize) -> Thrust,
}

fn state(values: [f64; 12]) -> State {
    State::from_column_slice(&values)
}

/// The rotor thrusts that give airframe `p` the motion the thesis airframe in the plus
/// layout gets from `thesis_thrust`: the same vertical acceleration (collective scaled by
/// m g) and the same angular accelerations (moments scaled by the inertias), through `p`'s
/// own allocation. So every airframe and layout flies the same attitude history, well inside
/// the range where the Euler-angle RK4 reference is valid. For the thesis plus airframe this
/// returns `thesis_thrust` up to rounding.
pub fn matched_thrust(p: &QuadParams, thesis_thrust: &Thrust) -> Thrust {
    let thesis = QuadParams::default();
    let w = thesis.allocation() * thesis_thrust;
    let weight_ratio = (p.mass * p.gravity) / (thesis.mass * thesis.gravity);
    let wrench = nalgebra::Vector4::new(
        w[0] * weight_ratio,
        w[1] * p.inertia[0] / thesis.inertia[0],
        w[2] * p.inertia[1] / thesis.inertia[1],
        w[3] * p.inertia[2] / thesis.inertia[2],
    );
    p.allocation()
        .try_inverse()
        .expect("the allocation of a valid airframe is invertible")
        * wrench
}

/// The standard manoeuvres: hover, climb, combined roll/pitch/yaw excitation and yaw spin,
/// all from non-trivial initial states; the excitations are matched across airframes and
/// layouts by [`matched_thrust`].
pub fn standard_maneuvers() -> Vec<Maneuver> {
    vec![
        Maneuver {
            name: "hover",
            initial: state([0.5, -0.3, -2.0, 0.0, 0.0, 0.4, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
            thrust: |p, _| Thrust::repeat(p.hover_thrust()),
        },
        Maneuver {
            name: "climb",
            initial: state([
                0.0, 0.0, -1.0, 0.05, -0.04, 0.2, 0.3, -0.2, -0.5, 0.0, 0.0, 0.0,
            ]),
            thrust: |p, _| Thrust::repeat(1.2 * p.hover_thrust()),
        },
        Maneuver {
            name: "roll-pitch-yaw",
            initial: state([
                0.0, 0.0, -2.0, 0.2, -0.15, 0.5, 0.5, 0.3, -0.2, 0.4, -0.3, 0.6,
            ]),
            thrust: |p, k| {
                let t = k as f64 * p.dt;
                let h = QuadParams::default().hover_thrust();
                let thesis = Thrust::new(
                    h * (1.0 + 0.04 * (3.0 * t).sin()),
                    h * (1.0 + 0.04 * (2.0 * t + 1.0).sin()),
                    h * (1.0 - 0.04 * (3.0 * t).sin()),
                    h * (1.0 + 0.04 * (5.0 * t + 2.0).cos()),
                );
                matched_thrust(p, &thesis)
            },
        },
        Maneuver {
            name: "yaw-spin",
            initial: state([
                0.0, 0.0, -3.0, 0.05, 0.05, 0.0, 0.0, 0.0, 0.0, 0.1, -0.1, 4.0,
            ]),
            thrust: |p, _| {
                let h = QuadParams::default().hover_thrust();
                matched_thrust(p, &Thrust::new(h * 1.05, h * 0.95, h * 1.05, h * 0.95))
            },
        },
    ]
}

/// Position error (m) and attitude error (rad) between two public states.
pub fn state_error(a: &State, b: &State) -> (f64, f64) {
    let pos = (a.fixed_rows::<3>(idx::X) - b.fixed_rows::<3>(idx::X)).norm();
    let ra = body_to_world(a[idx::PHI], a[idx::THETA], a[idx::PSI]);
    let rb = body_to_world(b[idx::PHI], b[idx::THETA], b[idx::PSI]);
    let qa = UnitQuaternion::from_matrix(&ra);
    let qb = UnitQuaternion::from_matrix(&rb);
    (pos, qa.angle_to(&qb))
}

/// Runs a manoeuvre for `duration` (s) in rapier with `config` and in the analytic model
/// with `rk4_substeps` RK4 steps per control period; returns (position error m, attitude
/// error rad) at the end.
pub fn compare(
    params: &QuadParams,
    maneuver: &Maneuver,
    duration: f64,
    config: &PhysicsConfig,
    rk4_substeps: usize,
) -> Result<(f64, f64)> {
    let mut world = QuadWorld::new(params, config, 1)?;
    world.set_state(0, &maneuver.initial);
    let mut x = maneuver.initial;
    let steps = (duration / params.dt).round() as usize;
    for k in 0..steps {
        let f = (maneuver.thrust)(params, k);
        world.step(std::slice::from_ref(&f));
        x = rk4_integrate(params, &x, &f, params.dt, rk4_substeps);
    }
    Ok(state_error(&world.state(0), &x))
}

/// A closed-loop test manoeuvre: an initial state and a command schedule that the inner
/// loops of a [`FlightController`] track at every physics substep.
pub struct ClosedLoopManeuver {
    /// Short name.
    pub name: &'static str,
    /// Initial public state.
    pub initial: State,
    /// Command schedule: the command held during control period `k`.
    pub command: fn(&QuadParams, usize) -> RotorCommand,
}

/// ±1 square wave of `k`'s time (s): +1 on [0, first), then switching sign every `period`.
fn square_wave(p: &QuadParams, k: usize, first: f64, period: f64) -> f64 {
    let t = k as f64 * p.dt;
    // The small bias keeps a switch that falls on a control period exactly where it is
    // meant to be despite rounding of k dt.
    let n = ((t - first) / period + 1e-9).floor();
    if t + 1e-9 < first || n.rem_euclid(2.0) == 1.0 {
        1.0
    } else {
        -1.0
    }
}

/// The closed-loop manoeuvres, from hover at 2 m altitude:
///
/// * `ctbr-steps`: collective m g with roll and pitch rate steps of ±2 rad/s and yaw rate
///   steps of ±1 rad/s, switching sign every 0.25 s (roll and pitch start with a 0.125 s
///   half period so their angles swing about zero, at most about ±0.25 rad each);
/// * `attitude-steps`: collective m g with roll steps of ±0.3 rad switching every 0.25 s,
///   pitch steps of ±0.3 rad switching every 0.3 s, and a 0.5 rad/s yaw rate.
///
/// Rates and angles are the same for every airframe (the inner loops track them); tilts
/// stay far below π/2, where the Euler-angle RK4 reference is valid.
pub fn closed_loop_maneuvers() -> Vec<ClosedLoopManeuver> {
    let initial = state([0.0, 0.0, -2.0, 0.0, 0.0, 0.3, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    vec![
        ClosedLoopManeuver {
            name: "ctbr-steps",
            initial,
            command: |p, k| {
                let s = square_wave(p, k, 0.125, 0.25);
                RotorCommand::Rates {
                    collective: p.mass * p.gravity,
                    rates: Vector3::new(2.0 * s, -2.0 * s, 1.0 * square_wave(p, k, 0.25, 0.25)),
                }
            },
        },
        ClosedLoopManeuver {
            name: "attitude-steps",
            initial,
            command: |p, k| RotorCommand::Attitude {
                collective: p.mass * p.gravity,
                roll: 0.3 * square_wave(p, k, 0.25, 0.25),
                pitch: -0.3 * square_wave(p, k, 0.3, 0.3),
                yaw_rate: 0.5,
            },
        },
    ]
}

/// Runs a closed-loop manoeuvre for `duration` (s) in rapier and in the analytic model
/// under the same inner loops; returns (position error m, attitude error rad) at the end.
///
/// The physics is a [`QuadWorld`] built with `config` and the plant effects `effects`,
/// with `controller` installed (any of its inner loops: rotorgym's, or the Crazyflie
/// firmware's; re-clocked to the world's substep h = dt / `config.substeps` by
/// [`FlightController::with_substep`]), stepped with the manoeuvre's commands. The
/// reference repeats exactly what the world does at each substep of a control period: it
/// evaluates the same controller (its own fresh [`LoopMemory`], so a loop slower than the
/// substep rate holds its output on the same substeps) at the reference's attitude and
/// body rates, holds its command over the substep, and lets each rotor's √F follow it in
/// continuous time by the exact solution of the motor model, rising with
/// `motor_time_constant` and falling with its fall time constant (evaluated at every stage
/// time of `rk4_substeps` RK4 steps of the analytic model). Both sides sample the loops
/// identically, so the only difference left is rapier's integrator (and how the world
/// holds the lagged thrust over a substep).
///
/// The reference models the motor lag only: any other effect of `effects` (drag, ground
/// effect, wind, turbulence, motor noise) is refused.
pub fn compare_closed_loop(
    params: &QuadParams,
    effects: &PlantEffects,
    controller: &FlightController,
    maneuver: &ClosedLoopManeuver,
    duration: f64,
    config: &PhysicsConfig,
    rk4_substeps: usize,
) -> Result<(f64, f64)> {
    let steps = (duration / params.dt).round() as usize;
    let run = ClosedLoopRun {
        params,
        effects,
        controller,
        config,
        rk4_substeps,
    };
    run.fly(&maneuver.initial, steps, |k| (maneuver.command)(params, k))
}

/// One closed-loop comparison: the plant, its effects, the inner loops, the physics and
/// the reference's RK4 steps per substep.
pub(crate) struct ClosedLoopRun<'a> {
    /// The plant flown (SI units), on both sides.
    pub params: &'a QuadParams,
    /// Its effects: the motor lag (rise and fall time constants, s) only.
    pub effects: &'a PlantEffects,
    /// The inner loops, re-clocked to the world's substep.
    pub controller: &'a FlightController,
    /// rapier's substeps per control period and solver iterations (its effects replaced
    /// by `effects`).
    pub config: &'a PhysicsConfig,
    /// RK4 steps of the reference per physics substep (≥ 1).
    pub rk4_substeps: usize,
}

impl ClosedLoopRun<'_> {
    /// Flies `steps` control periods from `initial` with `command(k)` held during period
    /// `k`, in rapier and in the reference ([`compare_closed_loop`]); returns (position
    /// error m, attitude error rad) at the end.
    pub fn fly(
        &self,
        initial: &State,
        steps: usize,
        command: impl Fn(usize) -> RotorCommand,
    ) -> Result<(f64, f64)> {
        let (params, effects) = (self.params, self.effects);
        check_closed_loop_inputs(effects, self.controller, self.rk4_substeps)?;
        let config = PhysicsConfig {
            effects: *effects,
            ..*self.config
        };
        let mut world = QuadWorld::new(params, &config, 1)?;
        let h = world.substep();
        let controller = self.controller.with_substep(h);
        world.set_flight_controller(Some(controller.clone()));
        world.set_state(0, initial);

        let lag = MotorLag::of(effects);
        let mut memory = LoopMemory::default();
        let mut speed = Thrust::repeat(params.hover_thrust().sqrt());
        let mut x = *initial;
        for k in 0..steps {
            let command = command(k);
            world.step_commands(std::slice::from_ref(&command));
            for _ in 0..config.substeps {
                let attitude =
                    UnitQuaternion::from_euler_angles(x[idx::PHI], x[idx::THETA], x[idx::PSI]);
                let rates = body_rates(&x);
                let command_n = controller.thrust(&command, &attitude, &rates, &mut memory);
                let target = command_n.map(|f| f.max(0.0).sqrt());
                x = rk4_with_motors(
                    params,
                    &x,
                    &command_n,
                    &speed,
                    &target,
                    lag,
                    h,
                    self.rk4_substeps,
                );
                speed = motor_speed(&speed, &target, lag, h);
            }
        }
        Ok(state_error(&world.state(0), &x))
    }
}

/// Refuses what [`compare_closed_loop`]'s reference cannot model: any plant effect but
/// the motor lag, zero RK4 substeps, or invalid inner-loop gains.
fn check_closed_loop_inputs(
    effects: &PlantEffects,
    controller: &FlightController,
    rk4_substeps: usize,
) -> Result<()> {
    let ideal = PlantEffects {
        motor_time_constant: effects.motor_time_constant,
        motor_fall_time_constant: effects.motor_fall_time_constant,
        ..PlantEffects::default()
    };
    if *effects != ideal {
        return Err(Error::InvalidParameter(
            "compare_closed_loop: the analytic reference models the motor lag only; \
             drag, ground effect, wind, turbulence and motor noise must be off"
                .into(),
        ));
    }
    if rk4_substeps == 0 {
        return Err(Error::InvalidParameter(
            "compare_closed_loop: rk4_substeps must be at least 1".into(),
        ));
    }
    effects.validate()?;
    controller.gains().validate()?;
    Ok(())
}

/// The motor model's time constants, s (0 = instantaneous): √F rises toward its command
/// with `rise` and falls toward it with `fall`.
#[derive(Clone, Copy, Debug, PartialEq)]
struct MotorLag {
    rise: f64,
    fall: f64,
}

impl MotorLag {
    /// The same time constant both ways.
    fn symmetric(tau: f64) -> Self {
        Self {
            rise: tau,
            fall: tau,
        }
    }

    /// The lag of `effects`: `motor_time_constant` rising, its fall time constant falling.
    fn of(effects: &PlantEffects) -> Self {
        Self {
            rise: effects.motor_time_constant,
            fall: effects.fall_time_constant(),
        }
    }

    fn is_instant(&self) -> bool {
        self.rise == 0.0 && self.fall == 0.0
    }
}

/// Rotor √F (√N) at `t` (s) after starting at `start` under the constant command √F =
/// `target`: per rotor, the exact solution √F(t) = target + (start − target) e^{−t/τ} of
/// the motor model ω̇ = (ω_cmd − ω)/τ with τ = `lag.fall` for a rotor commanded below its
/// start, else `lag.rise` (the solution stays on one side of the command, so one time
/// constant holds throughout; τ = 0 is instantaneous).
fn motor_speed(start: &Thrust, target: &Thrust, lag: MotorLag, t: f64) -> Thrust {
    if lag.rise == lag.fall {
        let tau = lag.rise;
        return if tau == 0.0 {
            *target
        } else {
            target + (start - target) * (-t / tau).exp()
        };
    }
    Thrust::from_fn(|i, _| {
        let (s, c) = (start[i], target[i]);
        let tau = if c < s { lag.fall } else { lag.rise };
        if tau == 0.0 {
            c
        } else {
            c + (s - c) * (-t / tau).exp()
        }
    })
}

/// Integrates the analytic model over `duration` (s) with `rk4_substeps` RK4 steps while the
/// rotors follow the exact motor response from √F = `start` toward `target`
/// ([`motor_speed`]), evaluated at every stage time; F = (√F)².
///
/// Without motor lag the thrust is `command` itself, held ([`rk4_integrate`]).
#[allow(clippy::too_many_arguments)]
fn rk4_with_motors(
    params: &QuadParams,
    x: &State,
    command: &Thrust,
    start: &Thrust,
    target: &Thrust,
    lag: MotorLag,
    duration: f64,
    rk4_substeps: usize,
) -> State {
    if lag.is_instant() {
        return rk4_integrate(params, x, command, duration, rk4_substeps);
    }
    let thrust_at = |t: f64| {
        let s = motor_speed(start, target, lag, t);
        s.component_mul(&s)
    };
    let h = duration / rk4_substeps as f64;
    let mut x = *x;
    for j in 0..rk4_substeps {
        let t = j as f64 * h;
        let (f0, f1, f2) = (thrust_at(t), thrust_at(t + h / 2.0), thrust_at(t + h));
        let k1 = derivative(params, &x, &f0);
        let k2 = derivative(params, &(x + k1 * (h / 2.0)), &f1);
        let k3 = derivative(params, &(x + k2 * (h / 2.0)), &f1);
        let k4 = derivative(params, &(x + k3 * h), &f2);
        x += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
    }
    x
}

/// Start altitude of a [`random_maneuver`], m: high enough that no draw reaches the ground
/// within 1.5 s (a body tilted 1.2 rad keeps 36 % of its lift and falls about 7 m).
pub const RANDOM_START_ALTITUDE: f64 = 20.0;
/// Largest initial speed of a [`random_maneuver`], m/s.
pub const RANDOM_MAX_SPEED: f64 = 0.5;
/// Largest initial roll and pitch rate of a [`random_maneuver`], rad/s.
pub const RANDOM_MAX_TILT_RATE: f64 = 0.5;
/// Largest initial yaw rate of a [`random_maneuver`], rad/s.
pub const RANDOM_MAX_YAW_RATE: f64 = 2.0;
/// Largest thrust step of each rotor of a [`random_maneuver`], as a fraction of hover.
pub const RANDOM_THRUST_STEP: f64 = 0.03;
/// How long a [`random_maneuver`] holds each thrust step, s.
pub const RANDOM_HOLD: f64 = 0.1;

/// A seeded random open-loop manoeuvre: an initial state and the rotor thrust commands held
/// during each control period.
#[derive(Clone, Debug, PartialEq)]
pub struct RandomManeuver {
    /// The seed it was drawn from.
    pub seed: u64,
    /// Initial public state.
    pub initial: State,
    /// Rotor thrust commands (N) held during control period `k`.
    pub commands: Vec<Thrust>,
}

/// Largest tilt (angle between z_body and the world's z, rad) a [`random_maneuver`] may
/// reach: it keeps the pitch angle, and so the Euler-angle reference, far from ±π/2.
pub const RANDOM_MAX_TILT: f64 = 1.2;

/// Draws a random open-loop manoeuvre of `duration` (s) for the plant `params` from `seed`
/// (deterministic: the same seed gives the same manoeuvre on every machine).
///
/// The start is [`RANDOM_START_ALTITUDE`] up within ±0.5 m horizontally, level, with any yaw; a body
/// velocity of uniform direction and a magnitude uniform in [0, [`RANDOM_MAX_SPEED`]]; roll
/// and pitch rates uniform in ±[`RANDOM_MAX_TILT_RATE`] and a yaw rate uniform in
/// ±[`RANDOM_MAX_YAW_RATE`]. Every [`RANDOM_HOLD`] seconds each rotor's thrust command
/// jumps to hover × (1 + δ) with δ uniform in ±[`RANDOM_THRUST_STEP`], independently per
/// rotor, so the thrust differences excite roll, pitch and yaw at the plant's own
/// angular-acceleration scale (about d m g / (4 I) per unit δ).
///
/// Held random steps make the rates a random walk, which can tumble a small airframe within
/// a second; a draw whose analytic-model trajectory tilts beyond [`RANDOM_MAX_TILT`] is
/// discarded and the next one taken from the same stream.
pub fn random_maneuver(params: &QuadParams, seed: u64, duration: f64) -> RandomManeuver {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    loop {
        let m = draw_random_maneuver(params, seed, duration, &mut rng);
        if max_tilt(params, &m) <= RANDOM_MAX_TILT {
            return m;
        }
    }
}

/// Largest tilt (rad) of the analytic model (RK4, 4 steps per control period) flying `m`
/// with ideal motors, sampled at every control period.
fn max_tilt(params: &QuadParams, m: &RandomManeuver) -> f64 {
    let mut x = m.initial;
    let mut tilt = 0.0f64;
    for f in &m.commands {
        x = rk4_integrate(params, &x, f, params.dt, 4);
        let c = x[idx::PHI].cos() * x[idx::THETA].cos();
        tilt = tilt.max(c.clamp(-1.0, 1.0).acos());
        if !tilt.is_finite() {
            return f64::INFINITY;
        }
    }
    tilt
}

/// The initial state of a random manoeuvre ([`random_maneuver`]), drawn from `rng`:
/// [`RANDOM_START_ALTITUDE`] up within ±0.5 m horizontally (world NED, m), level with a
/// uniform yaw (rad), a body velocity (m/s) of uniform direction and a magnitude uniform in
/// [0, [`RANDOM_MAX_SPEED`]], body rates (rad/s) uniform in ±[`RANDOM_MAX_TILT_RATE`]
/// (roll, pitch) and ±[`RANDOM_MAX_YAW_RATE`] (yaw).
fn random_initial(rng: &mut ChaCha8Rng) -> State {
    let mut u = |a: f64| rng.random_range(-a..=a);
    let position = [u(0.5), u(0.5), -RANDOM_START_ALTITUDE];
    let yaw = u(std::f64::consts::PI);
    let direction = loop {
        let d = Vector3::new(u(1.0), u(1.0), u(1.0));
        let n = d.norm();
        if n > 1e-3 && n <= 1.0 {
            break d / n;
        }
    };
    let velocity = direction * (0.5 * RANDOM_MAX_SPEED + u(0.5 * RANDOM_MAX_SPEED));
    let rates = [
        u(RANDOM_MAX_TILT_RATE),
        u(RANDOM_MAX_TILT_RATE),
        u(RANDOM_MAX_YAW_RATE),
    ];
    state([
        position[0],
        position[1],
        position[2],
        0.0,
        0.0,
        yaw,
        velocity.x,
        velocity.y,
        velocity.z,
        rates[0],
        rates[1],
        rates[2],
    ])
}

fn draw_random_maneuver(
    params: &QuadParams,
    seed: u64,
    duration: f64,
    rng: &mut ChaCha8Rng,
) -> RandomManeuver {
    let initial = random_initial(rng);
    let mut u = |a: f64| rng.random_range(-a..=a);
    let steps = (duration / params.dt).round() as usize;
    let hold = ((RANDOM_HOLD / params.dt).round() as usize).max(1);
    let hover = params.hover_thrust();
    let mut commands = Vec::with_capacity(steps);
    let mut f = Thrust::repeat(hover);
    for k in 0..steps {
        if k % hold == 0 {
            f = Thrust::from_fn(|_, _| hover * (1.0 + u(RANDOM_THRUST_STEP)));
        }
        commands.push(f);
    }
    RandomManeuver {
        seed,
        initial,
        commands,
    }
}

/// Runs a [`RandomManeuver`] in rapier with `config` and the motor lag
/// `motor_time_constant` (s; 0 = none), and in the analytic model with `rk4_substeps` RK4
/// steps per control period; returns (position error m, attitude error rad) at the end.
///
/// The reference integrates the motor model of DESIGN §8 in continuous time, independently
/// of how the physics discretizes it: over each control period with command F_cmd, each
/// rotor's √F follows the exact solution √F(t) = √F_cmd + (√F₀ − √F_cmd) e^{−t/τ_m} of
/// ω̇ = (ω_cmd − ω)/τ_m, evaluated at every RK4 stage time (the rotors start at hover, as
/// in the world). Any plant effect of `config` other than the motor lag is replaced by
/// `motor_time_constant` alone.
pub fn compare_random(
    params: &QuadParams,
    maneuver: &RandomManeuver,
    motor_time_constant: f64,
    config: &PhysicsConfig,
    rk4_substeps: usize,
) -> Result<(f64, f64)> {
    if rk4_substeps == 0 {
        return Err(Error::InvalidParameter(
            "compare_random: rk4_substeps must be at least 1".into(),
        ));
    }
    let effects = PlantEffects {
        motor_time_constant,
        ..PlantEffects::default()
    };
    let config = PhysicsConfig { effects, ..*config };
    let mut world = QuadWorld::new(params, &config, 1)?;
    world.set_state(0, &maneuver.initial);
    let mut x = maneuver.initial;
    let mut speed = Thrust::repeat(params.hover_thrust().sqrt());
    let lag = MotorLag::symmetric(motor_time_constant);
    for command in &maneuver.commands {
        world.step(std::slice::from_ref(command));
        let target = command.map(|f| f.max(0.0).sqrt());
        x = rk4_with_motors(
            params,
            &x,
            command,
            &speed,
            &target,
            lag,
            params.dt,
            rk4_substeps,
        );
        speed = motor_speed(&speed, &target, lag, params.dt);
    }
    Ok(state_error(&world.state(0), &x))
}

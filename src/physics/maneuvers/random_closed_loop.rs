//! Seeded random closed-loop manoeuvres: rate (`ctbr`) or attitude commands and a collective
//! thrust, held [`RANDOM_HOLD`] seconds each and tracked by the inner loops at every physics
//! substep ([`random_closed_loop_maneuver`], [`compare_random_closed_loop`]).
//!
//! Frames: body rates (p, q, r) in rad/s about the FRD body axes; roll and pitch the ZYX
//! Euler angles of body FRD → world NED, rad; collective thrust in N along −z_body.

use nalgebra::{UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::error::{Error, Result};
use crate::flight::{ActionMode, FlightController, RotorCommand};
use crate::model::state::idx;
use crate::model::{QuadParams, State};
use crate::physics::{PhysicsConfig, PlantEffects, QuadWorld};

use super::{random_initial, ClosedLoopRun, RANDOM_HOLD};

/// Largest roll and pitch rate command of a random `ctbr` manoeuvre, rad/s.
pub const RANDOM_RATE_COMMAND: f64 = 2.0;
/// Largest yaw-rate command of a random closed-loop manoeuvre (either mode), rad/s.
pub const RANDOM_YAW_RATE_COMMAND: f64 = 1.0;
/// Largest roll and pitch command of a random `attitude` manoeuvre, rad.
pub const RANDOM_ANGLE_COMMAND: f64 = 0.25;
/// Largest collective step of a random closed-loop manoeuvre, as a fraction of m g.
pub const RANDOM_COLLECTIVE_STEP: f64 = 0.1;
/// Largest tilt (angle between z_body and the world's z, rad) of the attitude a random
/// `ctbr` manoeuvre's rate commands would give if tracked exactly.
pub const RANDOM_COMMANDED_TILT: f64 = 0.4;
/// Draws of one hold's rate commands before a `ctbr` manoeuvre keeps the tilt instead.
const RATE_DRAWS: usize = 64;

/// A seeded random closed-loop manoeuvre: an initial state and the commands held during
/// each control period.
#[derive(Clone, Debug, PartialEq)]
pub struct RandomClosedLoopManeuver {
    /// The seed it was drawn from.
    pub seed: u64,
    /// `Ctbr` (rate commands) or `Attitude` (attitude commands).
    pub mode: ActionMode,
    /// Initial public state.
    pub initial: State,
    /// The command held during control period `k`.
    pub commands: Vec<RotorCommand>,
}

/// Draws a random closed-loop manoeuvre of `duration` (s) in `mode` (`Ctbr` or `Attitude`)
/// for the plant `params` from `seed` (deterministic on every machine).
///
/// The start is that of [`super::random_maneuver`] (20 m up, level, any yaw, up to 0.5 m/s,
/// roll and pitch rates up to 0.5 rad/s, yaw rate up to 2 rad/s). Every [`RANDOM_HOLD`]
/// seconds the collective jumps to m g (1 + δ), δ uniform in ±[`RANDOM_COLLECTIVE_STEP`],
/// the yaw-rate command to a uniform draw in ±[`RANDOM_YAW_RATE_COMMAND`], and
///
/// * `Attitude`: roll and pitch commands to uniform draws in ±[`RANDOM_ANGLE_COMMAND`]
///   (steps of up to 0.5 rad, a tilt of at most 0.35 rad commanded);
/// * `Ctbr`: roll and pitch rate commands to uniform draws in ±[`RANDOM_RATE_COMMAND`],
///   redrawn (from the same stream) while the attitude they give from the previous hold's,
///   tracked exactly, would tilt beyond [`RANDOM_COMMANDED_TILT`] during the hold.
///
/// The rates and angles are the same for every airframe (the inner loops track them), and
/// the tilt stays far below π/2, where the Euler-angle reference is valid. Refuses `Motor`.
pub fn random_closed_loop_maneuver(
    params: &QuadParams,
    mode: ActionMode,
    seed: u64,
    duration: f64,
) -> Result<RandomClosedLoopManeuver> {
    if mode == ActionMode::Motor {
        return Err(Error::InvalidParameter(
            "random_closed_loop_maneuver: the mode must be ctbr or attitude".into(),
        ));
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let initial = random_initial(&mut rng);
    let steps = (duration / params.dt).round() as usize;
    let hold = ((RANDOM_HOLD / params.dt).round() as usize).max(1);
    let weight = params.mass * params.gravity;
    let mut tracked = UnitQuaternion::from_euler_angles(0.0, 0.0, initial[idx::PSI]);
    let mut commands = Vec::with_capacity(steps);
    let mut command = RotorCommand::Thrust(nalgebra::Vector4::zeros());
    for k in 0..steps {
        if k % hold == 0 {
            let mut u = |a: f64| rng.random_range(-a..=a);
            let collective = weight * (1.0 + u(RANDOM_COLLECTIVE_STEP));
            command = match mode {
                ActionMode::Attitude => RotorCommand::Attitude {
                    collective,
                    roll: u(RANDOM_ANGLE_COMMAND),
                    pitch: u(RANDOM_ANGLE_COMMAND),
                    yaw_rate: u(RANDOM_YAW_RATE_COMMAND),
                },
                _ => {
                    let period = hold.min(steps - k) as f64 * params.dt;
                    let rates = draw_rates(&mut rng, &mut tracked, period, params.dt);
                    RotorCommand::Rates { collective, rates }
                }
            };
        }
        commands.push(command);
    }
    Ok(RandomClosedLoopManeuver {
        seed,
        mode,
        initial,
        commands,
    })
}

/// Tilt of `q` (body FRD → world NED): the angle between z_body and the world's z, rad.
fn tilt(q: &UnitQuaternion<f64>) -> f64 {
    (q * Vector3::z()).z.clamp(-1.0, 1.0).acos()
}

/// One hold's body-rate command (rad/s): roll and pitch rates uniform in
/// ±[`RANDOM_RATE_COMMAND`] and a yaw rate uniform in ±[`RANDOM_YAW_RATE_COMMAND`], drawn
/// until the attitude `tracked` (body FRD → world NED) turned at those rates keeps its tilt
/// within [`RANDOM_COMMANDED_TILT`] at every control period `dt` (s) of the hold `period`
/// (s); after [`RATE_DRAWS`] draws the roll and pitch rates are zero (the tilt is kept).
/// `tracked` moves to the attitude at the end of the hold.
fn draw_rates(
    rng: &mut ChaCha8Rng,
    tracked: &mut UnitQuaternion<f64>,
    period: f64,
    dt: f64,
) -> Vector3<f64> {
    let samples = (period / dt).round().max(1.0) as usize;
    let turned = |w: &Vector3<f64>, t: f64| *tracked * UnitQuaternion::from_scaled_axis(w * t);
    let within = |w: &Vector3<f64>| {
        (1..=samples)
            .all(|j| tilt(&turned(w, period * j as f64 / samples as f64)) <= RANDOM_COMMANDED_TILT)
    };
    let mut u = |a: f64| rng.random_range(-a..=a);
    let mut rates = None;
    for _ in 0..RATE_DRAWS {
        let w = Vector3::new(
            u(RANDOM_RATE_COMMAND),
            u(RANDOM_RATE_COMMAND),
            u(RANDOM_YAW_RATE_COMMAND),
        );
        if within(&w) {
            rates = Some(w);
            break;
        }
    }
    let w = rates.unwrap_or_else(|| Vector3::new(0.0, 0.0, u(RANDOM_YAW_RATE_COMMAND)));
    *tracked = turned(&w, period);
    w
}

/// Runs a [`RandomClosedLoopManeuver`] in rapier and in the analytic model under the same
/// inner loops `controller` (either kind; re-clocked to the world's substep), with the
/// plant effects `effects` (the motor lag only) and `rk4_substeps` RK4 steps per substep of
/// the reference; returns (position error m, attitude error rad) at the end. The comparison
/// is [`super::compare_closed_loop`]'s.
pub fn compare_random_closed_loop(
    params: &QuadParams,
    effects: &PlantEffects,
    controller: &FlightController,
    maneuver: &RandomClosedLoopManeuver,
    config: &PhysicsConfig,
    rk4_substeps: usize,
) -> Result<(f64, f64)> {
    let run = ClosedLoopRun {
        params,
        effects,
        controller,
        config,
        rk4_substeps,
    };
    let commands = &maneuver.commands;
    run.fly(&maneuver.initial, commands.len(), |k| commands[k])
}

/// Largest tilt (rad) rapier's body reaches flying `maneuver` under `controller` with
/// `config` and the plant effects `effects`, sampled at every control period.
pub fn closed_loop_peak_tilt(
    params: &QuadParams,
    effects: &PlantEffects,
    controller: &FlightController,
    maneuver: &RandomClosedLoopManeuver,
    config: &PhysicsConfig,
) -> Result<f64> {
    let config = PhysicsConfig {
        effects: *effects,
        ..*config
    };
    let mut world = QuadWorld::new(params, &config, 1)?;
    world.set_flight_controller(Some(controller.with_substep(world.substep())));
    world.set_state(0, &maneuver.initial);
    let mut peak = 0.0f64;
    for command in &maneuver.commands {
        world.step_commands(std::slice::from_ref(command));
        let s = world.state(0);
        let q = UnitQuaternion::from_euler_angles(s[idx::PHI], s[idx::THETA], s[idx::PSI]);
        peak = peak.max(tilt(&q));
    }
    Ok(peak)
}

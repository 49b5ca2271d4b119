//! Manoeuvres used to validate the rapier physics against the analytic model (fine-step
//! RK4): open-loop ones, each an initial state and a thrust schedule F(t) held per control
//! period ([`compare`]), and closed-loop ones, each an initial state and a rate or attitude
//! command schedule tracked by the inner loops at every substep ([`compare_closed_loop`]).

use ::nalgebra::{UnitQuaternion, Vector3};

use crate::error::{Error, Result};
use crate::flight::{FlightController, InnerLoopGains, LoopMemory, RotorCommand};
use crate::model::state::{body_rates, body_to_world, idx};
use crate::model::{rk4_integrate, QuadParams, State, Thrust};

use super::{PhysicsConfig, PlantEffects, QuadWorld};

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
/// with a [`FlightController`] on `params` and `gains` installed, stepped with the
/// manoeuvre's commands. The reference repeats exactly what the world does at each of the
/// `config.substeps` substeps h = dt / substeps of a control period: it evaluates the same
/// inner loops (its own fresh [`LoopMemory`]) at the reference's attitude and body rates,
/// moves each rotor's √F toward √F_cmd by the fraction 1 − e^{−h/τ_m} of the motor model,
/// and holds the resulting thrusts over the substep, integrated by `rk4_substeps` RK4 steps
/// of the analytic model. The only difference left is rapier's integrator.
///
/// The reference models the motor lag only: any other effect of `effects` (drag, ground
/// effect, wind, turbulence) is refused.
pub fn compare_closed_loop(
    params: &QuadParams,
    effects: &PlantEffects,
    gains: &InnerLoopGains,
    maneuver: &ClosedLoopManeuver,
    duration: f64,
    config: &PhysicsConfig,
    rk4_substeps: usize,
) -> Result<(f64, f64)> {
    let ideal = PlantEffects {
        motor_time_constant: effects.motor_time_constant,
        ..PlantEffects::default()
    };
    if *effects != ideal {
        return Err(Error::InvalidParameter(
            "compare_closed_loop: the analytic reference models the motor lag only; \
             drag, ground effect, wind and turbulence must be off"
                .into(),
        ));
    }
    if rk4_substeps == 0 {
        return Err(Error::InvalidParameter(
            "compare_closed_loop: rk4_substeps must be at least 1".into(),
        ));
    }
    gains.validate()?;
    let config = PhysicsConfig {
        effects: *effects,
        ..*config
    };
    let mut world = QuadWorld::new(params, &config, 1)?;
    let h = world.substep();
    let controller = FlightController::new(params, gains, h);
    world.set_flight_controller(Some(controller.clone()));
    world.set_state(0, &maneuver.initial);

    let lag = effects.lag_fraction(h);
    let mut memory = LoopMemory::default();
    let mut thrust = Thrust::repeat(params.hover_thrust());
    let mut x = maneuver.initial;
    let steps = (duration / params.dt).round() as usize;
    for k in 0..steps {
        let command = (maneuver.command)(params, k);
        world.step_commands(std::slice::from_ref(&command));
        for _ in 0..config.substeps {
            let attitude =
                UnitQuaternion::from_euler_angles(x[idx::PHI], x[idx::THETA], x[idx::PSI]);
            let rates = body_rates(&x);
            let command_n = controller.thrust(&command, &attitude, &rates, &mut memory);
            if lag == 1.0 {
                thrust = command_n;
            } else {
                for i in 0..4 {
                    let s = thrust[i].max(0.0).sqrt();
                    let s = s + (command_n[i].max(0.0).sqrt() - s) * lag;
                    thrust[i] = s * s;
                }
            }
            x = rk4_integrate(params, &x, &thrust, h, rk4_substeps);
        }
    }
    Ok(state_error(&world.state(0), &x))
}

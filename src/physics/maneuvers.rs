//! Open-loop manoeuvres used to validate the rapier physics against the analytic model
//! (fine-step RK4): each is an initial state and a thrust schedule F(t) held per control
//! period.

use ::nalgebra::UnitQuaternion;

use crate::model::state::{body_to_world, idx};
use crate::model::{rk4_integrate, QuadParams, State, Thrust};

use super::{PhysicsConfig, QuadWorld};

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

/// The standard manoeuvres: hover, climb, combined roll/pitch/yaw excitation and yaw spin,
/// all from non-trivial initial states.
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
                let h = p.hover_thrust();
                Thrust::new(
                    h * (1.0 + 0.04 * (3.0 * t).sin()),
                    h * (1.0 + 0.04 * (2.0 * t + 1.0).sin()),
                    h * (1.0 - 0.04 * (3.0 * t).sin()),
                    h * (1.0 + 0.04 * (5.0 * t + 2.0).cos()),
                )
            },
        },
        Maneuver {
            name: "yaw-spin",
            initial: state([
                0.0, 0.0, -3.0, 0.05, 0.05, 0.0, 0.0, 0.0, 0.0, 0.1, -0.1, 4.0,
            ]),
            thrust: |p, _| {
                let h = p.hover_thrust();
                Thrust::new(h * 1.05, h * 0.95, h * 1.05, h * 0.95)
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
) -> crate::Result<(f64, f64)> {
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

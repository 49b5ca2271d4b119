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

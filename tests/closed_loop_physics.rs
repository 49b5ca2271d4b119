//! rapier physics against the analytic 6-DoF model in closed loop: the inner loops of the
//! `ctbr` and `attitude` modes run at every physics substep on both sides, with the preset's
//! gains and motor lag, so only rapier's integrator differs from the fine-step RK4 reference.
//! Run in release mode: `cargo test --release --test closed_loop_physics`.

use rotorgym::airframe::{airframe, Airframe, AIRFRAME_NAMES};
use rotorgym::flight::{FlightController, InnerLoopGains, RotorCommand};
use rotorgym::model::{QuadParams, RotorLayout};
use rotorgym::physics::maneuvers::{
    closed_loop_maneuvers, compare, compare_closed_loop, standard_maneuvers, ClosedLoopManeuver,
};
use rotorgym::physics::{PhysicsConfig, PlantEffects};

const DURATION: f64 = 1.5;
/// The physics accuracy contract: 1 cm and 0.5° after 1.5 s.
const POSITION_BOUND: f64 = 0.01;
const ATTITUDE_BOUND_DEG: f64 = 0.5;

fn preset_effects(a: &Airframe) -> PlantEffects {
    PlantEffects {
        motor_time_constant: a.motor_time_constant,
        ..Default::default()
    }
}

fn with_layout(a: &Airframe, layout: RotorLayout) -> QuadParams {
    QuadParams {
        layout,
        ..a.params.clone()
    }
}

fn config(substeps: usize, solver_iterations: usize) -> PhysicsConfig {
    PhysicsConfig {
        substeps,
        solver_iterations,
        ..Default::default()
    }
}

/// RK4 steps per physics substep of the reference: at least 64 per control period.
fn rk4_per_substep(substeps: usize) -> usize {
    64usize.div_ceil(substeps).max(4)
}

/// rotorgym's inner loops with `gains` on `params`, run at `substeps` per control period.
fn rotorgym_loops(
    params: &QuadParams,
    gains: &InnerLoopGains,
    substeps: usize,
) -> FlightController {
    FlightController::new(params, gains, params.dt / substeps as f64)
}

fn closed_loop_error(
    a: &Airframe,
    layout: RotorLayout,
    m: &ClosedLoopManeuver,
    substeps: usize,
    solver_iterations: usize,
) -> (f64, f64) {
    let params = with_layout(a, layout);
    compare_closed_loop(
        &params,
        &preset_effects(a),
        &rotorgym_loops(&params, &a.gains, substeps),
        m,
        DURATION,
        &config(substeps, solver_iterations),
        rk4_per_substep(substeps),
    )
    .unwrap()
}

#[test]
fn every_preset_and_layout_tracks_the_model_in_closed_loop_at_its_inner_loop_substeps() {
    for name in AIRFRAME_NAMES {
        let a = airframe(name).unwrap();
        for layout in [RotorLayout::Plus, RotorLayout::X] {
            for m in closed_loop_maneuvers() {
                let (pos, att) =
                    closed_loop_error(&a, layout, &m, a.inner_loop_substeps, a.solver_iterations);
                assert!(
                    pos < POSITION_BOUND && att.to_degrees() < ATTITUDE_BOUND_DEG,
                    "{name} {layout:?} {} at {} × {}: {:.2} mm, {:.3} deg",
                    m.name,
                    a.inner_loop_substeps,
                    a.solver_iterations,
                    pos * 1e3,
                    att.to_degrees()
                );
            }
        }
    }
}

#[test]
fn closed_loop_error_falls_with_more_substeps() {
    for name in AIRFRAME_NAMES {
        let a = airframe(name).unwrap();
        for m in closed_loop_maneuvers() {
            let layout = a.params.layout;
            let (p2, a2) = closed_loop_error(&a, layout, &m, 2, 1);
            let (p16, a16) = closed_loop_error(&a, layout, &m, 16, 1);
            // rapier is first order: eight times the substeps, about an eighth of the error.
            assert!(
                p16 < p2 / 4.0 && a16 < a2 / 4.0,
                "{name} {}: {p16} m, {a16} rad at 16 substeps vs {p2} m, {a2} rad at 2",
                m.name
            );
        }
    }
}

#[test]
fn the_closed_loop_reference_reproduces_the_open_loop_one_for_thrust_commands() {
    // With thrust commands and ideal motors the inner loops pass the thrust through, so the
    // closed-loop comparison must agree with the open-loop one up to the RK4 error.
    let params = QuadParams::default();
    let m = ClosedLoopManeuver {
        name: "thrust",
        initial: standard_maneuvers()[2].initial,
        command: |p, k| RotorCommand::Thrust((standard_maneuvers()[2].thrust)(p, k)),
    };
    let gains = airframe("thesis").unwrap().gains;
    let cfg = config(2, 2);
    let (pc, ac) = compare_closed_loop(
        &params,
        &PlantEffects::default(),
        &rotorgym_loops(&params, &gains, 2),
        &m,
        DURATION,
        &cfg,
        32,
    )
    .unwrap();
    let (po, ao) = compare(&params, &standard_maneuvers()[2], DURATION, &cfg, 64).unwrap();
    assert!(
        (pc - po).abs() < 1e-7 && (ac - ao).abs() < 1e-7,
        "{pc} {ac} vs {po} {ao}"
    );
}

#[test]
fn the_closed_loop_comparison_refuses_effects_its_reference_does_not_model() {
    let a = airframe("thesis").unwrap();
    let effects = PlantEffects {
        drag: 0.1,
        ..Default::default()
    };
    let m = &closed_loop_maneuvers()[0];
    let loops = rotorgym_loops(&a.params, &a.gains, 2);
    assert!(compare_closed_loop(&a.params, &effects, &loops, m, 0.1, &config(2, 2), 4).is_err());
}

//! rapier physics against the analytic 6-DoF model (fine-step RK4).

use nalgebra::Vector3;
use rotorgym::model::state::{hover_state, idx};
use rotorgym::model::{airframe, QuadParams, RotorLayout, State, Thrust, AIRFRAME_NAMES};
use rotorgym::physics::maneuvers::{compare, standard_maneuvers};
use rotorgym::physics::{PhysicsConfig, QuadWorld};

#[test]
fn default_substeps_track_the_analytic_model_within_1cm_and_half_a_degree() {
    let params = QuadParams::default();
    for m in standard_maneuvers() {
        let (pos, att) = compare(&params, &m, 1.5, &PhysicsConfig::default(), 50).unwrap();
        assert!(pos < 0.01, "{}: position error {pos} m", m.name);
        assert!(
            att.to_degrees() < 0.5,
            "{}: attitude error {} deg",
            m.name,
            att.to_degrees()
        );
    }
}

#[test]
fn every_preset_and_layout_tracks_the_model_open_loop_at_its_default_substeps() {
    // The preset's own (substeps, solver_iterations), so the test follows its defaults.
    for name in AIRFRAME_NAMES {
        let a = airframe(name).unwrap();
        let physics = PhysicsConfig {
            substeps: a.substeps,
            solver_iterations: a.solver_iterations,
            ..Default::default()
        };
        for layout in [RotorLayout::Plus, RotorLayout::X] {
            let params = QuadParams {
                layout,
                ..a.params.clone()
            };
            for m in standard_maneuvers() {
                let (pos, att) = compare(&params, &m, 1.5, &physics, 64).unwrap();
                assert!(
                    pos < 0.01 && att.to_degrees() < 0.5,
                    "{name} {layout:?} {} at {} × {}: {:.2} mm, {:.3} deg",
                    m.name,
                    a.substeps,
                    a.solver_iterations,
                    pos * 1e3,
                    att.to_degrees()
                );
            }
        }
    }
}

#[test]
fn error_falls_with_more_substeps() {
    let params = QuadParams::default();
    for m in standard_maneuvers().into_iter().skip(1) {
        let coarse = PhysicsConfig {
            substeps: 1,
            solver_iterations: 1,
            ..Default::default()
        };
        let fine = PhysicsConfig {
            substeps: 8,
            solver_iterations: 1,
            ..Default::default()
        };
        let (p1, _) = compare(&params, &m, 1.5, &coarse, 50).unwrap();
        let (p8, _) = compare(&params, &m, 1.5, &fine, 50).unwrap();
        assert!(p8 < p1 / 4.0, "{}: {p8} vs {p1}", m.name);
    }
}

#[test]
fn state_round_trips_through_the_rigid_body() {
    let params = QuadParams::default();
    let mut world = QuadWorld::new(&params, &PhysicsConfig::default(), 2).unwrap();
    let s = State::from_column_slice(&[
        1.0, -2.0, -3.0, 0.3, -0.4, 2.5, 0.7, -0.2, 0.1, 0.5, -1.5, 2.0,
    ]);
    world.set_state(1, &s);
    let back = world.state(1);
    assert!((back - s).norm() < 1e-12, "{back} vs {s}");
}

#[test]
fn bodies_in_one_world_do_not_interact() {
    // Two quadrotors at the same place follow the same single-body trajectory.
    let params = QuadParams::default();
    let cfg = PhysicsConfig::default();
    let s = hover_state(Vector3::new(0.0, 0.0, -2.0));
    let mut pair = QuadWorld::new(&params, &cfg, 2).unwrap();
    let mut single = QuadWorld::new(&params, &cfg, 1).unwrap();
    pair.set_state(0, &s);
    pair.set_state(1, &s);
    single.set_state(0, &s);
    let f = Thrust::new(1.3, 1.1, 1.2, 1.0);
    for _ in 0..100 {
        pair.step(&[f, f]);
        single.step(&[f]);
    }
    assert!((pair.state(0) - single.state(0)).norm() < 1e-9);
    assert!((pair.state(1) - single.state(0)).norm() < 1e-9);
}

#[test]
fn a_dropped_quadrotor_touches_the_ground() {
    let params = QuadParams::default();
    let mut world = QuadWorld::new(&params, &PhysicsConfig::default(), 1).unwrap();
    world.set_state(0, &hover_state(Vector3::new(0.0, 0.0, -0.5)));
    assert!(!world.ground_contact(0));
    let mut touched_at = None;
    for k in 0..200 {
        world.step(&[Thrust::zeros()]);
        if world.ground_contact(0) {
            touched_at = Some(k);
            break;
        }
    }
    // Free fall from 0.5 m with the box's lower face 0.075 m below the centre: about 0.29 s.
    let k = touched_at.expect("no ground contact after 2 s of free fall");
    let t = (k + 1) as f64 * params.dt;
    let expected = (2.0 * (0.5 - params.frame[2] / 2.0) / params.gravity).sqrt();
    assert!(
        (t - expected).abs() < 0.05,
        "contact at {t} s, expected about {expected} s"
    );
    assert!(world.state(0)[idx::Z] < 0.0);
}

#[test]
fn only_quadrotors_within_reach_of_the_ground_take_part_in_collision_detection() {
    let params = QuadParams::default();
    let mut world = QuadWorld::new(&params, &PhysicsConfig::default(), 2).unwrap();
    world.set_state(0, &hover_state(Vector3::new(0.0, 0.0, -3.0)));
    world.set_state(1, &hover_state(Vector3::new(1.0, 0.0, -0.5)));
    let hover = Thrust::repeat(params.hover_thrust());
    world.step(&[hover, Thrust::zeros()]);
    // The high one is out of the broad phase, the low one (0.5 m, falling) is in it.
    assert_eq!(world.colliders_enabled(), 1);
    let mut touched = false;
    for _ in 0..100 {
        world.step(&[hover, Thrust::zeros()]);
        touched |= world.ground_contact(1);
        assert!(!world.ground_contact(0));
    }
    assert!(touched, "the falling quadrotor must still reach the ground");
    assert_eq!(world.active_contact_pairs(), 1);
}

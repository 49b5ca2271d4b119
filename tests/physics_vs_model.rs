//! rapier physics against the analytic 6-DoF model (fine-step RK4).

use nalgebra::Vector3;
use rotorgym::airframe::{airframe, AIRFRAME_NAMES};
use rotorgym::env::{EnvConfig, ParamValue, Task};
use rotorgym::flight::FlightController;
use rotorgym::model::state::{hover_state, idx};
use rotorgym::model::{QuadParams, RotorLayout, State, Thrust};
use rotorgym::physics::maneuvers::{
    closed_loop_maneuvers, compare, compare_closed_loop, compare_random, random_maneuver,
    standard_maneuvers,
};
use rotorgym::physics::{PhysicsConfig, QuadWorld};

/// The physics accuracy contract: 1 cm and 0.5° after 1.5 s.
const POSITION_BOUND: f64 = 0.01;
const ATTITUDE_BOUND_DEG: f64 = 0.5;
/// Seeds of the random open-loop manoeuvres every plant is held to.
const RANDOM_SEEDS: std::ops::Range<u64> = 0..32;

/// Worst (position m, attitude deg) over the random manoeuvres of [`RANDOM_SEEDS`] of the
/// plant `params` with motor lag `tau` (s) at `config`, against fine-step RK4.
fn worst_random_error(params: &QuadParams, tau: f64, config: &PhysicsConfig) -> (f64, f64) {
    let (mut pos, mut att) = (0.0f64, 0.0f64);
    for seed in RANDOM_SEEDS {
        let m = random_maneuver(params, seed, 1.5);
        let (p, a) = compare_random(params, &m, tau, config, 64).unwrap();
        pos = pos.max(p);
        att = att.max(a.to_degrees());
    }
    (pos, att)
}

/// The Crazyflie-sized plant built by keyword on the default (thesis) preset.
fn hand_built(mode: &str) -> EnvConfig {
    let overrides: Vec<(String, ParamValue)> = vec![
        ("mass".into(), ParamValue::Number(0.027)),
        (
            "inertia".into(),
            ParamValue::List(vec![1.4e-5, 1.4e-5, 2.17e-5]),
        ),
        ("arm".into(), ParamValue::Number(0.0397)),
        ("rotor_layout".into(), ParamValue::Text("x".into())),
        ("action_mode".into(), ParamValue::Text(mode.into())),
    ];
    EnvConfig::from_overrides(Task::Hover, &overrides).unwrap()
}

#[test]
fn the_substep_rule_gives_the_presets_their_figures_and_follows_a_hand_built_plant() {
    let substeps = |overrides: &[(&str, &str)]| {
        let o: Vec<(String, ParamValue)> = overrides
            .iter()
            .map(|(k, v)| (k.to_string(), ParamValue::Text(v.to_string())))
            .collect();
        EnvConfig::from_overrides(Task::Hover, &o)
            .unwrap()
            .physics
            .substeps
    };
    // The thesis airframe keeps the substeps its results were made with, in either layout.
    assert_eq!(EnvConfig::new(Task::Hover).physics.substeps, 2);
    assert_eq!(substeps(&[]), 2);
    assert_eq!(substeps(&[("rotor_layout", "x")]), 2);
    for mode in ["ctbr", "attitude"] {
        assert_eq!(substeps(&[("action_mode", mode)]), 4);
        assert_eq!(substeps(&[("airframe", "cf2x"), ("action_mode", mode)]), 4);
    }
    assert_eq!(substeps(&[("airframe", "cf2x")]), 4);
    // A Crazyflie-sized plant on the thesis preset turns twice as fast: 4 substeps.
    assert_eq!(hand_built("motor").physics.substeps, 4);
    assert_eq!(hand_built("ctbr").physics.substeps, 4);
    // An explicit substeps= wins.
    let o = vec![
        ("mass".into(), ParamValue::Number(0.027)),
        ("substeps".into(), ParamValue::Number(3.0)),
    ];
    let c = EnvConfig::from_overrides(Task::Hover, &o).unwrap();
    assert_eq!(c.physics.substeps, 3);
}

/// Worst error over [`RANDOM_SEEDS`] measured at the default substeps (mm, deg); the test
/// holds each to 1.25 × these, and all to the 1 cm / 0.5° contract.
const MEASURED_RANDOM: [(&str, RotorLayout, f64, f64); 4] = [
    ("thesis", RotorLayout::Plus, 7.59, 0.109),
    ("thesis", RotorLayout::X, 7.64, 0.109),
    ("cf2x", RotorLayout::Plus, 5.40, 0.144),
    ("cf2x", RotorLayout::X, 4.95, 0.136),
];

#[test]
fn every_preset_and_layout_tracks_the_model_on_random_manoeuvres_at_its_default_substeps() {
    for (name, layout, mm, deg) in MEASURED_RANDOM {
        let a = airframe(name).unwrap();
        let params = QuadParams {
            layout,
            ..a.params.clone()
        };
        let physics = PhysicsConfig {
            substeps: a.substeps,
            solver_iterations: a.solver_iterations,
            ..Default::default()
        };
        let (pos, att) = worst_random_error(&params, a.motor_time_constant, &physics);
        let what = format!(
            "{name} {layout:?} at {} substeps: {:.2} mm, {:.3} deg",
            a.substeps,
            pos * 1e3,
            att
        );
        assert!(pos < POSITION_BOUND && att < ATTITUDE_BOUND_DEG, "{what}");
        assert!(pos * 1e3 < 1.25 * mm && att < 1.25 * deg, "{what}");
    }
}

#[test]
fn a_hand_built_crazyflie_plant_tracks_the_model_at_the_substeps_the_env_chooses() {
    let c = hand_built("motor");
    let tau = c.physics.effects.motor_time_constant;
    let (pos, att) = worst_random_error(&c.params, tau, &c.physics);
    assert!(
        pos < POSITION_BOUND && att < ATTITUDE_BOUND_DEG && pos * 1e3 < 1.25 * 5.62,
        "{} substeps: {:.2} mm, {:.3} deg",
        c.physics.substeps,
        pos * 1e3,
        att
    );
    // At the thesis airframe's 2 substeps the same plant departs 11.2 mm.
    let thesis_steps = PhysicsConfig {
        substeps: 2,
        ..c.physics
    };
    let (pos, _) = worst_random_error(&c.params, tau, &thesis_steps);
    assert!(pos > POSITION_BOUND, "{:.2} mm", pos * 1e3);
    // Its inner loops (thesis gains) at the substeps ctbr and attitude choose.
    let c = hand_built("ctbr");
    for m in closed_loop_maneuvers() {
        let loops = FlightController::new(
            &c.params,
            &c.action.gains,
            c.params.dt / c.physics.substeps as f64,
        );
        let (pos, att) = compare_closed_loop(
            &c.params,
            &c.physics.effects,
            &loops,
            &m,
            1.5,
            &c.physics,
            64usize.div_ceil(c.physics.substeps),
        )
        .unwrap();
        assert!(
            pos < POSITION_BOUND && att.to_degrees() < ATTITUDE_BOUND_DEG,
            "{} at {} substeps: {:.2} mm, {:.3} deg",
            m.name,
            c.physics.substeps,
            pos * 1e3,
            att.to_degrees()
        );
    }
}

#[test]
fn random_manoeuvres_are_deterministic_and_within_their_envelope() {
    let p = airframe("cf2x").unwrap().params;
    let a = random_maneuver(&p, 7, 1.5);
    assert_eq!(a, random_maneuver(&p, 7, 1.5));
    assert_ne!(a, random_maneuver(&p, 8, 1.5));
    assert_eq!(a.commands.len(), 150);
    let s = &a.initial;
    let speed = Vector3::new(s[idx::U], s[idx::V], s[idx::W]).norm();
    assert!(speed <= 0.5 && s[idx::P].abs() <= 0.5 && s[idx::Q].abs() <= 0.5);
    assert!(s[idx::R].abs() <= 2.0);
    let hover = p.hover_thrust();
    for (k, f) in a.commands.iter().enumerate() {
        assert!(f.iter().all(|f| (f / hover - 1.0).abs() <= 0.03 + 1e-12));
        // Steps every 0.1 s, held in between.
        if k % 10 != 0 {
            assert_eq!(*f, a.commands[k - 1]);
        }
    }
}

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

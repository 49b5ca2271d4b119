//! rapier physics against the analytic 6-DoF model (fine-step RK4) under the Crazyflie
//! firmware's loop (`inner_loop="crazyflie"`) and, for comparison, rotorgym's, on seeded
//! random closed-loop manoeuvres: both sides run the same controller with their own memory,
//! sampled at the same substeps, with the preset's motor lag (rise and fall), so only
//! rapier's integrator differs. The firmware is held with its motor-stop rule off
//! (`thrust_min` = 0): a rotor commanded below `THRUST_MIN` stops, a jump of 19 % of hover on
//! the cf2x, so two trajectories a substep's error apart can get commands that far apart and
//! no substep count bounds their distance (docs/physics.md, firmware loop).
//! Run in release mode: `cargo test --release --test firmware_physics`.

use rotorgym::env::{EnvConfig, ParamValue, Task};
use rotorgym::flight::{ActionMode, FlightController, RotorCommand};
use rotorgym::physics::maneuvers::{
    closed_loop_maneuvers, closed_loop_peak_tilt, compare_closed_loop, compare_random_closed_loop,
    random_closed_loop_maneuver, RANDOM_ANGLE_COMMAND, RANDOM_COLLECTIVE_STEP, RANDOM_RATE_COMMAND,
    RANDOM_YAW_RATE_COMMAND,
};
use rotorgym::physics::substeps::{rate_loop_damping, FIRMWARE_DAMPING};
use rotorgym::physics::PhysicsConfig;

/// The physics accuracy contract: 1 cm and 0.5° after 1.5 s.
const POSITION_BOUND_MM: f64 = 10.0;
const ATTITUDE_BOUND_DEG: f64 = 0.5;
const DURATION: f64 = 1.5;
/// Seeds of the random closed-loop manoeuvres.
const SEEDS: std::ops::Range<u64> = 0..32;

/// The env's configuration of `airframe` under `inner_loop` in `mode`, as shipped.
fn shipped(airframe: &str, inner_loop: &str, mode: &str) -> EnvConfig {
    let text = |v: &str| ParamValue::Text(v.into());
    let overrides = vec![
        ("airframe".to_string(), text(airframe)),
        ("inner_loop".to_string(), text(inner_loop)),
        ("action_mode".to_string(), text(mode)),
    ];
    EnvConfig::from_overrides(Task::Hover, &overrides).unwrap()
}

/// [`shipped`] with the firmware's motor-stop rule off (`thrust_min` = 0).
fn config(airframe: &str, inner_loop: &str, mode: &str) -> EnvConfig {
    let mut c = shipped(airframe, inner_loop, mode);
    c.action.firmware.thrust_min = 0.0;
    c
}

/// The inner loops of `c`, run at `substeps` per control period.
fn loops(c: &EnvConfig, substeps: usize) -> FlightController {
    FlightController::with_loop(
        c.action.inner_loop,
        &c.params,
        &c.action.gains,
        &c.action.firmware,
        c.params.dt / substeps as f64,
    )
    .unwrap()
}

/// Worst (position mm, attitude deg) over `seeds` random closed-loop manoeuvres of `c` at
/// `substeps`, against RK4 with 64 steps per control period.
fn worst(c: &EnvConfig, substeps: usize, seeds: std::ops::Range<u64>) -> (f64, f64) {
    let physics = PhysicsConfig {
        substeps,
        ..c.physics
    };
    let fc = loops(c, substeps);
    let (mut pos, mut att) = (0.0f64, 0.0f64);
    for seed in seeds {
        let m = random_closed_loop_maneuver(&c.params, c.action.mode, seed, DURATION).unwrap();
        let rk4 = 64usize.div_ceil(substeps);
        let (p, a) =
            compare_random_closed_loop(&c.params, &c.physics.effects, &fc, &m, &physics, rk4)
                .unwrap();
        pos = pos.max(p * 1e3);
        att = att.max(a.to_degrees());
    }
    (pos, att)
}

/// Worst error over [`SEEDS`] at the default substeps (mm, deg), measured on a 2-core AMD
/// EPYC (the figures are deterministic): airframe, inner loop, mode, default substeps,
/// position, attitude. The test holds each to 1.25 × these, and all to the contract.
const MEASURED: [(&str, &str, &str, usize, f64, f64); 12] = [
    ("cf2x", "crazyflie", "ctbr", 15, 7.29, 0.100),
    ("cf2x", "crazyflie", "attitude", 15, 5.33, 0.200),
    ("cf2x_l250", "crazyflie", "ctbr", 10, 5.32, 0.075),
    ("cf2x_l250", "crazyflie", "attitude", 10, 4.87, 0.091),
    ("cf21bl", "crazyflie", "ctbr", 5, 5.54, 0.095),
    ("cf21bl", "crazyflie", "attitude", 5, 1.35, 0.070),
    ("cf2x", "rotorgym", "ctbr", 4, 4.61, 0.098),
    ("cf2x", "rotorgym", "attitude", 4, 1.96, 0.092),
    ("cf2x_l250", "rotorgym", "ctbr", 5, 3.64, 0.082),
    ("cf2x_l250", "rotorgym", "attitude", 5, 1.54, 0.072),
    ("cf21bl", "rotorgym", "ctbr", 4, 4.57, 0.098),
    ("cf21bl", "rotorgym", "attitude", 4, 1.93, 0.084),
];

#[test]
fn every_crazyflie_preset_tracks_the_model_on_random_closed_loop_manoeuvres_at_its_defaults() {
    for (name, inner_loop, mode, substeps, mm, deg) in MEASURED {
        let c = config(name, inner_loop, mode);
        assert_eq!(c.physics.substeps, substeps, "{name} {inner_loop} {mode}");
        let (pos, att) = worst(&c, substeps, SEEDS);
        let what = format!("{name} {inner_loop} {mode} at {substeps}: {pos:.2} mm, {att:.3} deg");
        assert!(
            pos < POSITION_BOUND_MM && att < ATTITUDE_BOUND_DEG,
            "{what}"
        );
        assert!(pos < 1.25 * mm && att < 1.25 * deg, "{what}");
    }
}

#[test]
fn the_firmware_loops_error_falls_first_order_with_the_substeps() {
    // Twice the substeps (the firmware still at 500 Hz): about half the error.
    for name in ["cf2x", "cf2x_l250", "cf21bl"] {
        for mode in ["ctbr", "attitude"] {
            let c = config(name, "crazyflie", mode);
            let d = c.physics.substeps;
            let (p1, a1) = worst(&c, d, 0..8);
            let (p2, a2) = worst(&c, 2 * d, 0..8);
            let what = format!("{name} {mode}: {p1:.2} mm, {a1:.3}° at {d}; {p2:.2} mm, {a2:.3}°");
            assert!(p2 > 0.35 * p1 && p2 < 0.6 * p1, "{what}");
            assert!(a2 > 0.35 * a1 && a2 < 0.6 * a1, "{what}");
        }
    }
    // The old rule's one substep per firmware update breaks the contract on the cf2x.
    let c = config("cf2x", "crazyflie", "ctbr");
    let (pos, _) = worst(&c, 5, SEEDS);
    assert!(pos > POSITION_BOUND_MM, "{pos:.2} mm");
}

#[test]
fn the_default_substeps_split_each_firmware_update_as_its_damping_asks() {
    for (name, per_update, damping) in [
        ("cf2x", 3, 0.258),
        ("cf2x_l250", 2, 0.271),
        ("cf21bl", 1, 0.450),
    ] {
        for mode in ["ctbr", "attitude"] {
            let c = config(name, "crazyflie", mode);
            assert_eq!(c.physics.substeps, 5 * per_update, "{name} {mode}");
        }
        let c = config(name, "crazyflie", "ctbr");
        let cf = rotorgym::flight::CrazyflieLoop::new(&c.params, &c.action.firmware).unwrap();
        let g = cf.equivalent_gains(&c.params);
        let e = &c.physics.effects;
        let tau = e.motor_time_constant.max(e.fall_time_constant());
        let zeta = rate_loop_damping(g.rate[0], g.rate_damping[0], tau).min(rate_loop_damping(
            g.rate[1],
            g.rate_damping[1],
            tau,
        ));
        assert!((zeta - damping).abs() < 1e-3, "{name}: ζ = {zeta}");
        assert_eq!(
            (FIRMWARE_DAMPING / zeta).powi(2).ceil() as usize,
            per_update
        );
        // motor mode keeps its own rule.
        let motor = rotorgym::airframe::airframe(name).unwrap().substeps;
        assert_eq!(config(name, "crazyflie", "motor").physics.substeps, motor);
    }
    // A faster motor on the cf2x keeps one substep per update.
    let text = |v: &str| ParamValue::Text(v.into());
    let fast = EnvConfig::from_overrides(
        Task::Hover,
        &[
            ("airframe".into(), text("cf2x")),
            ("inner_loop".into(), text("crazyflie")),
            ("action_mode".into(), text("ctbr")),
            ("motor_time_constant".into(), ParamValue::Number(0.05)),
        ],
    )
    .unwrap();
    assert_eq!(fast.physics.substeps, 5);
}

#[test]
fn random_closed_loop_manoeuvres_are_deterministic_and_within_their_envelope() {
    let c = config("cf2x", "crazyflie", "ctbr");
    let p = &c.params;
    assert!(random_closed_loop_maneuver(p, ActionMode::Motor, 0, DURATION).is_err());
    let weight = p.mass * p.gravity;
    for mode in [ActionMode::Ctbr, ActionMode::Attitude] {
        let a = random_closed_loop_maneuver(p, mode, 3, DURATION).unwrap();
        assert_eq!(
            a,
            random_closed_loop_maneuver(p, mode, 3, DURATION).unwrap()
        );
        assert_ne!(
            a,
            random_closed_loop_maneuver(p, mode, 4, DURATION).unwrap()
        );
        assert_eq!(a.commands.len(), 150);
        for (k, command) in a.commands.iter().enumerate() {
            // Steps every 0.1 s, held in between.
            if k % 10 != 0 {
                assert_eq!(*command, a.commands[k - 1]);
            }
            let (collective, ok) = match *command {
                RotorCommand::Rates { collective, rates } => (
                    collective,
                    rates.x.abs() <= RANDOM_RATE_COMMAND
                        && rates.y.abs() <= RANDOM_RATE_COMMAND
                        && rates.z.abs() <= RANDOM_YAW_RATE_COMMAND,
                ),
                RotorCommand::Attitude {
                    collective,
                    roll,
                    pitch,
                    yaw_rate,
                } => (
                    collective,
                    roll.abs() <= RANDOM_ANGLE_COMMAND
                        && pitch.abs() <= RANDOM_ANGLE_COMMAND
                        && yaw_rate.abs() <= RANDOM_YAW_RATE_COMMAND,
                ),
                RotorCommand::Thrust(_) => (0.0, false),
            };
            assert!(ok, "{mode:?} {command:?}");
            assert!((collective / weight - 1.0).abs() <= RANDOM_COLLECTIVE_STEP + 1e-12);
        }
    }
}

#[test]
fn the_body_stays_far_below_the_euler_reference_limit() {
    // Far below π/2: the firmware's peak tilt over the 32 seeds is 0.52 rad (cf2x, ctbr).
    for name in ["cf2x", "cf2x_l250", "cf21bl"] {
        for mode in ["ctbr", "attitude"] {
            let c = config(name, "crazyflie", mode);
            let fc = loops(&c, c.physics.substeps);
            for seed in 0..8 {
                let m =
                    random_closed_loop_maneuver(&c.params, c.action.mode, seed, DURATION).unwrap();
                let tilt =
                    closed_loop_peak_tilt(&c.params, &c.physics.effects, &fc, &m, &c.physics)
                        .unwrap();
                assert!(tilt < 0.7, "{name} {mode} seed {seed}: {tilt} rad");
            }
        }
    }
}

#[test]
fn the_comparison_reclocks_the_controller_to_the_worlds_substep() {
    // Built at any substep, the loops run at the world's: the same figures bit for bit.
    let c = config("cf2x", "rotorgym", "ctbr");
    let m = &closed_loop_maneuvers()[0];
    let run = |fc: &FlightController| {
        compare_closed_loop(&c.params, &c.physics.effects, fc, m, 0.5, &c.physics, 8).unwrap()
    };
    let at_world = loops(&c, c.physics.substeps);
    assert_eq!(run(&at_world), run(&loops(&c, 1)));
    let c = config("cf21bl", "crazyflie", "attitude");
    let m = random_closed_loop_maneuver(&c.params, c.action.mode, 0, 0.5).unwrap();
    let run = |fc: &FlightController| {
        compare_random_closed_loop(&c.params, &c.physics.effects, fc, &m, &c.physics, 8).unwrap()
    };
    assert_eq!(run(&loops(&c, c.physics.substeps)), run(&loops(&c, 3)));
}

/// Worst error over the standard closed-loop manoeuvres (rate steps, attitude steps) under
/// the firmware as shipped (motor stop on) at the default substeps (mm, deg), measured.
const MEASURED_STEPS: [(&str, f64, f64); 3] = [
    ("cf2x", 0.75, 0.050),
    ("cf2x_l250", 5.28, 0.193),
    ("cf21bl", 1.84, 0.115),
];

#[test]
fn the_standard_closed_loop_manoeuvres_hold_under_the_firmware_as_shipped() {
    // Gentler than the random ones (one axis at a time): within the contract even with the
    // motor-stop rule, which the cf2x_l250's rate steps cross (5.1 mm still at 20 substeps).
    for (name, mm, deg) in MEASURED_STEPS {
        let c = shipped(name, "crazyflie", "ctbr");
        let fc = loops(&c, c.physics.substeps);
        let rk4 = 64usize.div_ceil(c.physics.substeps);
        let (mut pos, mut att) = (0.0f64, 0.0f64);
        for m in closed_loop_maneuvers() {
            let (p, a) = compare_closed_loop(
                &c.params,
                &c.physics.effects,
                &fc,
                &m,
                DURATION,
                &c.physics,
                rk4,
            )
            .unwrap();
            pos = pos.max(p * 1e3);
            att = att.max(a.to_degrees());
        }
        let what = format!("{name}: {pos:.2} mm, {att:.3} deg");
        assert!(
            pos < POSITION_BOUND_MM && att < ATTITUDE_BOUND_DEG,
            "{what}"
        );
        assert!(pos < 1.25 * mm && att < 1.25 * deg, "{what}");
    }
}

//! Prints the random closed-loop figures of docs/physics.md: for each Crazyflie preset under
//! `inner_loop="crazyflie"` and `"rotorgym"`, in `ctbr` and `attitude`, the worst error of
//! rapier against the fine-step RK4 model after 1.5 s over the seeded random closed-loop
//! manoeuvres (`physics::maneuvers::random_closed_loop_maneuver`), at the env's default
//! substeps (`*`) and at 2× and 4× them (and at 5, one substep per firmware update), with
//! the preset's motor lag (rise and fall), the peak tilt rapier's body reaches, and the
//! wall time of the comparisons. The firmware's loop is measured twice: as shipped, and with
//! its motor-stop rule off (`thrust_min` = 0, "crazyflie, no stop"), the loop the accuracy
//! contract is held on.
//!
//! `cargo run --release --example closed_loop_random [seeds] [airframe...]` (default 32
//! seeds, the tests' ones, and the three Crazyflie presets).
use std::time::Instant;

use rotorgym::env::{EnvConfig, ParamValue, Task};
use rotorgym::flight::{ActionMode, FlightController};
use rotorgym::physics::maneuvers::{
    closed_loop_peak_tilt, compare_random_closed_loop, random_closed_loop_maneuver,
};
use rotorgym::physics::PhysicsConfig;

/// The env's configuration of `airframe` under `inner_loop` in `mode`.
fn env_config(airframe: &str, inner_loop: &str, mode: &str) -> rotorgym::Result<EnvConfig> {
    let text = |v: &str| ParamValue::Text(v.into());
    let overrides = vec![
        ("airframe".to_string(), text(airframe)),
        ("inner_loop".to_string(), text(inner_loop)),
        ("action_mode".to_string(), text(mode)),
    ];
    EnvConfig::from_overrides(Task::Hover, &overrides)
}

/// Worst (position m, attitude rad, peak tilt rad) over `seeds` random manoeuvres of `c`
/// at `substeps`.
fn worst(c: &EnvConfig, substeps: usize, seeds: u64) -> rotorgym::Result<(f64, f64, f64)> {
    let physics = PhysicsConfig {
        substeps,
        ..c.physics
    };
    let loops = FlightController::with_loop(
        c.action.inner_loop,
        &c.params,
        &c.action.gains,
        &c.action.firmware,
        c.params.dt / substeps as f64,
    )?;
    let effects = &c.physics.effects;
    let (mut pos, mut att, mut tilt) = (0.0f64, 0.0f64, 0.0f64);
    for seed in 0..seeds {
        let m = random_closed_loop_maneuver(&c.params, c.action.mode, seed, 1.5)?;
        let rk4 = 64usize.div_ceil(substeps);
        let (p, a) = compare_random_closed_loop(&c.params, effects, &loops, &m, &physics, rk4)?;
        pos = pos.max(p);
        att = att.max(a);
        tilt = tilt.max(closed_loop_peak_tilt(
            &c.params, effects, &loops, &m, &physics,
        )?);
    }
    Ok((pos, att, tilt))
}

fn main() -> rotorgym::Result<()> {
    let mut args = std::env::args().skip(1);
    let seeds: u64 = match args.next() {
        Some(s) => s.parse().map_err(|_| {
            rotorgym::Error::InvalidParameter(format!("seeds must be a whole number, got {s}"))
        })?,
        None => 32,
    };
    let mut airframes: Vec<String> = args.collect();
    if airframes.is_empty() {
        airframes = ["cf2x", "cf2x_l250", "cf21bl"].map(String::from).to_vec();
    }
    println!("| airframe | inner loop | mode | substeps | position (mm) | attitude (°) | peak tilt (rad) | time (s) |");
    println!("|---|---|---|---|---|---|---|---|");
    for name in &airframes {
        for (inner_loop, label) in [
            ("crazyflie", "crazyflie, no stop"),
            ("crazyflie", "crazyflie"),
            ("rotorgym", "rotorgym"),
        ] {
            for mode in ["ctbr", "attitude"] {
                let mut c = env_config(name, inner_loop, mode)?;
                assert_ne!(c.action.mode, ActionMode::Motor);
                if label.ends_with("no stop") {
                    c.action.firmware.thrust_min = 0.0;
                }
                let d = c.physics.substeps;
                let mut counts = vec![d, 2 * d, 4 * d];
                if inner_loop == "crazyflie" && d != 5 {
                    counts.insert(0, 5);
                }
                for substeps in counts {
                    let start = Instant::now();
                    let (pos, att, tilt) = worst(&c, substeps, seeds)?;
                    let mark = if substeps == d { "*" } else { "" };
                    println!(
                        "| {name} | {label} | {mode} | {substeps}{mark} | {:.2} | {:.3} | {:.2} | {:.1} |",
                        pos * 1e3,
                        att.to_degrees(),
                        tilt,
                        start.elapsed().as_secs_f64()
                    );
                }
            }
        }
    }
    Ok(())
}

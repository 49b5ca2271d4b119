//! Prints the random-manoeuvre figures of docs/physics.md: for each preset and layout and for a
//! Crazyflie-sized plant built on the thesis preset (with and without a 0.15 s motor lag),
//! the worst error of rapier against the fine-step RK4 model after 1.5 s over the seeded
//! random open-loop manoeuvres (`physics::maneuvers::random_maneuver`), per number of
//! substeps; `*` marks the substeps the rule of `physics::substeps` picks in `motor` mode.
//!
//! `cargo run --release --example substep_random [seeds]` (default 32: the tests' seeds).
use rotorgym::airframe::airframe;
use rotorgym::model::{QuadParams, RotorLayout};
use rotorgym::physics::maneuvers::{compare_random, random_maneuver};
use rotorgym::physics::substeps::motor_substeps;
use rotorgym::physics::PhysicsConfig;

fn main() -> rotorgym::Result<()> {
    let seeds: u64 = match std::env::args().nth(1) {
        Some(s) => s.parse().map_err(|_| {
            rotorgym::Error::InvalidParameter(format!("seeds must be a whole number, got {s}"))
        })?,
        None => 32,
    };
    let thesis = airframe("thesis")?;
    let cf = airframe("cf2x")?;
    let hand = QuadParams {
        mass: 0.027,
        inertia: [1.4e-5, 1.4e-5, 2.17e-5],
        arm: 0.0397,
        layout: RotorLayout::X,
        ..QuadParams::default()
    };
    let layout = |p: &QuadParams, layout| QuadParams {
        layout,
        ..p.clone()
    };
    let plants = [
        ("thesis plus", thesis.params.clone(), 0.0),
        ("thesis x", layout(&thesis.params, RotorLayout::X), 0.0),
        ("cf2x plus", layout(&cf.params, RotorLayout::Plus), 0.15),
        ("cf2x x", cf.params.clone(), 0.15),
        ("hand-built x", hand.clone(), 0.0),
        ("hand-built x, τ_m 0.15 s", hand, 0.15),
    ];
    println!("| plant | substeps | position (mm) | attitude (°) |");
    println!("|---|---|---|---|");
    for (name, p, tau) in &plants {
        let chosen = motor_substeps(p);
        for substeps in [1usize, 2, 3, 4, 8] {
            let config = PhysicsConfig {
                substeps,
                solver_iterations: 2,
                ..Default::default()
            };
            let (mut pos, mut att) = (0.0f64, 0.0f64);
            for seed in 0..seeds {
                let m = random_maneuver(p, seed, 1.5);
                let (e, a) = compare_random(p, &m, *tau, &config, 64)?;
                pos = pos.max(e);
                att = att.max(a);
            }
            let mark = if substeps == chosen { "*" } else { "" };
            println!(
                "| {name} | {substeps}{mark} | {:.2} | {:.3} |",
                pos * 1e3,
                att.to_degrees()
            );
        }
    }
    Ok(())
}

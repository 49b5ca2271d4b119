//! Prints the README's substep table: for each physics configuration, the worst error of
//! rapier against the fine-step RK4 model over the standard manoeuvres after 1.5 s, and the
//! cost of one control step of a one-body world relative to the default configuration.
use std::time::Instant;

use rotorgym::model::{state::hover_state, QuadParams, Thrust};
use rotorgym::physics::maneuvers::{compare, standard_maneuvers};
use rotorgym::physics::{PhysicsConfig, QuadWorld};

fn step_cost(params: &QuadParams, config: &PhysicsConfig) -> rotorgym::Result<f64> {
    let mut world = QuadWorld::new(params, config, 1)?;
    world.set_state(0, &hover_state(nalgebra::Vector3::new(0.0, 0.0, -2.0)));
    let thrust = [Thrust::repeat(params.hover_thrust())];
    let steps = 20_000;
    let start = Instant::now();
    for _ in 0..steps {
        world.step(&thrust);
    }
    Ok(start.elapsed().as_secs_f64() / steps as f64)
}

fn main() -> rotorgym::Result<()> {
    let params = QuadParams::default();
    let baseline = step_cost(&params, &PhysicsConfig::default())?;
    println!("| substeps | solver iterations | worst position error (mm) | worst attitude error (deg) | worst manoeuvre | control-step cost (µs) | cost / default |");
    println!("|---|---|---|---|---|---|---|");
    for substeps in [1, 2, 4, 8] {
        for solver_iterations in [1, 2, 4] {
            let config = PhysicsConfig {
                substeps,
                solver_iterations,
                ..Default::default()
            };
            let (mut pos, mut att, mut worst) = (0.0f64, 0.0f64, "");
            for m in standard_maneuvers() {
                let (p, a) = compare(&params, &m, 1.5, &config, 50)?;
                if p > pos {
                    worst = m.name;
                }
                pos = pos.max(p);
                att = att.max(a);
            }
            let cost = step_cost(&params, &config)?;
            println!(
                "| {substeps} | {solver_iterations} | {:.2} | {:.3} | {worst} | {:.2} | {:.2} |",
                pos * 1e3,
                att.to_degrees(),
                cost * 1e6,
                cost / baseline
            );
        }
    }
    Ok(())
}

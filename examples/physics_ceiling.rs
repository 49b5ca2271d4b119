//! The physics ceiling of a batch: what stepping only the rapier worlds of N quadrotors
//! costs, on every rayon thread, with nothing of the environment around it (no reference,
//! observation, reward, termination or output rows).
//!
//! The worlds are split as `BatchEnv` splits them (worlds of at most 128 bodies, at least
//! one per thread), every body flies a hover thrust with the default physics (2 substeps ×
//! 2 solver iterations, the thesis plant), and the rotor forces are applied as in an env
//! step. No environment can step faster than this with a rapier plant, so it is the bound
//! that `benchmarks/throughput.py` sets the env's throughput against, in the same run.
//!
//! `cargo run --release --example physics_ceiling` (SIZES="1024 16384" narrows it,
//! MEASURE_SECONDS=2 is the wall time per N); one line per N:
//! `n=<N> <steps/s> body steps/s (<µs> µs per body step on one thread)`.
use std::time::Instant;

use rayon::prelude::*;
use rotorgym::env::batch::{world_sizes, MAX_BODIES_PER_WORLD};
use rotorgym::model::{state::hover_state, QuadParams, Thrust};
use rotorgym::physics::{PhysicsConfig, QuadWorld};

fn worlds_for(n: usize, params: &QuadParams) -> rotorgym::Result<Vec<QuadWorld>> {
    world_sizes(n, 0)
        .into_iter()
        .map(|bodies| {
            let mut world = QuadWorld::new(params, &PhysicsConfig::default(), bodies)?;
            for i in 0..bodies {
                let x = 0.5 * i as f64;
                world.set_state(i, &hover_state(nalgebra::Vector3::new(x, 0.0, -2.0)));
            }
            Ok(world)
        })
        .collect()
}

fn main() -> rotorgym::Result<()> {
    let sizes: Vec<usize> = std::env::var("SIZES")
        .map(|v| {
            v.split_whitespace()
                .filter_map(|s| s.parse().ok())
                .collect()
        })
        .unwrap_or_else(|_| vec![1, 64, 1024, 4096, 16384]);
    let seconds: f64 = std::env::var("MEASURE_SECONDS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(2.0);
    let params = QuadParams::default();
    let threads = rayon::current_num_threads();
    for n in sizes {
        let mut worlds = worlds_for(n, &params)?;
        let thrusts = vec![Thrust::repeat(params.hover_thrust()); MAX_BODIES_PER_WORLD];
        let step_all = |worlds: &mut Vec<QuadWorld>| {
            worlds
                .par_iter_mut()
                .for_each(|w| w.step(&thrusts[..w.len()]));
        };
        for _ in 0..10 {
            step_all(&mut worlds);
        }
        let start = Instant::now();
        let mut steps = 0;
        while steps < 20 || start.elapsed().as_secs_f64() < seconds {
            step_all(&mut worlds);
            steps += 1;
        }
        let seconds = start.elapsed().as_secs_f64();
        let body_steps = (n * steps) as f64;
        println!(
            "n={n} {:.0} body steps/s ({:.3} µs per body step on one thread)",
            body_steps / seconds,
            seconds * 1e6 * threads.min(worlds.len()) as f64 / body_steps
        );
    }
    Ok(())
}

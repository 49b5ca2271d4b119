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
//! `cargo run --release --example physics_ceiling` (SIZES="1024 16384" narrows it); one
//! line per N: `n=<N> <steps/s> body steps/s (<µs> µs per body step on one thread)`.
use std::time::Instant;

use rayon::prelude::*;
use rotorgym::model::{state::hover_state, QuadParams, Thrust};
use rotorgym::physics::{PhysicsConfig, QuadWorld};

/// The batch's largest world (`env::batch::MAX_BODIES_PER_WORLD`).
const BODIES_PER_WORLD: usize = 128;

fn worlds_for(n: usize, params: &QuadParams) -> rotorgym::Result<Vec<QuadWorld>> {
    let count = rayon::current_num_threads()
        .min(n.div_ceil(16))
        .max(n.div_ceil(BODIES_PER_WORLD))
        .max(1);
    (0..count)
        .map(|c| {
            let bodies = n / count + usize::from(c < n % count);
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
    let total: usize = std::env::var("TOTAL_STEPS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(4_000_000);
    let params = QuadParams::default();
    let threads = rayon::current_num_threads();
    for n in sizes {
        let mut worlds = worlds_for(n, &params)?;
        let thrusts = vec![Thrust::repeat(params.hover_thrust()); BODIES_PER_WORLD];
        let step_all = |worlds: &mut Vec<QuadWorld>| {
            worlds
                .par_iter_mut()
                .for_each(|w| w.step(&thrusts[..w.len()]));
        };
        for _ in 0..10 {
            step_all(&mut worlds);
        }
        let steps = (total / n).max(20);
        let start = Instant::now();
        for _ in 0..steps {
            step_all(&mut worlds);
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

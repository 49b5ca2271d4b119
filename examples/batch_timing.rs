//! Times BatchEnv::step for several batch sizes (profiling aid).
use std::time::Instant;

use rotorgym::env::{BatchBuffers, BatchEnv, EnvConfig, Task};

fn main() -> rotorgym::Result<()> {
    let task = std::env::args().nth(1).unwrap_or_else(|| "hover".into());
    // SIZES="64 1024" and TOTAL_STEPS=… narrow a run (e.g. under callgrind).
    let sizes: Vec<usize> = std::env::var("SIZES")
        .map(|v| {
            v.split_whitespace()
                .filter_map(|s| s.parse().ok())
                .collect()
        })
        .unwrap_or_else(|_| vec![64, 1024, 4096]);
    let total: usize = std::env::var("TOTAL_STEPS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(400_000);
    for n in sizes {
        let config = EnvConfig::new(Task::parse(&task)?);
        let per: usize = std::env::var("PER_WORLD")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(0);
        let chunks = if per == 0 { 0 } else { n.div_ceil(per) };
        let resident_before = resident_bytes();
        let mut env = BatchEnv::new(&config, n, chunks, 0)?;
        let mut buffers = BatchBuffers::new(n);
        let seeds: Vec<Option<u64>> = (0..n).map(|i| Some(i as u64)).collect();
        env.reset(&seeds, &vec![None; n], &mut buffers.out())?;
        let actions: Vec<f32> = (0..n * 4)
            .map(|k| -0.055 + 0.01 * ((k % 7) as f32 - 3.0) / 3.0)
            .collect();
        // Resident memory the batch and its output buffers hold after a reset (Linux).
        let per_env = resident_bytes()
            .zip(resident_before)
            .map(|(after, before)| after.saturating_sub(before) as f64 / n as f64);
        let steps = (total / n).max(20);
        let start = Instant::now();
        for _ in 0..steps {
            env.step(&actions, &mut buffers.out())?;
        }
        let dt = start.elapsed().as_secs_f64();
        println!(
            "n={n} chunks={} {:.0} env steps/s ({:.3} µs per env step){}",
            env.num_chunks(),
            (n * steps) as f64 / dt,
            dt * 1e6 / (n * steps) as f64,
            per_env.map_or(String::new(), |b| format!(
                ", {:.1} KB resident per env",
                b / 1e3
            ))
        );
    }
    Ok(())
}

/// Resident set size of this process, bytes (from /proc/self/statm; None elsewhere).
fn resident_bytes() -> Option<usize> {
    let statm = std::fs::read_to_string("/proc/self/statm").ok()?;
    let pages: usize = statm.split_whitespace().nth(1)?.parse().ok()?;
    Some(pages * 4096)
}

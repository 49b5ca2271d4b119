//! Fly an expert through a scenario from Rust and print its tracking error.
//!
//!     cargo run --release --example rollout -- nmpc helix
use rotorgym::control::ControllerOptions;
use rotorgym::env::{EnvConfig, Task};
use rotorgym::rollout::rollout_expert;

fn main() -> rotorgym::Result<()> {
    let mut args = std::env::args().skip(1);
    let controller = args.next().unwrap_or_else(|| "nmpc".into());
    let scenario = args.next().unwrap_or_else(|| "helix".into());
    let config = EnvConfig::new(Task::parse(&scenario)?);
    let run = rollout_expert(&config, &controller, &ControllerOptions::default(), 0)?;
    let [x, y, z] = run.rms();
    let mut times = run.solve_time.clone();
    times.sort_by(f64::total_cmp);
    println!(
        "{controller} on {scenario}: {} steps, RMS x {x:.4} y {y:.4} z {z:.4} m; median solve {:.3} ms; {}",
        run.t.len(),
        times[times.len() / 2] * 1e3,
        run.termination.unwrap_or("flew to the end")
    );
    Ok(())
}

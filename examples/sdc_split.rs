//! The NMPC's (and the blend's) tracking against the split of the SDC model's ω × v terms
//! between its velocity and rate columns (`model::sdc::sdc_matrices_split`): average RMS on
//! the four thesis scenarios (seed 0) and crashes and mean RMS on 50 held-out `random`
//! references (seeds 10000–10049, the distillation's evaluation set), rollouts in parallel.
//!
//!     cargo run --release --example sdc_split -- 1.0 0.75 0.5
use rayon::prelude::*;
use rotorgym::control::{Blended, Controller, ControllerOptions, SdcNmpc};
use rotorgym::env::{EnvConfig, Task};
use rotorgym::log::NullRecorder;
use rotorgym::rollout::rollout;

fn fly(name: &str, scenario: &str, share: f64, seed: u64) -> rotorgym::Result<(bool, f64)> {
    let config = EnvConfig::new(Task::parse(scenario)?);
    let cfg = ControllerOptions::default().resolve(name, scenario)?;
    let mut controller: Box<dyn Controller> = match name {
        "nmpc" => Box::new(SdcNmpc::new(&config.params, &cfg)?.with_velocity_share(share)),
        _ => Box::new(Blended::new(&config.params, &cfg)?.with_nmpc_velocity_share(share)),
    };
    let run = rollout(&config, controller.as_mut(), seed, &mut NullRecorder)?;
    let [x, y, z] = run.rms();
    Ok((run.terminated, (x + y + z) / 3.0))
}

fn main() -> rotorgym::Result<()> {
    let shares: Vec<f64> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let shares = if shares.is_empty() {
        vec![1.0, 0.75]
    } else {
        shares
    };
    for name in ["nmpc", "blended"] {
        for &share in &shares {
            let mut thesis = Vec::new();
            for scenario in ["smooth", "helix", "lines", "spiral"] {
                let (crashed, rms) = fly(name, scenario, share, 0)?;
                thesis.push(format!(
                    "{scenario} {:.2}{}",
                    rms * 100.0,
                    if crashed { " (crashed)" } else { "" }
                ));
            }
            let held: Vec<(bool, f64)> = (10_000..10_050u64)
                .into_par_iter()
                .map(|seed| fly(name, "random", share, seed))
                .collect::<rotorgym::Result<_>>()?;
            let flown: Vec<f64> = held.iter().filter(|r| !r.0).map(|r| r.1).collect();
            println!(
                "{name:8} share {share:.2}: thesis cm {}; held-out random: {} of 50 crashed, mean RMS {:.2} cm",
                thesis.join(", "),
                50 - flown.len(),
                100.0 * flown.iter().sum::<f64>() / flown.len().max(1) as f64
            );
        }
    }
    Ok(())
}

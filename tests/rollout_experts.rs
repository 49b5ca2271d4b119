//! Every expert flies every thesis scenario on the rapier physics to its end, within its
//! constraints, at or below the thesis's RMS figures.

use rotorgym::control::ControllerOptions;
use rotorgym::env::{EnvConfig, Task};
use rotorgym::model::idx;
use rotorgym::rollout::rollout_expert;
use rotorgym::scenario::ScenarioName;

/// Thesis Tables 4.2, 5.2, 6.2: average RMS (m) for smooth, helix, lines, spiral. The
/// linear MPC has no thesis row that we can trust on our scenarios; it is held to the
/// looser SDRE figures.
fn thesis_average(controller: &str) -> [f64; 4] {
    match controller {
        "sdre" | "mpc" => [1.7473, 2.4066, 0.5944, 1.3458],
        "nmpc" => [0.8285, 0.3831, 0.4273, 0.9883],
        "blended" => [0.6855, 0.3986, 0.4083, 1.2281],
        _ => unreachable!(),
    }
}

#[test]
fn experts_fly_every_scenario_within_constraints_and_beat_the_thesis() {
    let mut best = [f64::INFINITY; 4];
    for controller in ["mpc", "sdre", "nmpc", "blended"] {
        for (k, scenario) in ScenarioName::ALL_THESIS.iter().enumerate() {
            let config = EnvConfig::new(Task::Track(*scenario));
            let data =
                rollout_expert(&config, controller, &ControllerOptions::default(), 0).unwrap();
            let label = format!("{controller} on {}", scenario.as_str());
            assert!(
                !data.terminated,
                "{label} terminated: {:?}",
                data.termination
            );
            let expected = (EnvConfig::new(Task::Track(*scenario)).params.dt.recip()
                * if k < 2 { 10.0 } else { 20.0 })
            .round() as usize;
            assert_eq!(data.t.len(), expected, "{label}");
            for f in &data.thrust {
                assert!(
                    f.iter().all(|v| (0.0..=2.5).contains(v)),
                    "{label}: thrust {f}"
                );
            }
            let max_theta = data
                .state
                .iter()
                .map(|s| s[idx::THETA].abs())
                .fold(0.0, f64::max);
            assert!(
                max_theta < std::f64::consts::FRAC_PI_2,
                "{label}: |theta| {max_theta}"
            );
            let rms = data.rms();
            let avg = rms.iter().sum::<f64>() / 3.0;
            assert!(
                avg <= thesis_average(controller)[k],
                "{label}: average RMS {avg}"
            );
            best[k] = best[k].min(avg);
            println!("{label}: rms {rms:?} avg {avg:.4}");
        }
    }
    for (k, b) in best.iter().enumerate() {
        assert!(*b <= 0.05, "best average RMS on scenario {k} is {b}");
    }
}

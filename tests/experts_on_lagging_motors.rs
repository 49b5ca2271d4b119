//! The experts on the Crazyflie preset as shipped (rotor-speed lag τ_m = 0.15 s), through
//! the environment (rapier physics) in every action mode: they plan with the lag
//! (`control::actuator`) and must finish every thesis scenario without a crash, within
//! 1.25× the average RMS measured with `examples/expert_plants.rs` (README, experts on
//! the Crazyflie). Before the experts modelled their motors, every one crashed `helix` and
//! `lines` within 0.54–0.71 s in motor mode.

use rotorgym::control::ControllerOptions;
use rotorgym::env::{EnvConfig, Task};
use rotorgym::keywords::ParamValue;
use rotorgym::rollout::rollout_expert;

const SCENARIOS: [&str; 4] = ["smooth", "helix", "lines", "spiral"];

/// Measured average RMS (m) on smooth, helix, lines, spiral, cf2x as shipped.
fn measured(expert: &str, mode: &str) -> [f64; 4] {
    match (expert, mode) {
        ("mpc", "motor") => [0.0396, 0.0225, 0.0102, 0.0130],
        ("nmpc", "motor") => [0.0169, 0.0159, 0.0098, 0.0085],
        ("blended", "motor") => [0.0169, 0.0125, 0.0095, 0.0064],
        ("mpc", "ctbr") => [0.0405, 0.0238, 0.0113, 0.0130],
        ("nmpc", "ctbr") => [0.0177, 0.0163, 0.0097, 0.0085],
        ("blended", "ctbr") => [0.0169, 0.0137, 0.0102, 0.0064],
        _ => unreachable!("no measurement for {expert} in {mode}"),
    }
}

fn config(task: Task, extra: &[(&str, ParamValue)]) -> EnvConfig {
    let mut kw = vec![("airframe".to_string(), ParamValue::Text("cf2x".into()))];
    kw.extend(extra.iter().map(|(k, v)| (k.to_string(), v.clone())));
    EnvConfig::from_overrides(task, &kw).unwrap()
}

fn average_rms(config: &EnvConfig, expert: &str, seed: u64) -> (bool, f64) {
    let d = rollout_expert(config, expert, &ControllerOptions::default(), seed).unwrap();
    (d.terminated, d.rms().iter().sum::<f64>() / 3.0)
}

fn check_mode(mode: &str) {
    for expert in ["mpc", "nmpc", "blended"] {
        let expected = measured(expert, mode);
        for (k, scenario) in SCENARIOS.iter().enumerate() {
            let task = Task::parse(scenario).unwrap();
            let c = config(task, &[("action_mode", ParamValue::Text(mode.into()))]);
            let (crashed, avg) = average_rms(&c, expert, 0);
            assert!(!crashed, "{expert} {mode} crashed on {scenario}");
            assert!(
                avg <= 1.25 * expected[k],
                "{expert} {mode} {scenario}: {avg} m vs measured {}",
                expected[k]
            );
        }
    }
}

#[test]
fn experts_fly_the_crazyflie_with_its_motor_lag_in_motor_mode() {
    check_mode("motor");
}

#[test]
fn experts_fly_the_crazyflie_with_its_motor_lag_in_ctbr_mode() {
    check_mode("ctbr");
}

/// A transport delay of 3 steps (30 ms) on top of the lag: the experts predict through the
/// queued commands; the NMPC's helix and lines stay within 1.25× their measured RMS
/// (1.69 and 1.09 cm, against 1.59 and 0.98 cm without the delay).
#[test]
fn experts_compensate_an_action_delay() {
    for (scenario, expected) in [("helix", 0.0169), ("lines", 0.0109)] {
        let c = config(
            Task::parse(scenario).unwrap(),
            &[("action_delay", ParamValue::Number(3.0))],
        );
        let (crashed, avg) = average_rms(&c, "nmpc", 0);
        assert!(!crashed, "nmpc crashed on {scenario} with a delay");
        assert!(avg <= 1.25 * expected, "{scenario}: {avg} m");
    }
}

/// Hover-v0 on the cf2x as shipped: the MPC reaches and holds the set point from every one
/// of 20 random starts without a crash, within 1 cm at the end (measured: worst 0.27 cm in
/// motor mode, 0.71 cm in ctbr). (The NMPC crashes 2 and 1 of these starts, the SDRE and
/// the blend more: README.)
#[test]
fn the_mpc_hovers_the_crazyflie_from_random_starts() {
    for mode in ["motor", "ctbr"] {
        let c = config(
            Task::Hover,
            &[("action_mode", ParamValue::Text(mode.into()))],
        );
        for expert in ["mpc"] {
            for seed in 500..520 {
                let d = rollout_expert(&c, expert, &ControllerOptions::default(), seed).unwrap();
                assert!(!d.terminated, "{expert} {mode} seed {seed} crashed");
                let r = d.reference.last().unwrap();
                let s = d.final_state;
                let err =
                    ((s[0] - r[0]).powi(2) + (s[1] - r[1]).powi(2) + (s[2] - r[2]).powi(2)).sqrt();
                assert!(
                    err < 0.01,
                    "{expert} {mode} seed {seed}: final error {err} m"
                );
            }
        }
    }
}

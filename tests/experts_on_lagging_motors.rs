//! The experts on the Crazyflie preset as shipped (rotor-speed lag τ_m = 0.15 s), through
//! the environment (rapier physics) in every action mode: they plan with the lag
//! (`control::actuator`) and must finish every thesis scenario without a crash, within
//! 1.25× the average RMS measured with `examples/expert_plants.rs` (the Crazyflie table
//! of docs/experts-on-every-plant.md). Before the experts modelled their motors, every one crashed `helix` and
//! `lines` within 0.54–0.71 s in motor mode.

use rotorgym::control::ControllerOptions;
use rotorgym::env::Episode;
use rotorgym::env::{EnvConfig, Task};
use rotorgym::keywords::ParamValue;
use rotorgym::rollout::{make_expert, rollout_expert, rollout_policy, ExpertPolicy};

const SCENARIOS: [&str; 4] = ["smooth", "helix", "lines", "spiral"];

/// Measured average RMS (m) on smooth, helix, lines, spiral, cf2x as shipped
/// (`cargo run --release --example expert_plants -- all cf2x all smooth,helix,lines,spiral`).
fn measured(expert: &str, mode: &str) -> [f64; 4] {
    match (expert, mode) {
        ("mpc", "motor") => [0.03963, 0.02246, 0.01021, 0.01300],
        ("sdre", "motor") => [0.05242, 0.04068, 0.03761, 0.02654],
        ("nmpc", "motor") => [0.01693, 0.01585, 0.00981, 0.00852],
        ("blended", "motor") => [0.01686, 0.01253, 0.00953, 0.00637],
        ("mpc", "ctbr") => [0.04047, 0.02384, 0.01129, 0.01301],
        ("sdre", "ctbr") => [0.05304, 0.04111, 0.03635, 0.02655],
        ("nmpc", "ctbr") => [0.01766, 0.01629, 0.00972, 0.00854],
        ("blended", "ctbr") => [0.01688, 0.01373, 0.01025, 0.00638],
        ("mpc", "attitude") => [0.05443, 0.03523, 0.01514, 0.01301],
        ("sdre", "attitude") => [0.06196, 0.04678, 0.05489, 0.02643],
        ("nmpc", "attitude") => [0.03108, 0.02339, 0.01328, 0.00854],
        ("blended", "attitude") => [0.03031, 0.02096, 0.01263, 0.00638],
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

/// Every expert in `mode` on every scenario: no crash, within 1.25× the measured average
/// RMS, and within 2× the RMS the same expert reaches in the same mode on the Crazyflie
/// without motor lag (`motor_time_constant=0`, flown here). Without lag the rate loop takes
/// no damping (`rate_damping=0`): the preset's damping is there for its lag, and the
/// environment refuses a damping ≥ 1 without it. The one reference that crashes, the MPC
/// in attitude mode on `smooth` without lag, has no ratio to hold.
fn check_mode(mode: &str) {
    for expert in ["mpc", "sdre", "nmpc", "blended"] {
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
            let ideal = config(
                task,
                &[
                    ("action_mode", ParamValue::Text(mode.into())),
                    ("motor_time_constant", ParamValue::Number(0.0)),
                    ("rate_damping", ParamValue::List(vec![0.0; 3])),
                ],
            );
            let (ideal_crashed, ideal_avg) = average_rms(&ideal, expert, 0);
            if (expert, mode, *scenario) == ("mpc", "attitude", "smooth") {
                assert!(
                    ideal_crashed,
                    "the MPC without lag now flies attitude smooth: hold it"
                );
                continue;
            }
            assert!(
                !ideal_crashed,
                "{expert} {mode} without lag crashed on {scenario}"
            );
            assert!(
                avg <= 2.0 * ideal_avg,
                "{expert} {mode} {scenario}: {avg} m, without motor lag {ideal_avg} m"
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

#[test]
fn experts_fly_the_crazyflie_with_its_motor_lag_in_attitude_mode() {
    check_mode("attitude");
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

/// A privileged expert (`known_plant`) plans with the episode's true motor time constant
/// and delay: on an episode whose plant fixes τ_m = 0.05 s and a 2-step delay, its plan is
/// bit for bit that of an expert built for that plant, and differs from the nominal
/// expert's (τ_m = 0.15 s, no delay).
#[test]
fn a_privileged_expert_plans_with_the_true_motor_lag_and_delay() {
    let nominal = config(Task::parse("helix").unwrap(), &[]);
    let mut episode = Episode::new(nominal.clone(), 0).unwrap();
    let fixed = vec![
        ("motor_time_constant".to_string(), ParamValue::Number(0.05)),
        ("action_delay".to_string(), ParamValue::Number(2.0)),
    ];
    let mut x = episode.reset_with_plant(Some(0), None, &fixed).unwrap();
    x[3] = 0.05; // a small roll, so the plans differ in every rotor
    let options = ControllerOptions::default();
    let mut privileged = ExpertPolicy::new("nmpc", &nominal, &options, true).unwrap();
    let mut plain = ExpertPolicy::new("nmpc", &nominal, &options, false).unwrap();
    let (_, plan) = privileged.act(&episode, &x, 0.0).unwrap();
    let (_, nominal_plan) = plain.act(&episode, &x, 0.0).unwrap();
    let mut true_config = nominal.clone();
    true_config.physics.effects.motor_time_constant = 0.05;
    true_config.action_delay = 2;
    let mut reference = make_expert("nmpc", &true_config, &options).unwrap();
    let expected = reference.act(&x, 0.0, episode.reference());
    assert_eq!(plan, expected);
    assert_ne!(plan, nominal_plan);
}

/// An expert flown as a user's `action = expert(obs, info)` loop does (`rollout_policy`,
/// told the applied rotor thrusts) flies, in ctbr mode, exactly the episode that the
/// controller flown inside Rust does (`rollout_expert`): the same floats.
#[test]
fn an_expert_policy_flies_the_episode_of_its_controller() {
    let c = config(
        Task::parse("helix").unwrap(),
        &[("action_mode", ParamValue::Text("ctbr".into()))],
    );
    let options = ControllerOptions::default();
    let direct = rollout_expert(&c, "sdre", &options, 0).unwrap();
    let policy = rollout_policy(&c, "sdre", &options, false, 0).unwrap();
    assert_eq!(direct.state, policy.state);
    assert_eq!(direct.thrust, policy.thrust);
}

//! Every expert flies every thesis scenario on the rapier physics to its end, within its
//! constraints, within 1.25× its measured RMS, in every action mode: per-rotor
//! thrust (`motor`), and through the inner loops (`ctbr`, `attitude`), where the expert's
//! planned thrusts are turned into the mode's action by `plan_to_action`.

use rotorgym::control::ControllerOptions;
use rotorgym::env::{EnvConfig, ParamValue, Task};
use rotorgym::model::idx;
use rotorgym::rollout::{rollout_expert, RolloutData};
use rotorgym::scenario::ScenarioName;

const EXPERTS: [&str; 4] = ["mpc", "sdre", "nmpc", "blended"];

/// Measured motor-mode average RMS (m) for smooth, helix, lines, spiral (seed 0, thesis
/// airframe; the controllers in their heading frame with the yaw error bounded at 0.3 rad).
fn motor_measured(controller: &str) -> [f64; 4] {
    match controller {
        "mpc" => [0.0356, 0.0220, 0.0097, 0.0133],
        "sdre" => [0.0360, 0.0375, 0.0320, 0.0253],
        "nmpc" => [0.0129, 0.0122, 0.0079, 0.0070],
        "blended" => [0.0130, 0.0110, 0.0083, 0.0061],
        _ => unreachable!(),
    }
}

/// Every expert flies every scenario to its end within its constraints and stays within
/// 1.25× its measured average RMS of [`motor_measured`].
#[test]
fn experts_fly_every_scenario_within_constraints_and_1_25x_their_measured_rms() {
    let mut problems = Vec::new();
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
            let bound = 1.25 * motor_measured(controller)[k];
            if avg > bound {
                problems.push(format!("{label}: average RMS {avg:.4} m > {bound:.4} m"));
            }
            println!("{label}: rms {rms:?} avg {avg:.4}");
        }
    }
    assert!(problems.is_empty(), "{problems:#?}");
}

/// Flies `controller` on `scenario` (thesis airframe, seed 0) in `action_mode`; returns its
/// average RMS position error (m, mean of the three axes) and pushes onto `problems` what
/// breaks the constraints: an early termination, a short episode, an applied rotor thrust
/// outside [0, 2.5] N.
fn fly(
    controller: &str,
    scenario: ScenarioName,
    action_mode: &str,
    problems: &mut Vec<String>,
) -> f64 {
    let config = EnvConfig::from_overrides(
        Task::Track(scenario),
        &[("action_mode".into(), ParamValue::Text(action_mode.into()))],
    )
    .unwrap();
    let data: RolloutData =
        rollout_expert(&config, controller, &ControllerOptions::default(), 0).unwrap();
    let label = format!("{controller} on {} ({action_mode})", scenario.as_str());
    if data.terminated {
        problems.push(format!("{label} terminated: {:?}", data.termination));
    }
    let seconds = match scenario {
        ScenarioName::Smooth | ScenarioName::Helix => 10.0,
        _ => 20.0,
    };
    let expected = (seconds / config.params.dt).round() as usize;
    if data.t.len() != expected {
        problems.push(format!("{label}: {} steps of {expected}", data.t.len()));
    }
    if let Some(f) = data
        .thrust
        .iter()
        .find(|f| !f.iter().all(|v| (0.0..=2.5).contains(v)))
    {
        problems.push(format!("{label}: thrust {f}"));
    }
    let rms = data.rms();
    let avg = rms.iter().sum::<f64>() / 3.0;
    println!("{label}: rms {rms:?} avg {avg:.4}");
    avg
}

/// In `ctbr` every expert tracks every scenario within twice its own motor-mode average RMS,
/// both measured here.
#[test]
fn experts_in_ctbr_mode_track_within_1_25x_their_motor_mode_rms() {
    let (mut rows, mut problems) = (Vec::new(), Vec::new());
    for controller in EXPERTS {
        for scenario in ScenarioName::ALL_THESIS {
            let motor = fly(controller, scenario, "motor", &mut problems);
            let ctbr = fly(controller, scenario, "ctbr", &mut problems);
            rows.push((controller, scenario.as_str(), motor, ctbr));
        }
    }
    println!("| expert | scenario | motor (m) | ctbr (m) | ratio |");
    for (c, s, motor, ctbr) in &rows {
        println!(
            "| {c} | {s} | {motor:.4} | {ctbr:.4} | {:.2} |",
            ctbr / motor
        );
    }
    for (c, s, motor, ctbr) in &rows {
        // The goal is 2× the motor-mode figure; measured, the worst is 1.18× (SDRE on
        // lines) and the rest within 1.04×, so 1.25× catches a regression of the inversion.
        if *ctbr > 1.25 * motor {
            problems.push(format!(
                "{c} on {s}: ctbr average RMS {ctbr:.4} m > 1.25 × motor {motor:.4} m"
            ));
        }
    }
    assert!(problems.is_empty(), "{problems:#?}");
}

/// Measured attitude-mode average RMS (m) for smooth, helix, lines, spiral (seed 0, thesis
/// airframe and its inner-loop gains and limits; re-measured with the controllers in their
/// heading frame and remembering the applied rotor thrusts).
fn attitude_measured(controller: &str) -> [f64; 4] {
    match controller {
        "mpc" => [0.0366, 0.0224, 0.0105, 0.0131],
        "sdre" => [0.0363, 0.0376, 0.0334, 0.0253],
        "nmpc" => [0.0140, 0.0126, 0.0085, 0.0070],
        "blended" => [0.0145, 0.0112, 0.0087, 0.0061],
        _ => unreachable!(),
    }
}

/// In `attitude` every expert flies every scenario to its end, within 1.25× the measured
/// average RMS of [`attitude_measured`].
#[test]
fn experts_in_attitude_mode_complete_every_scenario() {
    let mut failures = Vec::new();
    for controller in EXPERTS {
        for (k, scenario) in ScenarioName::ALL_THESIS.iter().enumerate() {
            let avg = fly(controller, *scenario, "attitude", &mut failures);
            let bound = 1.25 * attitude_measured(controller)[k];
            if avg > bound {
                failures.push(format!(
                    "{controller} on {}: attitude average RMS {avg:.4} m > {bound:.4} m",
                    scenario.as_str()
                ));
            }
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

/// The `random` reference of seed 10, where the NMPC with the SDRE's split of the SDC model
/// (every ω × v term on the velocity columns) drove a growing pitch oscillation into the
/// ground at t ≈ 4 s from 5 mm of tracking error: with `nmpc::VELOCITY_SHARE` it flies to
/// the end, within 1.25× its measured average RMS (2.31 cm).
#[test]
fn nmpc_flies_the_random_reference_it_used_to_crash_on() {
    let config = EnvConfig::new(Task::parse("random").unwrap());
    let data = rollout_expert(&config, "nmpc", &ControllerOptions::default(), 10).unwrap();
    assert!(!data.terminated, "terminated: {:?}", data.termination);
    assert_eq!(data.t.len(), 1000);
    let [x, y, z] = data.rms();
    let avg = (x + y + z) / 3.0;
    assert!(avg <= 1.25 * 0.0231, "avg RMS {avg}");
}

/// The wide `random` envelope the distillation trains half its envs on (3.5 m/s and 6 m/s²
/// per horizontal axis, sinusoids up to 3 rad/s): the NMPC teacher flies seeds 0–7 to their
/// end, within 1.25× its measured mean average RMS over them (0.91 cm).
#[test]
fn nmpc_flies_wide_random_references() {
    let overrides = [
        ("random_max_speed".to_string(), ParamValue::Number(3.5)),
        ("random_max_accel".to_string(), ParamValue::Number(6.0)),
        ("random_max_frequency".to_string(), ParamValue::Number(3.0)),
    ];
    let config = EnvConfig::from_overrides(Task::parse("random").unwrap(), &overrides).unwrap();
    let mut total = 0.0;
    for seed in 0..8 {
        let data = rollout_expert(&config, "nmpc", &ControllerOptions::default(), seed).unwrap();
        assert!(!data.terminated, "seed {seed}: {:?}", data.termination);
        assert_eq!(data.t.len(), 1000, "seed {seed}");
        let [x, y, z] = data.rms();
        total += (x + y + z) / 3.0;
    }
    let mean = total / 8.0;
    assert!(mean <= 1.25 * 0.0091, "mean average RMS {mean}");
}

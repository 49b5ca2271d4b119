//! Every controller on every thesis scenario, closed loop on the analytic model.
//! Run in release mode: `cargo test --release --test control_closed_loop`.

use rand::SeedableRng;
use rotorgym::control::{make_controller, simulate, ControllerOptions};
use rotorgym::model::QuadParams;

fn scenario_index(scenario: &str) -> usize {
    ["smooth", "helix", "lines", "spiral"]
        .iter()
        .position(|x| *x == scenario)
        .unwrap()
}

/// Measured average RMS (m) on the analytic model (`cargo run --release --example
/// control_table`), held to 1.25×.
fn measured_avg_rms(controller: &str, scenario: &str) -> f64 {
    let s = scenario_index(scenario);
    match controller {
        "mpc" => [0.0355, 0.0216, 0.0098, 0.0129][s],
        "sdre" => [0.0358, 0.0369, 0.0335, 0.0248][s],
        "nmpc" => [0.0130, 0.0123, 0.0080, 0.0070][s],
        "blended" => [0.0131, 0.0107, 0.0084, 0.0061][s],
        _ => unreachable!(),
    }
}

#[test]
fn every_controller_flies_every_scenario() {
    let params = QuadParams::default();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
    let mut table = String::new();
    for scenario_name in ["smooth", "helix", "lines", "spiral"] {
        let scenario = rotorgym::scenario::from_name(scenario_name, &mut rng).unwrap();
        for name in ["mpc", "sdre", "nmpc", "blended"] {
            let mut c =
                make_controller(name, scenario_name, &params, &ControllerOptions::default())
                    .unwrap();
            let r = simulate(c.as_mut(), scenario.as_ref(), &params);
            let (med, p99) = r.solve_time_stats();
            table += &format!(
                "{name:8} {scenario_name:7} rms {:.4} {:.4} {:.4} avg {:.4}  median {:.3} ms p99 {:.3} ms\n",
                r.rms[0], r.rms[1], r.rms[2], r.avg_rms, med * 1e3, p99 * 1e3
            );
            assert!(
                r.completed,
                "{name} on {scenario_name} did not reach the end"
            );
            assert!(r.min_thrust >= 0.0 && r.max_thrust <= params.f_max);
            assert!(r.max_abs_theta < std::f64::consts::FRAC_PI_2);
            assert_eq!(r.fallback_count, 0, "{name} on {scenario_name} fell back");
            let bound = 1.25 * measured_avg_rms(name, scenario_name);
            assert!(
                r.avg_rms <= bound,
                "{name} on {scenario_name}: avg RMS {} above 1.25 × measured ({bound})",
                r.avg_rms
            );
        }
    }
    println!("{table}");
}

/// Every state gives every expert (with and without its observer) a finite action in
/// [0, f_max]: NaN or inf anywhere, |θ| at or beyond the guard and beyond ±π/2, angles many
/// turns out, positions and velocities far outside the flight volume. States outside the
/// controllers' domain (non-finite, |θ| ≥ the pitch guard) take the fallback and are
/// counted; in-domain states far away are solved (their actions saturate) or, if the
/// solver fails on them, fall back and are counted just the same.
#[test]
fn every_state_gives_a_finite_action_in_bounds() {
    use rotorgym::control::DEFAULT_PITCH_GUARD;
    use rotorgym::env::{EnvConfig, ParamValue, Task};
    use rotorgym::model::{idx, State};
    use rotorgym::rollout::make_expert;
    use rotorgym::scenario::ScenarioName;

    let hover = || {
        let mut x = State::zeros();
        x[idx::Z] = -1.0;
        x
    };
    let with = |i: usize, v: f64| {
        let mut x = hover();
        x[i] = v;
        x
    };
    // (state, outside the domain: must fall back)
    let mut cases: Vec<(String, State, bool)> = Vec::new();
    for i in 0..12 {
        for v in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            cases.push((format!("x[{i}] = {v}"), with(i, v), true));
        }
    }
    for th in [
        DEFAULT_PITCH_GUARD,
        -DEFAULT_PITCH_GUARD,
        std::f64::consts::FRAC_PI_2,
        -std::f64::consts::FRAC_PI_2,
        2.0,
        -3.0,
        std::f64::consts::PI,
        1e6,
    ] {
        cases.push((format!("theta = {th}"), with(idx::THETA, th), true));
    }
    for (name, i, v) in [
        ("x = 1e6 m", idx::X, 1e6),
        ("y = -1e12 m", idx::Y, -1e12),
        ("z = 1e300 m", idx::Z, 1e300),
        ("z = -1e300 m", idx::Z, -1e300),
        ("u = 1e6 m/s", idx::U, 1e6),
        ("r = -1e6 rad/s", idx::R, -1e6),
        ("phi = 1e6 rad", idx::PHI, 1e6),
        ("psi = -1e9 rad", idx::PSI, -1e9),
        (
            "theta just inside the guard",
            idx::THETA,
            DEFAULT_PITCH_GUARD - 1e-9,
        ),
    ] {
        cases.push((name.to_string(), with(i, v), false));
    }
    let mut everything = hover();
    everything.copy_from_slice(&[
        1e308, -1e308, 1e308, 1e308, 1.2, -1e308, 1e308, 1e308, -1e308, 1e308, 1e308, -1e308,
    ]);
    cases.push(("every component huge".into(), everything, false));

    let mut problems = Vec::new();
    for noise in [false, true] {
        let overrides = if noise {
            vec![("sensor_noise".to_string(), ParamValue::Number(1.0))]
        } else {
            Vec::new()
        };
        let config =
            EnvConfig::from_overrides(Task::Track(ScenarioName::Helix), &overrides).unwrap();
        let f_max = config.params.f_max;
        let scenario =
            rotorgym::scenario::from_name("helix", &mut rand_chacha::ChaCha8Rng::seed_from_u64(0))
                .unwrap();
        for name in ["mpc", "sdre", "nmpc", "blended"] {
            let mut c = make_expert(name, &config, &ControllerOptions::default()).unwrap();
            let mut t = 0.0;
            let mut previous = String::from("start");
            for (label, x, outside) in &cases {
                // A good state first, so that the observer has an estimate to carry.
                let before = c.diagnostics().fallback_count;
                let f = c.act(&hover(), t, scenario.as_ref());
                // (Behind the observer a far-off but finite measurement stays in the
                // estimate for a while, so there the next state may fall back too.)
                if !noise && c.diagnostics().fallback_count != before {
                    problems.push(format!(
                        "{name} (noise {noise}): hover after {previous} fell back ({:?})",
                        c.diagnostics().status
                    ));
                }
                previous = label.clone();
                assert!(f.iter().all(|v| v.is_finite()));
                t += 0.01;
                let before = c.diagnostics().fallback_count;
                let f = c.act(x, t, scenario.as_ref());
                t += 0.01;
                let d = c.diagnostics();
                let label = format!("{name} (noise {noise}) at {label}");
                if !f.iter().all(|v| v.is_finite() && (0.0..=f_max).contains(v)) {
                    problems.push(format!("{label}: thrust {f:?}"));
                }
                let fell_back = d.fallback_count == before + 1;
                if fell_back != d.last_was_fallback || d.fallback_count > before + 1 {
                    problems.push(format!("{label}: fallback not counted once"));
                }
                // Behind the observer a single bad measurement is filtered (the estimate
                // stays in the domain) unless it is not finite.
                let must = *outside && (!noise || x.iter().any(|v| !v.is_finite()));
                if must && !fell_back {
                    problems.push(format!("{label}: did not fall back"));
                }
            }
            // The expert still flies afterwards: the helix from a fresh start.
            c.reset();
            assert_eq!(c.diagnostics().fallback_count, 0);
            let r = simulate(c.as_mut(), scenario.as_ref(), &QuadParams::default());
            if !r.completed || r.avg_rms > 0.05 {
                problems.push(format!(
                    "{name} (noise {noise}): after bad states, helix avg RMS {} completed {}",
                    r.avg_rms, r.completed
                ));
            }
        }
    }
    assert!(problems.is_empty(), "{problems:#?}");
}

//! Every controller on every thesis scenario, closed loop on the analytic model.
//! Run in release mode: `cargo test --release --test control_closed_loop`.

use rand::SeedableRng;
use rotorgym::control::{make_controller, simulate, ControllerOptions};
use rotorgym::model::QuadParams;

/// Thesis average RMS figures (Tables 4.2, 5.2, 6.2); MPC is held to the NMPC figures.
fn thesis_avg_rms(controller: &str, scenario: &str) -> f64 {
    let s = scenario_index(scenario);
    match controller {
        "sdre" => [1.7473, 2.4066, 0.5944, 1.3458][s],
        "nmpc" | "mpc" => [0.8285, 0.3831, 0.4273, 0.9883][s],
        "blended" => [0.6855, 0.3986, 0.4083, 1.2281][s],
        _ => unreachable!(),
    }
}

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
        let mut best = f64::INFINITY;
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
            assert!(
                r.avg_rms <= thesis_avg_rms(name, scenario_name),
                "{name} on {scenario_name}: avg RMS {} above the thesis figure",
                r.avg_rms
            );
            let bound = 1.25 * measured_avg_rms(name, scenario_name);
            assert!(
                r.avg_rms <= bound,
                "{name} on {scenario_name}: avg RMS {} above 1.25 × measured ({bound})",
                r.avg_rms
            );
            best = best.min(r.avg_rms);
        }
        assert!(best <= 0.05, "best controller on {scenario_name}: {best} m");
    }
    println!("{table}");
}

/// The measurements behind the fallback guard (`rotorgym::control::DEFAULT_PITCH_GUARD`):
/// (a) how the SDC model and its Riccati gain behave as |θ| grows toward π/2, (b) which
/// guard lets each expert recover from a pitched start at rest on the rapier physics.
/// Run with `cargo test --release --test control_closed_loop -- --ignored --nocapture`.
#[test]
#[ignore = "measurement study; run with --ignored --nocapture"]
fn pitch_guard_study() {
    use nalgebra::DMatrix;
    use rand::Rng;
    use rotorgym::control::{dare_residual, lqr, zoh};
    use rotorgym::env::{thrust_to_action, Env, EnvConfig, Task};
    use rotorgym::model::{idx, sdc::sdc_matrices, State};
    use rotorgym::rollout::make_expert;
    use rotorgym::scenario::ScenarioName;
    let params = QuadParams::default();
    let q = DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(
        &rotorgym::control::defaults::TUNED_Q,
    ));
    let r = DMatrix::<f64>::identity(4, 4) * 0.1;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    println!("| |theta| (rad) | 1/cos | max |K| | median |K| / hover | worst rel. DARE residual | failed |");
    let hover_k = {
        let (a, b) = sdc_matrices(&params, &State::zeros());
        let (ad, bd) = zoh(
            &DMatrix::from_fn(12, 12, |i, j| a[(i, j)]),
            &DMatrix::from_fn(12, 4, |i, j| b[(i, j)]),
            params.dt,
        )
        .unwrap();
        lqr(&ad, &bd, &q, &r).unwrap().0.amax()
    };
    for theta in [
        0.0,
        0.5,
        0.8,
        1.0,
        1.1,
        1.2,
        1.3,
        1.4,
        1.45,
        1.5,
        1.55,
        std::f64::consts::FRAC_PI_2 - 1e-4,
    ] {
        let (mut kmax, mut worst_res, mut failed) = (0.0_f64, 0.0_f64, 0);
        let mut ks = Vec::new();
        for _ in 0..200 {
            let mut x = State::zeros();
            x[idx::THETA] = theta * if rng.random_bool(0.5) { 1.0 } else { -1.0 };
            x[idx::PHI] = rng.random_range(-0.5..0.5);
            for i in 0..3 {
                x[idx::U + i] = rng.random_range(-2.0..2.0);
                x[idx::P + i] = rng.random_range(-2.0..2.0);
            }
            let (a, b) = sdc_matrices(&params, &x);
            let a = DMatrix::from_fn(12, 12, |i, j| a[(i, j)]);
            let b = DMatrix::from_fn(12, 4, |i, j| b[(i, j)]);
            match zoh(&a, &b, params.dt)
                .and_then(|(ad, bd)| lqr(&ad, &bd, &q, &r).map(|(k, p)| (k, p, ad, bd)))
            {
                Ok((k, p, ad, bd)) => {
                    let res = dare_residual(&ad, &bd, &q, &r, &p).amax() / p.amax();
                    worst_res = worst_res.max(res);
                    kmax = kmax.max(k.amax());
                    ks.push(k.amax());
                }
                Err(_) => failed += 1,
            }
        }
        ks.sort_by(f64::total_cmp);
        let med = ks.get(ks.len() / 2).copied().unwrap_or(f64::NAN);
        println!(
            "| {theta:.4} | {:.1} | {kmax:.1} | {:.2} | {worst_res:.1e} | {failed} |",
            1.0 / theta.cos(),
            med / hover_k
        );
    }
    // (c) How well the frozen, ZOH-discretized SDC model predicts the nonlinear model over
    // 0.1 s (10 steps, hover thrust plus a random constant input), relative to |θ| = 0.
    println!("\n| |theta| (rad) | median 0.1 s prediction error / at 0 | worst |");
    let mut base = f64::NAN;
    for theta in [0.0, 0.5, 0.8, 1.0, 1.1, 1.2, 1.3, 1.4, 1.45, 1.5, 1.55] {
        let mut errs = Vec::new();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2);
        for _ in 0..200 {
            let mut x = State::zeros();
            x[idx::THETA] = theta * if rng.random_bool(0.5) { 1.0 } else { -1.0 };
            x[idx::PHI] = rng.random_range(-0.3..0.3);
            for i in 0..3 {
                x[idx::U + i] = rng.random_range(-1.0..1.0);
                x[idx::P + i] = rng.random_range(-1.0..1.0);
            }
            let du = rotorgym::model::Thrust::from_fn(|_, _| rng.random_range(-0.3..0.3));
            let (a, b) = sdc_matrices(&params, &x);
            let (ad, bd) = zoh(
                &DMatrix::from_fn(12, 12, |i, j| a[(i, j)]),
                &DMatrix::from_fn(12, 4, |i, j| b[(i, j)]),
                params.dt,
            )
            .unwrap();
            let mut lin = DMatrix::from_column_slice(12, 1, x.as_slice());
            let u = DMatrix::from_column_slice(4, 1, du.as_slice());
            let mut nl = x;
            let f = rotorgym::model::Thrust::repeat(params.hover_thrust()) + du;
            for _ in 0..10 {
                lin = &ad * &lin + &bd * &u;
                nl = rotorgym::model::rk4_integrate(&params, &nl, &f, params.dt, 4);
            }
            let e: f64 = (0..12)
                .map(|i| (lin[i] - nl[i]).powi(2))
                .sum::<f64>()
                .sqrt();
            errs.push(e);
        }
        errs.sort_by(f64::total_cmp);
        let med = errs[errs.len() / 2];
        if theta == 0.0 {
            base = med;
        }
        println!(
            "| {theta:.2} | {:.2} | {:.2} |",
            med / base,
            errs[errs.len() - 1] / base
        );
    }
    // (b) Recovery from rest at pitch θ0 (roll 0, yaw 0) at the helix start, 3 s.
    let config = EnvConfig::new(Task::Track(ScenarioName::Helix));
    let guards = [1.0, 1.2, 1.3, 1.4, 1.5, std::f64::consts::FRAC_PI_2 - 1e-6];
    let starts = [0.8, 1.0, 1.1, 1.2, 1.3, 1.4, 1.5, 1.55];
    println!("\nrecovered starts of {starts:?} (3 s, no termination, error < 0.2 m at the end); fallback steps");
    for name in ["mpc", "sdre", "nmpc", "blended"] {
        for g in guards {
            let options = ControllerOptions {
                pitch_guard: Some(g),
                ..Default::default()
            };
            let mut row = String::new();
            let mut ok = 0;
            for theta0 in starts {
                let mut env = Env::new(config.clone(), 0).unwrap();
                let mut start = env.reset(Some(0), None).state;
                start[idx::THETA] = theta0;
                let mut snap = env.reset(Some(0), Some(start));
                let mut c = make_expert(name, &config, &options).unwrap();
                c.reset();
                let mut terminated = false;
                for _ in 0..300 {
                    let f = c.act(&snap.measurement, snap.t, env.episode().reference());
                    let (next, report) = env.step(&thrust_to_action(&f, params.f_max)).unwrap();
                    snap = next;
                    if report.terminated {
                        terminated = true;
                        break;
                    }
                }
                let err = (snap.state.fixed_rows::<3>(idx::X) - snap.reference).norm();
                let good = !terminated && err < 0.2;
                ok += good as usize;
                row += &format!(
                    " {}{}",
                    if good {
                        "ok".to_string()
                    } else if terminated {
                        "T".to_string()
                    } else {
                        format!("E{err:.2}/")
                    },
                    c.diagnostics().fallback_count
                );
            }
            println!("{name:8} guard {g:.4}: {ok}/{} |{row}", starts.len());
        }
    }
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

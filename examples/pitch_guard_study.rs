//! The measurements behind the fallback guard (`rotorgym::control::DEFAULT_PITCH_GUARD`):
//! (a) how the SDC model's Riccati gain behaves as |θ| grows toward π/2, (c) how well the
//! frozen, ZOH-discretized SDC model predicts the nonlinear model there, and (b) which
//! guard lets each expert recover from a pitched start at rest on the rapier physics.
//!
//!     cargo run --release --example pitch_guard_study

use nalgebra::DMatrix;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rotorgym::control::{dare_residual, lqr, zoh, ControllerOptions};
use rotorgym::env::{thrust_to_action, Env, EnvConfig, Task};
use rotorgym::model::{idx, sdc::sdc_matrices, QuadParams, State, Thrust};
use rotorgym::rollout::make_expert;
use rotorgym::scenario::ScenarioName;

/// The SDC model at `x`, ZOH-discretized over one control period.
fn discrete_sdc(params: &QuadParams, x: &State) -> rotorgym::Result<(DMatrix<f64>, DMatrix<f64>)> {
    let (a, b) = sdc_matrices(params, x);
    zoh(
        &DMatrix::from_fn(12, 12, |i, j| a[(i, j)]),
        &DMatrix::from_fn(12, 4, |i, j| b[(i, j)]),
        params.dt,
    )
}

/// A random state at pitch ±`theta`: roll within ±`roll`, velocities and rates within ±`rate`.
fn pitched_state(rng: &mut ChaCha8Rng, theta: f64, roll: f64, rate: f64) -> State {
    let mut x = State::zeros();
    x[idx::THETA] = theta * if rng.random_bool(0.5) { 1.0 } else { -1.0 };
    x[idx::PHI] = rng.random_range(-roll..roll);
    for i in 0..3 {
        x[idx::U + i] = rng.random_range(-rate..rate);
        x[idx::P + i] = rng.random_range(-rate..rate);
    }
    x
}

/// (a) The SDRE gain and its Riccati residual on 200 random states per |θ|.
fn gain_table(params: &QuadParams) {
    let q = DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(
        &rotorgym::control::defaults::TUNED_Q,
    ));
    let r = DMatrix::<f64>::identity(4, 4) * 0.1;
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    println!("| |theta| (rad) | 1/cos | max |K| | median |K| / hover | worst rel. DARE residual | failed |");
    let (ad, bd) = discrete_sdc(params, &State::zeros()).unwrap();
    let hover_k = lqr(&ad, &bd, &q, &r).unwrap().0.amax();
    let thetas = [0.0, 0.5, 0.8, 1.0, 1.1, 1.2, 1.3, 1.4, 1.45, 1.5, 1.55];
    for theta in thetas
        .into_iter()
        .chain([std::f64::consts::FRAC_PI_2 - 1e-4])
    {
        let (mut kmax, mut worst_res, mut failed) = (0.0_f64, 0.0_f64, 0);
        let mut ks = Vec::new();
        for _ in 0..200 {
            let x = pitched_state(&mut rng, theta, 0.5, 2.0);
            match discrete_sdc(params, &x)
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
}

/// (c) The frozen SDC model's error over 0.1 s (10 steps, hover thrust plus a random
/// constant input) against the nonlinear model, relative to |θ| = 0.
fn prediction_table(params: &QuadParams) {
    println!("\n| |theta| (rad) | median 0.1 s prediction error / at 0 | worst |");
    let mut base = f64::NAN;
    for theta in [0.0, 0.5, 0.8, 1.0, 1.1, 1.2, 1.3, 1.4, 1.45, 1.5, 1.55] {
        let mut errs = Vec::new();
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        for _ in 0..200 {
            let x = pitched_state(&mut rng, theta, 0.3, 1.0);
            let du = Thrust::from_fn(|_, _| rng.random_range(-0.3..0.3));
            let (ad, bd) = discrete_sdc(params, &x).unwrap();
            let mut lin = DMatrix::from_column_slice(12, 1, x.as_slice());
            let u = DMatrix::from_column_slice(4, 1, du.as_slice());
            let mut nl = x;
            let f = Thrust::repeat(params.hover_thrust()) + du;
            for _ in 0..10 {
                lin = &ad * &lin + &bd * &u;
                nl = rotorgym::model::rk4_integrate(params, &nl, &f, params.dt, 4);
            }
            let e: f64 = (0..12).map(|i| (lin[i] - nl[i]).powi(2)).sum::<f64>();
            errs.push(e.sqrt());
        }
        errs.sort_by(f64::total_cmp);
        let med = errs[errs.len() / 2];
        if theta == 0.0 {
            base = med;
        }
        let worst = errs[errs.len() - 1] / base;
        println!("| {theta:.2} | {:.2} | {worst:.2} |", med / base);
    }
}

/// Flies `name` for 3 s from rest at pitch `theta0` at the helix start; returns the cell
/// of the table ("ok", "T" for a termination, "E<error>/" otherwise, then the fallback
/// count) and whether it recovered (no termination, error < 0.2 m at the end).
fn recover(
    config: &EnvConfig,
    name: &str,
    options: &ControllerOptions,
    theta0: f64,
) -> (String, bool) {
    let mut env = Env::new(config.clone(), 0).unwrap();
    let mut start = env.reset(Some(0), None).state;
    start[idx::THETA] = theta0;
    let mut snap = env.reset(Some(0), Some(start));
    let mut c = make_expert(name, config, options).unwrap();
    c.reset();
    let mut terminated = false;
    for _ in 0..300 {
        let f = c.act(&snap.measurement, snap.t, env.episode().reference());
        let (next, report) = env
            .step(&thrust_to_action(&f, config.params.f_max))
            .unwrap();
        snap = next;
        if report.terminated {
            terminated = true;
            break;
        }
    }
    let err = (snap.state.fixed_rows::<3>(idx::X) - snap.reference).norm();
    let good = !terminated && err < 0.2;
    let cell = match (good, terminated) {
        (true, _) => "ok".to_string(),
        (false, true) => "T".to_string(),
        (false, false) => format!("E{err:.2}/"),
    };
    (format!("{cell}{}", c.diagnostics().fallback_count), good)
}

/// (b) Recovery from rest at pitch θ0 (roll 0, yaw 0) at the helix start, per guard.
fn recovery_table() {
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
                let (cell, good) = recover(&config, name, &options, theta0);
                ok += good as usize;
                row += &format!(" {cell}");
            }
            println!("{name:8} guard {g:.4}: {ok}/{} |{row}", starts.len());
        }
    }
}

fn main() {
    let params = QuadParams::default();
    gain_table(&params);
    prediction_table(&params);
    recovery_table();
}

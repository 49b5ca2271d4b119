//! Tests of the inner loops, the allocation and the plan → action inverse against closed
//! forms and hand-computed wrenches.

use super::allocation::*;
use super::command::*;
use super::inner_loop::*;
use super::inverse::*;
use crate::airframe::airframe;
use crate::model::{idx, rk4_step, QuadParams, RotorLayout, State, Thrust};
use nalgebra::{UnitQuaternion, Vector3, Vector4};
use rand::{Rng, SeedableRng};

/// thesis and cf2x presets, each in both layouts.
fn plants() -> Vec<(QuadParams, InnerLoopGains, CommandLimits)> {
    let mut out = Vec::new();
    for name in ["thesis", "cf2x"] {
        let a = airframe(name).unwrap();
        for layout in [RotorLayout::Plus, RotorLayout::X] {
            let p = QuadParams {
                layout,
                ..a.params.clone()
            };
            out.push((p, a.gains, a.limits));
        }
    }
    out
}

/// (T, L, M, N) by hand from DESIGN §1/§8: r_i × (0, 0, −F_i) plus yaw torques k s_i F_i.
fn wrench_by_hand(p: &QuadParams, f: &Thrust) -> Vector4<f64> {
    let (d, c) = (p.arm, p.arm / 2f64.sqrt());
    let r: [[f64; 2]; 4] = match p.layout {
        RotorLayout::Plus => [[d, 0.0], [0.0, d], [-d, 0.0], [0.0, -d]],
        RotorLayout::X => [[c, c], [-c, c], [-c, -c], [c, -c]],
    };
    let mut m = Vector3::zeros();
    for i in 0..4 {
        m += Vector3::new(r[i][0], r[i][1], 0.0).cross(&Vector3::new(0.0, 0.0, -f[i]));
    }
    m.z += p.yaw_coeff * (f[0] - f[1] + f[2] - f[3]);
    Vector4::new(f.sum(), m.x, m.y, m.z)
}

fn moments(w: &Vector4<f64>) -> Vector3<f64> {
    Vector3::new(w[1], w[2], w[3])
}

#[test]
fn allocation_inverts_the_hand_computed_wrench() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    for (p, _, _) in plants() {
        for _ in 0..100 {
            let f = Thrust::from_fn(|_, _| rng.random_range(0.05..0.95) * p.f_max);
            let w = wrench_by_hand(&p, &f);
            let scale = w.abs().max();
            assert!((p.allocation() * f - w).abs().max() <= 1e-14 * scale);
            let back = allocate(&p, w[0], &moments(&w));
            assert!((back - f).abs().max() <= 1e-12 * p.f_max, "{back} vs {f}");
        }
    }
}

#[test]
fn saturation_stays_in_range_and_keeps_roll_pitch_before_collective_before_yaw() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2);
    for (p, _, _) in plants() {
        let (fm, a) = (p.f_max, p.allocation());
        for _ in 0..2000 {
            let t = rng.random_range(-2.0..6.0) * fm;
            let m = Vector3::from_fn(|i, _| {
                rng.random_range(-3.0..3.0) * fm * if i == 2 { p.yaw_coeff } else { p.arm }
            });
            let f = allocate(&p, t, &m);
            assert!(
                f.iter().all(|x| x.is_finite() && (0.0..=fm).contains(x)),
                "{f}"
            );
        }
        let hover = Thrust::repeat(p.hover_thrust());
        assert_eq!(allocate(&p, f64::NAN, &Vector3::zeros()), hover);
        assert_eq!(
            allocate(&p, 1.0, &Vector3::new(0.0, f64::INFINITY, 0.0)),
            hover
        );
        // Infeasible yaw at hover: T, L, M exact, yaw reduced to the largest that fits.
        let (t, l, mm) = (4.0 * p.hover_thrust(), 0.2 * fm * p.arm, -0.1 * fm * p.arm);
        let n = 3.0 * fm * p.yaw_coeff;
        let f = allocate(&p, t, &Vector3::new(l, mm, n));
        let w = a * f;
        let tol = 1e-12 * fm;
        assert!((w[0] - t).abs() < tol && (w[1] - l).abs() < tol && (w[2] - mm).abs() < tol);
        assert!(w[3] > 0.0 && w[3] < n, "yaw {} of {n}", w[3]);
        assert!(
            f.iter().any(|x| *x < tol || *x > fm - tol),
            "yaw not maximal: {f}"
        );
        // Full throttle with roll: roll kept, collective lowered just enough.
        let f = allocate(&p, 4.0 * fm, &Vector3::new(l, 0.0, 0.0));
        let w = a * f;
        assert!((w[1] - l).abs() < tol && w[2].abs() < tol && w[0] < 4.0 * fm);
        assert!(f.iter().filter(|x| **x > fm - tol).count() >= 1);
        // Roll/pitch beyond reach: scaled down together, collective nearest to request.
        let big = Vector3::new(5.0 * fm * p.arm, -2.5 * fm * p.arm, 0.0);
        let w = a * allocate(&p, 4.0 * p.hover_thrust(), &big);
        assert!((w[1] / w[2] - big.x / big.y).abs() < 1e-9 && w[1] > 0.0);
        assert!(
            (w[0] - 2.0 * fm).abs() < 1e-9 * fm,
            "tilt limit is at mid collective"
        );
    }
}

/// The analytic model from hover under the inner loops run every `h` s, each result held
/// over one RK4 step (zero-order hold); the states after each step.
fn fly(p: &QuadParams, g: &InnerLoopGains, h: f64, cmd: &RotorCommand, n: usize) -> Vec<State> {
    let (fc, mut x, mut mem) = (
        FlightController::new(p, g, h),
        State::zeros(),
        LoopMemory::default(),
    );
    (0..n)
        .map(|_| {
            let q = UnitQuaternion::from_euler_angles(x[3], x[4], x[5]);
            let w = crate::model::state::body_rates(&x);
            x = rk4_step(p, &x, &fc.thrust(cmd, &q, &w, &mut mem), h);
            x
        })
        .collect()
}

#[test]
fn rate_step_matches_the_sampled_and_continuous_first_order_loop() {
    let c = 0.2;
    for (p, g, _) in plants() {
        let substep = p.dt / if p.mass > 0.1 { 2.0 } else { 4.0 }; // preset substeps
        for (kd, h, n) in [
            (0.0, substep, 200),
            (0.0, 1e-5, 20_000),
            (0.5, 1e-4, 10_000),
        ] {
            let (g, kp) = (
                InnerLoopGains {
                    rate_damping: [kd; 3],
                    ..g
                },
                g.rate[0],
            );
            let cmd = RotorCommand::Rates {
                collective: p.mass * p.gravity,
                rates: Vector3::new(c, 0.0, 0.0),
            };
            // Sampled loop: p_{k+1} = p_k + h K_p (c − p_k) − K_d (p_k − p_{k−1}), exact
            // under ZOH; continuous: (1 + K_d) ṗ = K_p (c − p), τ = (1 + K_d)/K_p.
            let (tau, mut prev, mut cur) = ((1.0 + kd) / kp, 0.0, 0.0);
            let (mut sampled, mut cont) = (0.0f64, 0.0f64);
            for (k, x) in fly(&p, &g, h, &cmd, n).iter().enumerate() {
                (prev, cur) = (cur, cur + h * kp * (c - cur) - kd * (cur - prev));
                let (pk, t) = (x[idx::P], (k + 1) as f64 * h);
                sampled = sampled.max((pk - cur).abs());
                cont = cont.max((pk - c * (1.0 - (-t / tau).exp())).abs() / c);
                assert!(x[idx::Q].abs() < 1e-12 && x[idx::R].abs() < 1e-12);
            }
            // Without damping the ZOH error is max_k |(1 − hK_p)^k − e^{−hK_p k}| ≈ hK_p/(2e).
            let bound = if kd == 0.0 { 0.25 * h * kp } else { 2e-3 };
            assert!(
                sampled < 1e-12 && cont < bound,
                "K_d {kd}, h {h}: {sampled:e} {cont:e}"
            );
        }
    }
}

#[test]
fn attitude_step_matches_the_linear_cascade() {
    let (step, h) = (0.05, 1e-4);
    for (p, g, _) in plants() {
        let g = InnerLoopGains {
            rate_damping: [0.0; 3],
            ..g
        };
        let cmd = RotorCommand::Attitude {
            collective: p.mass * p.gravity,
            roll: step,
            pitch: 0.0,
            yaw_rate: 0.0,
        };
        // φ'' + K_p φ' + K_p K_att φ = K_p K_att φ_c from rest: φ = φ_c (1 − y).
        let (kp, ka) = (g.rate[0], g.attitude);
        let (sigma, disc) = (kp / 2.0, kp * kp / 4.0 - kp * ka);
        let y = |t: f64| {
            if disc < 0.0 {
                let wd = (-disc).sqrt();
                (-sigma * t).exp() * ((wd * t).cos() + sigma / wd * (wd * t).sin())
            } else {
                let (r1, r2) = (-sigma + disc.sqrt(), -sigma - disc.sqrt());
                (r2 * (r1 * t).exp() - r1 * (r2 * t).exp()) / (r2 - r1)
            }
        };
        let states = fly(&p, &g, h, &cmd, 10_000);
        let err = states
            .iter()
            .enumerate()
            .map(|(k, x)| (x[idx::PHI] - step * (1.0 - y((k + 1) as f64 * h))).abs() / step);
        let err = err.fold(0.0, f64::max);
        assert!(err < 1e-3, "{} cascade error {err:e}", p.layout.as_str());
        let last = states.last().unwrap();
        assert!(last[idx::THETA].abs() < 1e-12 && last[idx::PSI].abs() < 1e-12);
    }
}

#[test]
fn attitude_loop_is_finite_and_continuous_through_vertical_pitch() {
    let g = airframe("thesis").unwrap().gains;
    for (roll_c, yaw) in [(0.0, 0.0), (0.3, 1.0), (-0.2, -2.5)] {
        let n = 2000;
        let mut last: Option<Vector3<f64>> = None;
        for k in 0..=n {
            let theta = 1.3 + 0.6 * k as f64 / n as f64; // through π/2
            let q = UnitQuaternion::from_euler_angles(0.1, theta, yaw);
            let out = attitude_to_rates(&g, roll_c, -0.2, 0.5, &q);
            assert!(out.iter().all(|v| v.is_finite()));
            if let Some(prev) = last {
                let jump = (out - prev).norm();
                assert!(
                    jump < 4.0 * g.attitude * 0.6 / n as f64,
                    "jump {jump} at {theta}"
                );
            }
            last = Some(out);
        }
    }
    // Zero error when the command is the current roll/pitch, whatever the yaw.
    let q = UnitQuaternion::from_euler_angles(0.3, -0.4, 2.0);
    assert!(attitude_to_rates(&g, 0.3, -0.4, 0.0, &q).norm() < 1e-14);
}

/// The analytic model flown from `x` for `n` substeps of `h` s, each substep's thrust
/// held over one RK4 step: under the inner loops from fresh memory for `cmd`, or the
/// planned thrust held (`None`, the motor mode). Returns the period-average wrench
/// (T, L, M, N) and the rates at the end of the period.
fn period(
    p: &QuadParams,
    fc: &FlightController,
    cmd: Option<&RotorCommand>,
    plan: &Thrust,
    x: &State,
    (n, h): (usize, f64),
) -> (Vector4<f64>, Vector3<f64>) {
    let (mut x, mut mem, mut sum) = (*x, LoopMemory::default(), Vector4::zeros());
    for _ in 0..n {
        let q = UnitQuaternion::from_euler_angles(x[3], x[4], x[5]);
        let w = crate::model::state::body_rates(&x);
        let f = cmd.map_or(*plan, |c| fc.thrust(c, &q, &w, &mut mem));
        sum += p.allocation() * f / n as f64;
        x = rk4_step(p, &x, &f, h);
    }
    (sum, crate::model::state::body_rates(&x))
}

#[test]
fn plan_to_action_reproduces_the_plan_through_the_inner_loops() {
    for (p, g, limits) in plants() {
        // The plan-to-action model leaves out K_d (no motor lag here).
        let g = InnerLoopGains {
            rate_damping: [0.0; 3],
            ..g
        };
        let h = 0.005;
        let fc = FlightController::new(&p, &g, h);
        let n = (p.dt / h).round() as usize;
        let mut x = State::zeros();
        x.fixed_rows_mut::<6>(3)
            .copy_from_slice(&[0.15, -0.1, 0.7, 0.4, -0.2, 0.3]);
        x.fixed_rows_mut::<3>(idx::P)
            .copy_from_slice(&[0.3, -0.2, 0.1]);
        let hover = p.hover_thrust();
        let plan = Thrust::new(1.02 * hover, 0.97 * hover, 1.01 * hover, 0.995 * hover);
        let want = p.allocation() * plan;
        let (_, w_motor) = period(&p, &fc, None, &plan, &x, (n, h));
        let w0 = crate::model::state::body_rates(&x);
        // Period-average wrench within 0.3 % (ctbr) and 2 % (attitude) of the plan's, and
        // the rates at the period's end within 0.1 % and 1 % of their change under the
        // held plan (measured 0.17 % / 0.9 % and 0.05 % / 0.5 %); through the f32 action
        // the same.
        for (mode, wrench_tol, rate_tol) in [
            (ActionMode::Ctbr, 3e-3, 1e-3),
            (ActionMode::Attitude, 2e-2, 1e-2),
        ] {
            let a = plan_to_action_f64(mode, &limits, &fc, &plan, &x, None).unwrap();
            assert!(a.iter().all(|v| v.abs() < 0.999), "{mode:?} clips: {a:?}");
            let a32 = plan_to_action(mode, &limits, &fc, &plan, &x, None);
            for cmd in [
                command_of(mode, &limits, &a, p.f_max),
                action_to_command(mode, &limits, &a32, p.f_max),
            ] {
                let (mean, w_end) = period(&p, &fc, Some(&cmd), &plan, &x, (n, h));
                let rel = (mean - want).component_div(&want).abs().max();
                let rate_err = (w_end - w_motor).norm() / (w_motor - w0).norm();
                let label = format!("{mode:?} {}", p.layout.as_str());
                assert!((mean[0] - want[0]).abs() < 1e-6 * want[0], "{label}: T");
                assert!(rel < wrench_tol, "{label}: wrench rel {rel:e}");
                assert!(rate_err < rate_tol, "{label}: end rates {rate_err:e}");
            }
        }
        // The first-substep inverse ω + α / K_p, for comparison, under-delivers the
        // moments by about h K_p / 2 (measured 2.5–7.6 %).
        let inertia = Vector3::from(p.inertia);
        let moments = Vector3::new(want[1], want[2], want[3]);
        let alpha = (moments - w0.cross(&inertia.component_mul(&w0))).component_div(&inertia);
        let naive = RotorCommand::Rates {
            collective: want[0],
            rates: w0 + alpha.component_div(&Vector3::from(g.rate)),
        };
        let (mean, w_end) = period(&p, &fc, Some(&naive), &plan, &x, (n, h));
        let rel = (mean - want).component_div(&want).abs().max();
        let rate_err = (w_end - w_motor).norm() / (w_motor - w0).norm();
        assert!(rel > 0.02 && rate_err > 0.04, "{rel:e} {rate_err:e}");
        let mut bad = x;
        bad[idx::Q] = f64::NAN;
        for mode in [ActionMode::Motor, ActionMode::Ctbr, ActionMode::Attitude] {
            let a = plan_to_action(mode, &limits, &fc, &plan, &bad, None);
            assert_eq!(a, hover_action(mode, &p));
            let cmd = action_to_command(mode, &limits, &a, p.f_max);
            let f = fc.thrust(
                &cmd,
                &UnitQuaternion::identity(),
                &Vector3::zeros(),
                &mut LoopMemory::default(),
            );
            assert!(
                (f - Thrust::repeat(hover)).abs().max() < 1e-6 * hover,
                "{mode:?} hover {f}"
            );
        }
    }
    // Motor actions map bit for bit as the motor-only environment did.
    let (p, lim) = (QuadParams::default(), airframe("thesis").unwrap().limits);
    let a = [-1.5f32, -0.3, 0.123_456_7, 2.0];
    let want = Thrust::from_fn(|i, _| (f64::from(a[i].clamp(-1.0, 1.0)) + 1.0) * 0.5 * p.f_max);
    let got = action_to_command(ActionMode::Motor, &lim, &a, p.f_max);
    assert_eq!(got, RotorCommand::Thrust(want));
}

/// The Crazyflie firmware's yaw set point as the experts follow it from the actions they
/// send equals the firmware's own: it starts from the yaw at the first update and then
/// sums the yaw-rate commands, whatever the states between the measurements.
#[test]
fn the_followed_firmware_yaw_setpoint_is_the_firmwares() {
    use super::crazyflie::{CrazyflieGains, CrazyflieMemory};
    use super::firmware::FirmwareTracker;
    let a = airframe("cf2x").unwrap();
    let (p, mode) = (&a.params, ActionMode::Ctbr);
    let h = p.dt / 5.0;
    let fc =
        FlightController::with_loop(InnerLoop::Crazyflie, p, &a.gains, &CrazyflieGains::CF2, h)
            .unwrap();
    let cf = fc.crazyflie().unwrap();
    let mut tracker = FirmwareTracker::new(&fc, mode, 0);
    let mut firmware = CrazyflieMemory::default();
    let mut state = State::zeros();
    state[idx::PSI] = 3.1; // near the ±180° wrap
    for k in 0..40 {
        tracker.catch_up(&fc, mode, &a.limits, &state);
        let action = [0.0, 0.1, -0.1, (0.37 * k as f32).sin()];
        tracker.sent(&state, &action);
        let command = action_to_command(mode, &a.limits, &action, p.f_max);
        let q =
            UnitQuaternion::from_euler_angles(state[idx::PHI], state[idx::THETA], state[idx::PSI]);
        let w = Vector3::new(state[idx::P], state[idx::Q], state[idx::R]);
        for _ in 0..5 {
            cf.update(
                &command,
                &q,
                &w,
                &mut firmware,
                &LoopVariation::nominal(500.0),
                h,
            );
        }
        state[idx::PSI] += 0.02 * (0.37 * k as f64).sin();
        state[idx::R] = 2.0 * (0.37 * k as f64).sin();
    }
    tracker.catch_up(&fc, mode, &a.limits, &state);
    let (followed, own) = (tracker.memory().yaw_setpoint(), firmware.yaw_setpoint());
    assert!(
        (followed.unwrap() - own.unwrap()).abs() < 1e-9,
        "{followed:?} vs {own:?}"
    );
}

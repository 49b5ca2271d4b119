//! `inner_loop="crazyflie"`: the firmware's rate and attitude PIDs in the physics, held to
//! the closed-form response of their linearization about hover, with and without the rate
//! PID's derivative term (`rate_damping_scale`) and with the yaw-rate command given to the
//! yaw-rate PID (`yaw_rate_loop`). The randomized inner-loop parameters are
//! held within their ranges, per seed, by `src/env/randomize.rs`'s tests.

use nalgebra::Vector3;
use rotorgym::env::{Env, EnvConfig, ParamValue, Task};
use rotorgym::flight::crazyflie::PidGains;
use rotorgym::flight::CrazyflieGains;
use rotorgym::model::state::{hover_state, idx};

fn text(v: &str) -> ParamValue {
    ParamValue::Text(v.into())
}

fn num(v: f64) -> ParamValue {
    ParamValue::Number(v)
}

fn env(pairs: &[(&str, ParamValue)]) -> Env {
    let mut overrides: Vec<(String, ParamValue)> = vec![
        ("airframe".into(), text("cf2x")),
        ("inner_loop".into(), text("crazyflie")),
    ];
    overrides.extend(pairs.iter().map(|(k, v)| (k.to_string(), v.clone())));
    let config = EnvConfig::from_overrides(Task::Hover, &overrides).unwrap();
    Env::new(config, 0).unwrap()
}

/// Linearized roll axis at hover under the firmware's PIDs, updated every `t` seconds:
/// the rate PID `rate` on the roll-rate set point, which is `p_cmd` (rad/s) or, with
/// `attitude = Some((gains, φ_cmd))`, the attitude PID's output on the roll command φ_cmd
/// (rad). The moment per unit of roll command is `thrust_max / 65535 · √2 · arm` (each rotor
/// gets ± half the command, at a lever arm / √2); the rotor thrusts follow through a
/// first-order lag `tau` (s); the body is rigid with roll inertia `ixx` and φ̇ = p. Between
/// updates the moment command is held and L̇ = (L_c − L)/τ, ṗ = L / I, φ̇ = p are solved
/// exactly. Returns (p rad/s, φ rad) at each update, from rest.
struct LinearRoll {
    rate: PidGains,
    attitude: Option<(PidGains, f64)>,
    moment_per_unit: f64,
    ixx: f64,
    tau: f64,
    t: f64,
}

impl LinearRoll {
    fn response(&self, p_cmd: f64, updates: usize) -> Vec<(f64, f64)> {
        let (mut p, mut phi, mut l) = (0.0f64, 0.0f64, 0.0f64);
        let (mut rate_i, mut rate_prev, mut att_i, mut att_prev) = (0.0, 0.0, 0.0, 0.0);
        let (t, tau) = (self.t, self.tau);
        let a = (-t / tau).exp();
        let c = tau * (1.0 - a);
        let mut out = Vec::with_capacity(updates);
        for _ in 0..updates {
            out.push((p, phi));
            let setpoint = match &self.attitude {
                Some((g, phi_cmd)) => {
                    let (e, m) = ((phi_cmd - phi).to_degrees(), phi.to_degrees());
                    pid(g, e, m, &mut att_prev, &mut att_i, t)
                }
                None => p_cmd.to_degrees(),
            };
            let (e, m) = (setpoint - p.to_degrees(), p.to_degrees());
            let u = pid(&self.rate, e, m, &mut rate_prev, &mut rate_i, t);
            let lc = u * self.moment_per_unit;
            phi += p * t + (tau * l * (t - c) + lc * (t * t / 2.0 - tau * (t - c))) / self.ixx;
            p += (c * l + (t - c) * lc) / self.ixx;
            l = a * l + (1.0 - a) * lc;
        }
        out
    }
}

/// `pidUpdate` of the firmware on an error and a measurement in degrees (or deg/s).
fn pid(g: &PidGains, e: f64, m: f64, previous: &mut f64, integral: &mut f64, t: f64) -> f64 {
    *integral = (*integral + e * t).clamp(-g.integration_limit, g.integration_limit);
    let u = g.kp * e + g.ki * *integral - g.kd * (m - *previous) / t;
    *previous = m;
    u
}

/// A cf2x at hover at 1 m under the firmware loop in `mode` with motor lag `tau` (s), and
/// its linearized roll axis.
fn at_hover(mode: &str, tau: f64, attitude: Option<f64>) -> (Env, f32, LinearRoll) {
    let mut e = env(&[
        ("action_mode", text(mode)),
        ("motor_time_constant", num(tau)),
    ]);
    let config = e.episode().config().clone();
    // 5 substeps of 2 ms: one firmware update per substep, as at 500 Hz on the drone.
    assert_eq!(config.physics.substeps, 5);
    let p = &config.params;
    e.reset(Some(0), Some(hover_state(Vector3::new(0.0, 0.0, -1.0))));
    let hover = (2.0 * p.hover_thrust() / p.f_max - 1.0) as f32;
    let fw = CrazyflieGains::CF2;
    let linear = LinearRoll {
        rate: fw.rate[0],
        attitude: attitude.map(|phi| (fw.attitude[0], phi)),
        moment_per_unit: fw.thrust_max / 65535.0 * std::f64::consts::SQRT_2 * p.arm,
        ixx: p.inertia[0],
        tau,
        t: 0.002,
    };
    (e, hover, linear)
}

#[test]
fn roll_rate_step_follows_the_linearized_firmware_loop() {
    let (mut e, hover, linear) = at_hover("ctbr", 0.05, None);
    let p_cmd = 0.05 * e.episode().config().action.limits.rates[0];
    let steps = 30;
    let reference = linear.response(p_cmd, 5 * steps + 1);
    let (mut worst, mut peak) = (0.0f64, 0.0f64);
    for k in 1..=steps {
        let (snap, _) = e.step(&[hover, 0.05, 0.0, 0.0]).unwrap();
        peak = peak.max(snap.state[idx::P]);
        worst = worst.max((snap.state[idx::P] - reference[5 * k].0).abs());
    }
    let linear_peak = reference.iter().map(|r| r.0).fold(0.0, f64::max);
    // The loop moves the body: the step overshoots as the linear loop does.
    assert!(
        peak > p_cmd && linear_peak > p_cmd,
        "{peak} {linear_peak} {p_cmd}"
    );
    // Measured 1.25e-4 rad/s on a 0.5 rad/s step (the √F motor lag and the int16
    // truncations are the nonlinear parts): held to 1.25× that.
    assert!(worst < 1.25 * 1.25e-4, "worst {worst} rad/s");
}

#[test]
fn an_undamped_rate_pid_follows_the_linearized_loop_without_its_derivative_term() {
    // rate_damping_scale = 0 removes pid_rate.roll_kd; the rate loop is then a PI loop.
    let (mut e, hover, mut linear) = at_hover("ctbr", 0.05, None);
    let fixed = vec![("rate_damping_scale".to_string(), num(0.0))];
    e.reset_with_plant(
        Some(0),
        Some(hover_state(Vector3::new(0.0, 0.0, -1.0))),
        &fixed,
    )
    .unwrap();
    linear.rate.kd = 0.0;
    let damped = LinearRoll {
        rate: CrazyflieGains::CF2.rate[0],
        ..linear
    };
    let p_cmd = 0.05 * e.episode().config().action.limits.rates[0];
    let steps = 30;
    let reference = linear.response(p_cmd, 5 * steps + 1);
    let with_kd = damped.response(p_cmd, 5 * steps + 1);
    let (mut worst, mut apart) = (0.0f64, 0.0f64);
    for k in 1..=steps {
        let (snap, _) = e.step(&[hover, 0.05, 0.0, 0.0]).unwrap();
        worst = worst.max((snap.state[idx::P] - reference[5 * k].0).abs());
        apart = apart.max((with_kd[5 * k].0 - reference[5 * k].0).abs());
    }
    // The derivative term matters on this step: the two linear loops differ by far more
    // than the env differs from the undamped one.
    assert!(apart > 100.0 * worst, "apart {apart} worst {worst}");
    // Measured 1.76e-4 rad/s on a 0.5 rad/s step (the linear loops differ by 0.163 rad/s):
    // held to 1.25× that.
    assert!(worst < 1.25 * 1.76e-4, "worst {worst} rad/s");
}

#[test]
fn a_yaw_rate_loop_follows_the_linearized_yaw_rate_pid() {
    // yaw_rate_loop = 1 gives the yaw-rate command to the yaw-rate PID, as a rate loop; the
    // firmware's own mode (0) integrates it into a yaw set point for its yaw-angle PID.
    let (mut e, hover, roll) = at_hover("ctbr", 0.05, None);
    let p = e.episode().config().params.clone();
    let fw = CrazyflieGains::CF2;
    let linear = LinearRoll {
        rate: fw.rate[2],
        attitude: None,
        // Each rotor's command moves by the whole yaw command, its thrust by that / 65535 ×
        // THRUST_MAX, and each newton of thrust gives yaw_coeff N·m of yaw moment.
        moment_per_unit: 4.0 * fw.thrust_max / 65535.0 * p.yaw_coeff,
        ixx: p.inertia[2],
        ..roll
    };
    let r_cmd = 0.05 * e.episode().config().action.limits.rates[2];
    let steps = 30;
    let reference = linear.response(r_cmd, 5 * steps + 1);
    let mut worst = [0.0f64; 2];
    for (mode, worst) in [1.0, 0.0].into_iter().zip(worst.iter_mut()) {
        let fixed = vec![("yaw_rate_loop".to_string(), num(mode))];
        let start = hover_state(Vector3::new(0.0, 0.0, -1.0));
        e.reset_with_plant(Some(0), Some(start), &fixed).unwrap();
        for k in 1..=steps {
            let (snap, _) = e.step(&[hover, 0.0, 0.0, 0.05]).unwrap();
            *worst = worst.max((snap.state[idx::R] - reference[5 * k].0).abs());
        }
    }
    let [rate_loop, angle_hold] = worst;
    // The firmware's own mode answers the same command otherwise.
    assert!(angle_hold > 20.0 * rate_loop, "{angle_hold} vs {rate_loop}");
    // Measured 1.67e-4 rad/s on a 0.15 rad/s step (the angle hold: 0.161 rad/s): held to
    // 1.25× that.
    assert!(rate_loop < 1.25 * 1.67e-4, "worst {rate_loop} rad/s");
}

#[test]
fn attitude_step_follows_the_linearized_cascade_and_yaw_holds() {
    let (mut e, hover, _) = at_hover("attitude", 0.03, None);
    let roll_cmd = 0.2 * e.episode().config().action.limits.tilt;
    let (_, _, linear) = at_hover("attitude", 0.03, Some(roll_cmd));
    let steps = 150;
    let reference = linear.response(0.0, 5 * steps + 1);
    let (mut worst, mut yaw) = (0.0f64, 0.0f64);
    for k in 1..=steps {
        let (snap, _) = e.step(&[hover, 0.2, 0.0, 0.0]).unwrap();
        worst = worst.max((snap.state[idx::PHI] - reference[5 * k].1).abs());
        yaw = yaw.max(snap.state[idx::PSI].abs());
    }
    let last = reference[5 * steps].1;
    // The attitude PI (kp 6, ki 3) on the rate PID brings the roll to the command (with the
    // PI's overshoot, 4.7 % after 1.5 s).
    assert!(
        (last - roll_cmd).abs() < 0.06 * roll_cmd,
        "{last} vs {roll_cmd}"
    );
    // Measured 3.1e-4 rad on a 0.1 rad step: held to 1.25× that.
    assert!(worst < 1.25 * 3.1e-4, "worst {worst} rad");
    // The yaw-angle loop holds the heading it started with.
    assert!(yaw < 1e-6, "{yaw}");
}

#[test]
fn the_experts_see_the_firmware_rate_pid_as_the_linear_roll_model_does() {
    let (e, _, linear) = at_hover("ctbr", 0.05, None);
    let p = &e.episode().config().params;
    let fw = rotorgym::flight::CrazyflieLoop::new(p, &CrazyflieGains::CF2).unwrap();
    let g = fw.equivalent_gains(p);
    // The linear model's moment per unit, as a gain on the roll-rate error in rad/s.
    let per_rad = linear.moment_per_unit / p.inertia[0] * 180.0 / std::f64::consts::PI;
    assert!(
        (g.rate[0] / (linear.rate.kp * per_rad) - 1.0).abs() < 1e-12,
        "{g:?}"
    );
    assert!((g.rate_damping[0] / (linear.rate.kd * per_rad) - 1.0).abs() < 1e-12);
    assert!((g.rate[0] - 105.2).abs() < 0.1, "{g:?}");
}

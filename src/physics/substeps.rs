//! Default physics substeps from the plant's own time scales.
//!
//! rapier's integrator is first order: its error against the analytic model grows with the
//! substep h times the rates the body reaches. Those rates follow the plant, not its name:
//!
//! * **open loop** (`motor` mode): thrust differences of a fraction of hover rotate the body
//!   on the *rotational response time* t_rot = 1/√α with α = max(d, k) · (m g / 4) / I, the
//!   angular acceleration (rad/s²) that one rotor's hover thrust gives about the body axis
//!   it acts on most (arm d over min(I_x, I_y) for roll and pitch, yaw coefficient k over
//!   I_z for yaw). A 27 g Crazyflie turns on half the thesis airframe's time scale, so at
//!   the same h its error doubles. The rule holds h ≤ t_rot / [`STEPS_PER_ROTATIONAL_TIME`],
//!   and never longer than [`MAX_SUBSTEP`];
//! * **inner loops** (`ctbr`, `attitude`): the rate loop, sampled at the substep rate,
//!   closes a faster mode through the motors. Its characteristic equation
//!   τ_m s² + (1 + K_d) s + K_p = 0 (feedback-linearized rate loop with gains K_p, K_d and
//!   the motor time constant τ_m) has a frequency ω_loop (1/s): √(K_p/τ_m) when its roots are
//!   complex, the slower real root otherwise (K_p/(1 + K_d) without lag). The rule holds
//!   h ω_loop ≤ [`INNER_LOOP_STEP`] on top of the open-loop rule.
//!
//! * **the firmware loop** (`inner_loop="crazyflie"`): the Crazyflie controller runs at its
//!   own rate (500 Hz), at most once per substep, so each of its periods is a whole number
//!   m of substeps. Its roll and pitch rate PIDs through the motors are the loop above with
//!   the firmware's equivalent gains (K_p ≈ 100 /s, K_d ≈ 1) and a damping ratio
//!   ζ = (1 + K_d) / (2 √(τ_m K_p)) that falls with the motor time constant: 0.26 on the
//!   cf2x (τ_m = 0.15 s), 0.45 on the cf21bl (0.057 s). The lightly damped loop amplifies the
//!   integrator's error, which at a fixed substep grows about as 1/ζ² (as τ_m); the rule
//!   takes m = ⌈(ζ₀/ζ)²⌉ with ζ₀ = [`FIRMWARE_DAMPING`] (and at least the `motor` rule).
//!
//! The constants are calibrated so that the thesis airframe keeps 2 substeps in `motor` mode
//! and 4 in `ctbr`/`attitude` (its results stay bit for bit), and measured to hold 1 cm and
//! 0.5° after 1.5 s against the fine-step RK4 model on the random open-loop manoeuvres
//! ([`super::maneuvers::random_maneuver`]) and the closed-loop manoeuvres, for every preset
//! and for hand-built plants (README, physics accuracy).

use crate::flight::InnerLoopGains;
use crate::model::QuadParams;

use super::world::MAX_SUBSTEPS;

/// Substeps per rotational response time t_rot in `motor` mode: h ≤ t_rot / 28.
///
/// The thesis airframe (t_rot = 0.145 s) gets h ≤ 5.2 ms, 2 substeps at 100 Hz; the
/// Crazyflie-sized ones (t_rot = 0.073 s) get h ≤ 2.6 ms, 4 substeps.
pub const STEPS_PER_ROTATIONAL_TIME: f64 = 28.0;

/// Longest substep in any mode, s. The motion a manoeuvre imposes (initial rates, commanded
/// rates) does not slow down with a sluggish airframe, so a plant with a longer t_rot than the
/// thesis airframe's still takes the step measured on it (2 substeps at 100 Hz).
pub const MAX_SUBSTEP: f64 = 5.5e-3;

/// Largest product h ω_loop of the substep (s) and the rate loop's frequency (1/s) in the
/// `ctbr` and `attitude` modes.
///
/// The thesis rate loop (K_p = 20 /s, no lag) gets h ≤ 2.75 ms, 4 substeps at 100 Hz.
pub const INNER_LOOP_STEP: f64 = 0.055;

/// Damping ratio of the firmware's roll and pitch rate loops through the motors down to
/// which one substep per firmware update holds the accuracy contract; a loop damped less
/// takes ⌈(ζ₀/ζ)²⌉ substeps per update ([`firmware_loop_substeps`]).
///
/// Measured on the random closed-loop manoeuvres: the cf21bl (ζ = 0.45) keeps 1 (5 substeps
/// at 100 Hz), the cf2x_l250 (ζ = 0.27) takes 2 (10) and the cf2x (ζ = 0.26) 3 (15).
pub const FIRMWARE_DAMPING: f64 = 0.375;

/// Rotational response time t_rot = 1/√α of `params`, s, with α (rad/s²) the largest
/// angular acceleration one rotor's hover thrust m g / 4 gives: arm d over min(I_x, I_y)
/// about roll and pitch, yaw coefficient k over I_z about yaw.
pub fn rotational_time(params: &QuadParams) -> f64 {
    let f = params.hover_thrust();
    let [ix, iy, iz] = params.inertia;
    let tilt = params.arm * f / ix.min(iy);
    let yaw = params.yaw_coeff * f / iz;
    1.0 / tilt.max(yaw).sqrt()
}

/// Frequency of the rate loop of axis gains `k_p` (1/s) and `k_d` (dimensionless) through
/// motors of time constant `tau` (s; 0 = none), 1/s: the root magnitude of
/// τ s² + (1 + K_d) s + K_p = 0 when the roots are complex, the slower real root otherwise.
fn rate_loop_frequency(k_p: f64, k_d: f64, tau: f64) -> f64 {
    let b = 1.0 + k_d;
    let disc = b * b - 4.0 * tau * k_p;
    if disc < 0.0 {
        (k_p / tau).sqrt()
    } else {
        // The slower root (b − √disc)/(2τ), in a form without cancellation (and τ = 0).
        2.0 * k_p / (b + disc.sqrt())
    }
}

/// Damping ratio ζ = (1 + K_d) / (2 √(τ K_p)) of the rate loop τ s² + (1 + K_d) s + K_p = 0
/// with gains `k_p` (1/s), `k_d` (dimensionless) and motor time constant `tau` (s); infinite
/// without lag or gain (a first-order loop).
pub fn rate_loop_damping(k_p: f64, k_d: f64, tau: f64) -> f64 {
    let stiffness = tau * k_p;
    if stiffness > 0.0 {
        (1.0 + k_d) / (2.0 * stiffness.sqrt())
    } else {
        f64::INFINITY
    }
}

fn steps_for(dt: f64, substep: f64) -> usize {
    let n = (dt / substep).ceil();
    if n.is_finite() {
        (n as usize).clamp(1, MAX_SUBSTEPS)
    } else {
        MAX_SUBSTEPS
    }
}

/// Default rapier steps per control period in `motor` mode: the fewest with
/// h ≤ t_rot / [`STEPS_PER_ROTATIONAL_TIME`] ([`rotational_time`]) and h ≤ [`MAX_SUBSTEP`],
/// in 1..=[`MAX_SUBSTEPS`].
pub fn motor_substeps(params: &QuadParams) -> usize {
    let h = (rotational_time(params) / STEPS_PER_ROTATIONAL_TIME).min(MAX_SUBSTEP);
    steps_for(params.dt, h)
}

/// Default rapier steps per control period in the `ctbr` and `attitude` modes: at least
/// [`motor_substeps`], and the fewest with h ω_loop ≤ [`INNER_LOOP_STEP`] for the fastest
/// axis of the rate loop with `gains` through motors of time constant
/// `motor_time_constant` (s; 0 = none), in 1..=[`MAX_SUBSTEPS`].
pub fn inner_loop_substeps(
    params: &QuadParams,
    gains: &InnerLoopGains,
    motor_time_constant: f64,
) -> usize {
    let omega = (0..3)
        .map(|i| rate_loop_frequency(gains.rate[i], gains.rate_damping[i], motor_time_constant))
        .fold(0.0, f64::max);
    motor_substeps(params).max(steps_for(params.dt, INNER_LOOP_STEP / omega))
}

/// Default rapier steps per control period under the Crazyflie firmware's loop, whose
/// updates run at `loop_rate` (Hz), at most once per substep: k = ⌈`loop_rate` · dt⌉
/// substeps per firmware period (one update each) times m = ⌈([`FIRMWARE_DAMPING`]/ζ)²⌉,
/// with ζ the smaller damping ratio ([`rate_loop_damping`]) of the roll and pitch rate
/// loops of the firmware's `equivalent` gains
/// ([`crate::flight::CrazyflieLoop::equivalent_gains`]) through motors of time constant
/// `motor_time_constant` (s; the slower of the rise and fall ones), and m at least what
/// [`motor_substeps`] asks for; in 1..=[`MAX_SUBSTEPS`].
///
/// The yaw loop (its P gain alone, lightly damped too) is left out: it neither tilts the
/// thrust nor, measured, sets the error.
pub fn firmware_loop_substeps(
    params: &QuadParams,
    equivalent: &InnerLoopGains,
    loop_rate: f64,
    motor_time_constant: f64,
) -> usize {
    let per_period = (loop_rate * params.dt - 1e-9).ceil();
    let per_period = if per_period.is_finite() && per_period >= 1.0 {
        (per_period as usize).min(MAX_SUBSTEPS)
    } else {
        1
    };
    let zeta = (0..2)
        .map(|i| {
            rate_loop_damping(
                equivalent.rate[i],
                equivalent.rate_damping[i],
                motor_time_constant,
            )
        })
        .fold(f64::INFINITY, f64::min);
    let per_update = ((FIRMWARE_DAMPING / zeta).powi(2) - 1e-9).ceil();
    let per_update = if per_update.is_finite() {
        (per_update.max(1.0) as usize).min(MAX_SUBSTEPS)
    } else {
        MAX_SUBSTEPS
    };
    let m = per_update.max(motor_substeps(params).div_ceil(per_period));
    (per_period * m).clamp(1, MAX_SUBSTEPS)
}

#[cfg(test)]
mod tests {
    use super::*;

    // The presets' figures (2 and 4 substeps for the thesis airframe, 4 and 4 for the cf2x)
    // are tested with the presets, in `crate::airframe`.

    #[test]
    fn rotational_time_and_loop_frequency_follow_the_plant() {
        let thesis = QuadParams::default();
        // √(I / (d m g / 4)): 0.145 s for the thesis airframe.
        assert!((rotational_time(&thesis) - 0.1454).abs() < 1e-3);
        assert_eq!(motor_substeps(&thesis), 2);
        let x = QuadParams {
            layout: crate::model::RotorLayout::X,
            ..thesis.clone()
        };
        assert_eq!(motor_substeps(&x), 2);
        // No lag: the loop's pole K_p/(1 + K_d); complex roots: √(K_p/τ).
        assert!((rate_loop_frequency(20.0, 0.0, 0.0) - 20.0).abs() < 1e-12);
        assert!((rate_loop_frequency(30.0, 2.0, 0.15) - 200f64.sqrt()).abs() < 1e-12);
        // A fast motor keeps the slower real root, close to K_p/(1 + K_d).
        assert!((rate_loop_frequency(20.0, 0.0, 1e-4) - 20.0).abs() < 0.1);
        // Degenerate values stay within 1..=MAX_SUBSTEPS.
        let tiny = QuadParams {
            inertia: [1e-12, 1e-12, 1.5e-12],
            ..thesis.clone()
        };
        assert_eq!(motor_substeps(&tiny), MAX_SUBSTEPS);
        // A sluggish airframe keeps the thesis airframe's step.
        let heavy = QuadParams {
            inertia: [0.05, 0.05, 0.1],
            ..thesis.clone()
        };
        assert!(rotational_time(&heavy) / STEPS_PER_ROTATIONAL_TIME > 0.01);
        assert_eq!(motor_substeps(&heavy), 2);
    }

    #[test]
    fn the_firmware_rule_takes_whole_substeps_per_update_as_the_damping_asks() {
        // ζ = (1 + K_d)/(2√(τ K_p)); no lag or no gain: a first-order loop.
        assert!((rate_loop_damping(100.0, 1.0, 0.01) - 1.0).abs() < 1e-12);
        assert_eq!(rate_loop_damping(100.0, 1.0, 0.0), f64::INFINITY);
        let p = QuadParams {
            layout: crate::model::RotorLayout::X,
            ..QuadParams::default()
        };
        let gains = InnerLoopGains {
            rate: [100.0, 100.0, 50.0],
            rate_damping: [1.0, 1.0, 0.0],
            attitude: 6.0,
        };
        // 500 Hz at 100 Hz: 5 substeps per control period, one per update, while ζ ≥ ζ₀.
        assert_eq!(firmware_loop_substeps(&p, &gains, 500.0, 0.0), 5);
        let tau_at = |zeta: f64| (2.0 / (2.0 * zeta)).powi(2) / 100.0;
        assert_eq!(
            firmware_loop_substeps(&p, &gains, 500.0, tau_at(FIRMWARE_DAMPING)),
            5
        );
        // ζ₀/√2 < ζ < ζ₀: two substeps per update; ζ₀/2: four.
        assert_eq!(
            firmware_loop_substeps(&p, &gains, 500.0, tau_at(0.9 * FIRMWARE_DAMPING)),
            10
        );
        assert_eq!(
            firmware_loop_substeps(&p, &gains, 500.0, tau_at(0.5 * FIRMWARE_DAMPING)),
            20
        );
        // The yaw loop does not count; a loop slower than the control rate takes whole ones.
        let soft_yaw = InnerLoopGains {
            rate: [100.0, 100.0, 1e4],
            ..gains
        };
        assert_eq!(firmware_loop_substeps(&p, &soft_yaw, 500.0, 0.01), 5);
        assert_eq!(
            firmware_loop_substeps(&p, &gains, 50.0, 0.0),
            motor_substeps(&p)
        );
        // Degenerate values stay within 1..=MAX_SUBSTEPS.
        assert_eq!(firmware_loop_substeps(&p, &gains, 500.0, 1e9), MAX_SUBSTEPS);
        assert_eq!(firmware_loop_substeps(&p, &gains, 1e9, 0.0), MAX_SUBSTEPS);
    }
}

//! The inverse the experts use: the action of an action mode that makes the inner loops
//! reproduce a planned set of rotor thrusts. Frames and units as in [`super::inner_loop`].

use nalgebra::{Matrix2, UnitQuaternion, Vector2, Vector3, Vector4};

use crate::model::{idx, State, Thrust};

use super::command::{ActionMode, CommandLimits};
use super::inner_loop::{attitude_to_rates, hover_action, FlightController};

/// The normalized action in `mode` that makes the inner loop reproduce the planned rotor
/// thrusts `plan` (N) from `state` (public 12-vector) on the nominal plant of `fc`.
///
/// Motor: a_i = 2 F_i / f_max − 1. Ctbr and attitude: a_0 = ΣF / (2 f_max) − 1, and the
/// planned moments M = (L, M, N rows of A) · plan ask for the angular acceleration
/// α = I⁻¹ (M − ω × I ω) at the current rates ω.
///
/// The command is held for the whole control period while the rate loop runs at each of its
/// n = dt / h updates (h = [`FlightController::loop_step`]: the substep for rotorgym's
/// loops, the firmware's loop period for the firmware's) and the body's rates move, so the
/// moment the loop asks for shrinks through the period (by (1 − h K_p) per update in ctbr;
/// faster in attitude mode, where the attitude error closes as well). A command that gives
/// the plan's α only at the first update (ω_cmd = ω + α / K_p) therefore under-delivers the
/// plan by about h K_p / 2 (5 % on the thesis airframe). Instead the command is chosen so
/// that the *period-average* angular acceleration equals the plan's α — which, with the
/// motor mode's held moment, also makes the rates at the end of the period equal the
/// plan's. The prediction is the per-axis linear model of the loops over the n updates,
/// with symplectic-Euler rotation (as the physics integrates): α_k = K_p (c_k − ω_k),
/// ω_{k+1} = ω_k + h α_k, d_{k+1} = d_k + h ω_{k+1}, with c_k = c_0 in ctbr and, for roll
/// and pitch in attitude mode, c_k = c_0 − K_att d_k (the attitude error closes by the
/// rotation d_k since the period's start). It is affine in the first rate command c_0,
/// which is solved for exactly. The model leaves out the rate loop's damping term K_d (0 on
/// the thesis, which has no motor lag), motor lag and the change of ω × I ω within the
/// period; when its slope is not positive (h K_p ≥ 1) the first-update inverse ω + α / K_p
/// is used. The step from the first-update inverse to the period-average command raises the
/// first update's moments; only the largest share λ ∈ [0, 1] of it that keeps that update's
/// rotor thrusts (plan + the extra moments through A⁻¹) in [0, f_max] is taken, so a plan
/// with a rotor at a bound (the experts saturate on sharp manoeuvres) keeps its collective
/// instead of meeting the allocation's saturation priority.
///
/// Ctbr: a_{1..3} = c_0 / limits.rates. Attitude: the attitude loop is inverted for the
/// roll/pitch rate command c_0 starting from the small-angle guess
/// (φ_c, θ_c) = (φ, θ) + (c_0p, c_0q) / K_att and refined by Newton steps on
/// [`attitude_to_rates`] (exact where it converges); a_{1,2} = (φ_c, θ_c) / tilt,
/// a_3 = c_0r / rates[2] (yaw rate as in ctbr). Every component is clipped to [−1, 1];
/// non-finite inputs give [`hover_action`].
///
/// **Lagging motors.** With `rotor` = Some(F), the rotor thrusts now (N) of motors that lag
/// their commands, `plan` is the plan's *motor command*, and the action is the one whose
/// rate loop outputs that command over the period. The rotors' thrust, not the command,
/// moves the body: the angular acceleration is ω̇₀ = I⁻¹ (M(F) − ω × I ω) from the present
/// thrusts, and a lag of τ_m ≫ Ts keeps it nearly constant over the period, so the rates at
/// the loop's k-th update are ω + k h ω̇₀. The loop's moment demand
/// I (K_p (c − ω_k) − K_d ω̇₀) + ω × I ω averaged over the n updates equals the plan's
/// moments M(plan) for the rate command
/// c = ω + ω̇₀ h (n − 1)/2 + (α + K_d ⊙ ω̇₀) / K_p, α = I⁻¹ (M(plan) − ω × I ω). The
/// attitude mode inverts its attitude loop for that c as below.
pub fn plan_to_action(
    mode: ActionMode,
    limits: &CommandLimits,
    fc: &FlightController,
    plan: &Thrust,
    state: &State,
    rotor: Option<&Thrust>,
) -> [f32; 4] {
    match plan_to_action_f64(mode, limits, fc, plan, state, rotor) {
        Some(a) => a.map(|v| v as f32),
        None => hover_action(mode, fc.params()),
    }
}

pub(super) fn plan_to_action_f64(
    mode: ActionMode,
    limits: &CommandLimits,
    fc: &FlightController,
    plan: &Thrust,
    state: &State,
    rotor: Option<&Thrust>,
) -> Option<[f64; 4]> {
    if !(plan.iter().chain(state.iter()).all(|v| v.is_finite())) {
        return None;
    }
    let rotor = rotor.filter(|f| f.iter().all(|v| v.is_finite()));
    let p = fc.params();
    let clip = |v: f64| v.clamp(-1.0, 1.0);
    if mode == ActionMode::Motor {
        return Some(std::array::from_fn(|i| clip(2.0 * plan[i] / p.f_max - 1.0)));
    }
    let cascade = mode == ActionMode::Attitude;
    let (a0, cmd) = collective_and_rates(fc, plan, state, rotor, cascade);
    if mode == ActionMode::Ctbr {
        let r = &limits.rates;
        return Some([
            a0,
            clip(cmd[0] / r[0]),
            clip(cmd[1] / r[1]),
            clip(cmd[2] / r[2]),
        ]);
    }
    Some(attitude_action(fc, limits, state, &cmd, a0))
}

/// The collective action a_0 ∈ [−1, 1] and the rate command c (rad/s, FRD) of
/// [`plan_to_action`] for `plan` (N) from `state`, with `rotor` the rotor thrusts now (N)
/// of lagging motors; `cascade` for the attitude mode's first-substep command (roll and
/// pitch closing their attitude error through the period), otherwise the command held
/// over the period.
pub(super) fn collective_and_rates(
    fc: &FlightController,
    plan: &Thrust,
    state: &State,
    rotor: Option<&Thrust>,
    cascade: bool,
) -> (f64, Vector3<f64>) {
    let p = fc.params();
    let wrench = p.allocation() * plan;
    let a0 = (wrench[0] / (2.0 * p.f_max) - 1.0).clamp(-1.0, 1.0);
    let w = crate::model::state::body_rates(state);
    let inertia = Vector3::from(p.inertia);
    let alpha = angular_acceleration(&wrench, &w, &inertia);
    // The loops' updates in the period: the substeps for rotorgym's loops, the firmware's
    // updates (one every few substeps) for the firmware's.
    let substeps = (p.dt / fc.loop_step()).round().max(1.0) as usize;
    let cmd = match rotor {
        Some(f) => lagged_rate_command(fc, f, &alpha, &w, &inertia, substeps),
        None => instantaneous_rate_command(fc, plan, &alpha, &w, &inertia, substeps, cascade),
    };
    (a0, cmd)
}

/// The angular acceleration I⁻¹ (M − ω × I ω) (rad/s²) of the body at rates `w` under the
/// moments M (rows L, M, N) of `wrench`, with principal `inertia`.
fn angular_acceleration(
    wrench: &Vector4<f64>,
    w: &Vector3<f64>,
    inertia: &Vector3<f64>,
) -> Vector3<f64> {
    let moments = Vector3::new(wrench[1], wrench[2], wrench[3]);
    (moments - w.cross(&inertia.component_mul(w))).component_div(inertia)
}

/// The rate command c (rad/s) of the lagging-motor inverse (see [`plan_to_action`]): the
/// loop's mean moment demand over the period equals the plan's.
fn lagged_rate_command(
    fc: &FlightController,
    rotor: &Thrust,
    alpha: &Vector3<f64>,
    w: &Vector3<f64>,
    inertia: &Vector3<f64>,
    substeps: usize,
) -> Vector3<f64> {
    let g = fc.gains();
    let wrench = fc.params().allocation() * rotor;
    let w_dot = angular_acceleration(&wrench, w, inertia);
    let mean_offset = fc.loop_step() * (substeps as f64 - 1.0) / 2.0;
    let damping = Vector3::from(g.rate_damping).component_mul(&w_dot);
    w + w_dot * mean_offset + (alpha + damping).component_div(&Vector3::from(g.rate))
}

/// The rate command c (rad/s) of the instantaneous-thrust inverse (see [`plan_to_action`]).
fn instantaneous_rate_command(
    fc: &FlightController,
    plan: &Thrust,
    alpha: &Vector3<f64>,
    w: &Vector3<f64>,
    inertia: &Vector3<f64>,
    substeps: usize,
    cascade: bool,
) -> Vector3<f64> {
    let p = fc.params();
    let (w, alpha) = (*w, *alpha);
    let k_rate = Vector3::from(fc.gains().rate);
    let first = w + alpha.component_div(&k_rate);
    let period = Vector3::from_fn(|i, _| {
        let k_att = if cascade && i < 2 {
            fc.gains().attitude
        } else {
            0.0
        };
        period_rate_command(alpha[i], w[i], k_rate[i], k_att, fc.loop_step(), substeps)
    });
    // The boost over the first-substep inverse raises the first substep's rotor thrusts by
    // δ = A⁻¹ [0, I K_p (period − first)]; keep only the share λ that leaves them in
    // [0, f_max], so that a plan at a rotor bound is not pushed into the allocation's
    // saturation (which would give up collective for roll/pitch).
    let boost_moments = inertia.component_mul(&k_rate.component_mul(&(period - first)));
    let delta = fc.allocation_inverse()
        * Vector4::new(0.0, boost_moments[0], boost_moments[1], boost_moments[2]);
    let lambda = (0..4).fold(1.0f64, |l, i| {
        if delta[i] > 0.0 {
            l.min((p.f_max - plan[i]) / delta[i])
        } else if delta[i] < 0.0 {
            l.min(-plan[i] / delta[i])
        } else {
            l
        }
    });
    first + (period - first) * lambda.clamp(0.0, 1.0)
}

/// The attitude-mode action for the rate command `cmd` (rad/s) and collective action `a0`:
/// the attitude loop inverted by Newton steps (see [`plan_to_action`]).
fn attitude_action(
    fc: &FlightController,
    limits: &CommandLimits,
    state: &State,
    cmd: &Vector3<f64>,
    a0: f64,
) -> [f64; 4] {
    let clip = |v: f64| v.clamp(-1.0, 1.0);
    let cmd = *cmd;
    let (phi, theta, psi) = (state[idx::PHI], state[idx::THETA], state[idx::PSI]);
    let q = UnitQuaternion::from_euler_angles(phi, theta, psi);
    let g = &fc.gains();
    let residual = |x: &Vector2<f64>| {
        let out = attitude_to_rates(g, x[0], x[1], 0.0, &q);
        Vector2::new(out[0] - cmd[0], out[1] - cmd[1])
    };
    let mut x = Vector2::new(phi + cmd[0] / g.attitude, theta + cmd[1] / g.attitude);
    for _ in 0..20 {
        let r0 = residual(&x);
        if r0.amax() < 1e-14 * (1.0 + cmd.amax()) {
            break;
        }
        let h = 1e-7; // forward-difference Jacobian
        let jac = Matrix2::from_columns(&[
            (residual(&(x + Vector2::new(h, 0.0))) - r0) / h,
            (residual(&(x + Vector2::new(0.0, h))) - r0) / h,
        ]);
        match jac.try_inverse().map(|inv| x - inv * r0) {
            Some(next) if next.amax() < 1.5 => x = next,
            _ => break, // singular or leaving the commandable range: keep the last iterate
        }
    }
    [
        a0,
        clip(x[0] / limits.tilt),
        clip(x[1] / limits.tilt),
        clip(cmd[2] / limits.rates[2]),
    ]
}

/// The first rate command c_0 (rad/s) of one body axis whose period-average angular
/// acceleration is `alpha` (rad/s²) from rate `w0` (rad/s), under the linear model of
/// [`plan_to_action`]: rate gain `k_rate` (1/s), attitude gain `k_att` (1/s; 0 in ctbr and
/// for yaw), `n` substeps of `h` s.
fn period_rate_command(alpha: f64, w0: f64, k_rate: f64, k_att: f64, h: f64, n: usize) -> f64 {
    let mean_accel = |c0: f64| {
        let (mut w, mut d, mut sum) = (w0, 0.0, 0.0);
        for _ in 0..n {
            let a = k_rate * (c0 - k_att * d - w);
            sum += a;
            w += h * a;
            d += h * w;
        }
        sum / n as f64
    };
    let (at0, at1) = (mean_accel(0.0), mean_accel(1.0));
    let slope = at1 - at0;
    let c0 = (alpha - at0) / slope;
    if slope > 0.0 && c0.is_finite() {
        c0
    } else {
        w0 + alpha / k_rate
    }
}

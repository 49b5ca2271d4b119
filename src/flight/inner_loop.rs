//! Rate loop, attitude loop, allocation with saturation priority, and the plan → action
//! inverse used by the experts.
//!
//! Frames: body rates ω = (p, q, r) in rad/s about the FRD body axes; attitudes are body
//! FRD → world NED rotations; collective thrust T in N along −z_body; moments (L, M, N) in
//! N·m about the FRD body axes; rotor thrusts F1..F4 in N.

use nalgebra::{Matrix2, Matrix4, Quaternion, UnitQuaternion, Vector2, Vector3, Vector4};

use crate::model::{idx, QuadParams, State, Thrust};

use super::command::{ActionMode, CommandLimits, InnerLoopGains, RotorCommand};

/// What the rate loop remembers between substeps for one quadrotor.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LoopMemory {
    /// Body rates at the previous substep, rad/s (None right after a reset).
    pub previous_rates: Option<Vector3<f64>>,
}

/// The inner loops of one airframe, designed on its *nominal* plant (a flight controller
/// does not know a randomized plant).
#[derive(Clone, Debug, PartialEq)]
pub struct FlightController {
    params: QuadParams,
    gains: InnerLoopGains,
    substep: f64,
    allocation_inverse: Matrix4<f64>,
}

impl FlightController {
    /// Inner loops for the nominal plant `params` with `gains`, run every `substep` seconds.
    pub fn new(params: &QuadParams, gains: &InnerLoopGains, substep: f64) -> Self {
        let allocation_inverse = params
            .allocation()
            .try_inverse()
            .expect("the allocation matrix of a valid airframe is invertible");
        Self {
            params: params.clone(),
            gains: *gains,
            substep,
            allocation_inverse,
        }
    }

    /// The nominal plant.
    pub fn params(&self) -> &QuadParams {
        &self.params
    }

    /// The gains.
    pub fn gains(&self) -> &InnerLoopGains {
        &self.gains
    }

    /// Rotor thrust commands (N, each in [0, f_max] of the nominal plant) for `command` at
    /// the body's attitude (body FRD → world NED) and body rates (rad/s, body FRD).
    ///
    /// `Thrust(f)` returns `f` unchanged (bit for bit; `memory` untouched); `Rates` runs the
    /// rate loop ([`rates_to_thrust`]); `Attitude` runs the attitude loop
    /// ([`attitude_to_rates`]) and then the rate loop.
    pub fn thrust(
        &self,
        command: &RotorCommand,
        attitude: &UnitQuaternion<f64>,
        rates: &Vector3<f64>,
        memory: &mut LoopMemory,
    ) -> Thrust {
        match *command {
            RotorCommand::Thrust(f) => f,
            RotorCommand::Rates {
                collective,
                rates: cmd,
            } => rates_to_thrust(self, collective, &cmd, rates, memory),
            RotorCommand::Attitude {
                collective,
                roll,
                pitch,
                yaw_rate,
            } => {
                let cmd = attitude_to_rates(&self.gains, roll, pitch, yaw_rate, attitude);
                rates_to_thrust(self, collective, &cmd, rates, memory)
            }
        }
    }
}

/// Rotor thrusts (N) that produce `collective` T (N) and `moments` (L, M, N) (N·m, body FRD)
/// through the allocation A of `params`: F = A⁻¹ [T, L, M, N], saturated into [0, f_max]
/// with the priority roll/pitch moments, then collective, then yaw:
///
/// 1. if A⁻¹ [T, L, M, N] lies in [0, f_max]⁴ it is returned as is;
/// 2. otherwise (L, M) are kept whole if some collective fits them with N = 0, else scaled
///    down by the largest common factor λ ∈ [0, 1] that some collective fits (their ratio,
///    i.e. the tilt direction, is kept);
/// 3. the collective is the value nearest to the requested T among those that fit λ (L, M);
/// 4. at that collective, yaw is scaled by the largest s ∈ [0, 1] that keeps all rotors in
///    [0, f_max].
///
/// Every step solves its linear constraints exactly (no iteration). The result is always
/// finite and in [0, f_max]; a non-finite input gives hover thrust m g / 4 on each rotor.
pub fn allocate(params: &QuadParams, collective: f64, moments: &Vector3<f64>) -> Thrust {
    match params.allocation().try_inverse() {
        Some(inv) => allocate_with(&inv, params, collective, moments),
        None => Thrust::repeat(params.hover_thrust()),
    }
}

fn allocate_with(
    inv: &Matrix4<f64>,
    params: &QuadParams,
    collective: f64,
    moments: &Vector3<f64>,
) -> Thrust {
    let f_max = params.f_max;
    if !(collective.is_finite() && moments.iter().all(|m| m.is_finite())) {
        return Thrust::repeat(params.hover_thrust());
    }
    let full = inv * Vector4::new(collective, moments[0], moments[1], moments[2]);
    if full.iter().all(|f| (0.0..=f_max).contains(f)) {
        return full;
    }
    let u: Vector4<f64> = inv.column(0).into_owned(); // per newton of collective
    if u.iter().any(|ui| *ui <= 0.0) {
        return full.map(|f| f.clamp(0.0, f_max));
    }
    // Roll/pitch part a and yaw part b of the rotor thrusts.
    let a = inv * Vector4::new(0.0, moments[0], moments[1], 0.0);
    let b = inv * Vector4::new(0.0, 0.0, 0.0, moments[2]);
    // Rotor i fits for T in [−λ a_i / u_i, (f_max − λ a_i) / u_i]; all intervals meet iff
    // λ (a_j/u_j − a_i/u_i) ≤ f_max/u_j for every pair (i, j).
    let mut lambda: f64 = 1.0;
    for i in 0..4 {
        for j in 0..4 {
            let beta = a[j] / u[j] - a[i] / u[i];
            if beta > 0.0 {
                lambda = lambda.min(f_max / (u[j] * beta));
            }
        }
    }
    let lambda = lambda.max(0.0);
    let lo = (0..4)
        .map(|i| -lambda * a[i] / u[i])
        .fold(f64::MIN, f64::max);
    let hi = (0..4)
        .map(|i| (f_max - lambda * a[i]) / u[i])
        .fold(f64::MAX, f64::min);
    let t = if lo <= hi {
        collective.clamp(lo, hi)
    } else {
        0.5 * (lo + hi) // λ at its bound: the interval is one point up to rounding
    };
    let g = a * lambda + u * t;
    let mut s: f64 = 1.0;
    for i in 0..4 {
        if b[i] > 0.0 {
            s = s.min((f_max - g[i]) / b[i]);
        } else if b[i] < 0.0 {
            s = s.min(-g[i] / b[i]);
        }
    }
    (g + b * s.max(0.0)).map(|f| f.clamp(0.0, f_max))
}

/// Rate loop: collective (N) and commanded body rates ω_cmd (rad/s) at measured body rates ω
/// (rad/s) → rotor thrusts (N).
///
/// Commanded angular acceleration α = K_p ⊙ (ω_cmd − ω) − K_d ⊙ ω̇ (rad/s²) with
/// K_p = `gains.rate` (1/s), K_d = `gains.rate_damping`, and ω̇ = (ω − ω_prev)/substep from
/// `memory` (0 right after a reset); ω is then stored in `memory`. Moments
/// M = I α + ω × (I ω) with the nominal inertia I (feedback linearization of Euler's
/// equation), allocated by [`allocate`]. On its own (no motor lag) the sampled loop
/// p_{k+1} = p_k + h K_p (c − p_k) − K_d (p_k − p_{k−1}) is unstable for K_d ≥ 1 (the product of
/// its roots is −K_d): K_d is for lagging motors only.
pub fn rates_to_thrust(
    fc: &FlightController,
    collective: f64,
    rates_cmd: &Vector3<f64>,
    rates: &Vector3<f64>,
    memory: &mut LoopMemory,
) -> Thrust {
    let g = &fc.gains;
    let measured_accel = match memory.previous_rates {
        Some(prev) => (rates - prev) / fc.substep,
        None => Vector3::zeros(),
    };
    memory.previous_rates = rates.iter().all(|w| w.is_finite()).then_some(*rates);
    let alpha = Vector3::from(g.rate).component_mul(&(rates_cmd - rates))
        - Vector3::from(g.rate_damping).component_mul(&measured_accel);
    let inertia = Vector3::from(fc.params.inertia);
    let moments = inertia.component_mul(&alpha) + rates.cross(&inertia.component_mul(rates));
    allocate_with(&fc.allocation_inverse, &fc.params, collective, &moments)
}

/// Rotation of `q` about the world z axis (the "twist" of the swing–twist decomposition
/// q = twist · swing, swing about a horizontal axis). Identity where undefined (q a half
/// turn about a horizontal axis).
fn heading(q: &UnitQuaternion<f64>) -> UnitQuaternion<f64> {
    let (w, z) = (q.w, q.k);
    let n = w.hypot(z);
    if n > 1e-12 {
        UnitQuaternion::new_unchecked(Quaternion::new(w / n, 0.0, 0.0, z / n))
    } else {
        UnitQuaternion::identity()
    }
}

/// Attitude loop: roll φ_c, pitch θ_c (rad) and yaw-rate r_c (rad/s) commands at `attitude`
/// (body FRD → world NED) → body-rate command (p, q, r) (rad/s, body FRD).
///
/// Desired attitude q_d = Rz(ψ) Ry(θ_c) Rx(φ_c) (ZYX) with the current heading ψ kept:
/// ψ is chosen so that q_d has the same rotation about world z (swing–twist "twist") as the
/// current attitude q, i.e. q_d = tw(q) · tw(Q_c)⁻¹ · Q_c with Q_c = Ry(θ_c) Rx(φ_c). Then
/// q_d = q exactly when (φ_c, θ_c) are the current ZYX roll and pitch, ψ is the current ZYX
/// yaw up to second order in the tilt, and, unlike a ZYX yaw, it is continuous through
/// θ = ±π/2. Error q_e = q⁻¹ q_d (body frame); (p, q) = K_att · 2 sign(q_e.w) (q_e.x, q_e.y)
/// (the small-angle rotation vector, shortest way round), r = r_c: no yaw-attitude feedback.
/// Finite for every finite input.
pub fn attitude_to_rates(
    gains: &InnerLoopGains,
    roll: f64,
    pitch: f64,
    yaw_rate: f64,
    attitude: &UnitQuaternion<f64>,
) -> Vector3<f64> {
    let tilt = UnitQuaternion::from_euler_angles(roll, pitch, 0.0); // Ry(θ_c) Rx(φ_c)
    let desired = heading(attitude) * heading(&tilt).inverse() * tilt;
    let e = attitude.inverse() * desired;
    let k = 2.0 * gains.attitude * if e.w < 0.0 { -1.0 } else { 1.0 };
    Vector3::new(k * e.i, k * e.j, yaw_rate)
}

/// The command a normalized action maps to in `mode` (DESIGN §8, [`ActionMode`]); each
/// component is clamped into [−1, 1] first. `f_max` is the rotor thrust bound (N).
pub fn action_to_command(
    mode: ActionMode,
    limits: &CommandLimits,
    action: &[f32; 4],
    f_max: f64,
) -> RotorCommand {
    command_of(
        mode,
        limits,
        &action.map(|v| f64::from(v.clamp(-1.0, 1.0))),
        f_max,
    )
}

fn command_of(mode: ActionMode, limits: &CommandLimits, a: &[f64; 4], f_max: f64) -> RotorCommand {
    let collective = (a[0] + 1.0) * 0.5 * 4.0 * f_max;
    match mode {
        ActionMode::Motor => {
            RotorCommand::Thrust(Thrust::from_fn(|i, _| (a[i] + 1.0) * 0.5 * f_max))
        }
        ActionMode::Ctbr => RotorCommand::Rates {
            collective,
            rates: Vector3::new(
                a[1] * limits.rates[0],
                a[2] * limits.rates[1],
                a[3] * limits.rates[2],
            ),
        },
        ActionMode::Attitude => RotorCommand::Attitude {
            collective,
            roll: a[1] * limits.tilt,
            pitch: a[2] * limits.tilt,
            yaw_rate: a[3] * limits.rates[2],
        },
    }
}

/// The action that holds hover in `mode`: rotors at m g / 4 (motor), or collective m g with
/// zero rates / level attitude and zero yaw rate (ctbr, attitude).
pub fn hover_action(mode: ActionMode, params: &QuadParams) -> [f32; 4] {
    let a = (2.0 * params.hover_thrust() / params.f_max - 1.0) as f32;
    match mode {
        ActionMode::Motor => [a; 4],
        ActionMode::Ctbr | ActionMode::Attitude => [a, 0.0, 0.0, 0.0],
    }
}

/// The normalized action in `mode` that makes the inner loop reproduce the planned rotor
/// thrusts `plan` (N) from `state` (public 12-vector) on the nominal plant of `fc`.
///
/// Motor: a_i = 2 F_i / f_max − 1. Ctbr and attitude: a_0 = ΣF / (2 f_max) − 1, and the
/// planned moments M = (L, M, N rows of A) · plan ask for the angular acceleration
/// α = I⁻¹ (M − ω × I ω) at the current rates ω.
///
/// The command is held for the whole control period while the rate loop runs at each of
/// its n = dt / substep substeps and the body's rates move, so the moment the loop asks for
/// shrinks through the period (by (1 − h K_p) per substep in ctbr; faster in attitude mode,
/// where the attitude error closes as well). A command that gives the plan's α only at the
/// first substep (ω_cmd = ω + α / K_p) therefore under-delivers the plan by about h K_p / 2
/// (5 % on the thesis airframe). Instead the command is chosen so that the *period-average*
/// angular acceleration equals the plan's α — which, with the motor mode's held moment,
/// also makes the rates at the end of the period equal the plan's. The prediction is the
/// per-axis linear model of the loops over the n substeps, with symplectic-Euler rotation
/// (as the physics integrates): α_k = K_p (c_k − ω_k), ω_{k+1} = ω_k + h α_k,
/// d_{k+1} = d_k + h ω_{k+1}, with c_k = c_0 in ctbr and, for roll and pitch in attitude
/// mode, c_k = c_0 − K_att d_k (the attitude error closes by the rotation d_k since the
/// period's start). It is affine in the first rate command c_0, which is solved for
/// exactly. The model leaves out the rate loop's damping term K_d (0 on the thesis, which
/// has no motor lag), motor lag and the change of ω × I ω within the period; when its slope
/// is not positive (h K_p ≥ 1) the first-substep inverse ω + α / K_p is used. The step
/// from the first-substep inverse to the period-average command raises the first substep's
/// moments; only the largest share λ ∈ [0, 1] of it that keeps that substep's rotor thrusts
/// (plan + the extra moments through A⁻¹) in [0, f_max] is taken, so a plan with a rotor at
/// a bound (the experts saturate on sharp manoeuvres) keeps its collective instead of
/// meeting the allocation's saturation priority.
///
/// Ctbr: a_{1..3} = c_0 / limits.rates. Attitude: the attitude loop is inverted for the
/// roll/pitch rate command c_0 starting from the small-angle guess
/// (φ_c, θ_c) = (φ, θ) + (c_0p, c_0q) / K_att and refined by Newton steps on
/// [`attitude_to_rates`] (exact where it converges); a_{1,2} = (φ_c, θ_c) / tilt,
/// a_3 = c_0r / rates[2] (yaw rate as in ctbr). Every component is clipped to [−1, 1];
/// non-finite inputs give [`hover_action`].
pub fn plan_to_action(
    mode: ActionMode,
    limits: &CommandLimits,
    fc: &FlightController,
    plan: &Thrust,
    state: &State,
) -> [f32; 4] {
    match plan_to_action_f64(mode, limits, fc, plan, state) {
        Some(a) => a.map(|v| v as f32),
        None => hover_action(mode, &fc.params),
    }
}

fn plan_to_action_f64(
    mode: ActionMode,
    limits: &CommandLimits,
    fc: &FlightController,
    plan: &Thrust,
    state: &State,
) -> Option<[f64; 4]> {
    if !(plan.iter().chain(state.iter()).all(|v| v.is_finite())) {
        return None;
    }
    let p = &fc.params;
    let clip = |v: f64| v.clamp(-1.0, 1.0);
    if mode == ActionMode::Motor {
        return Some(std::array::from_fn(|i| clip(2.0 * plan[i] / p.f_max - 1.0)));
    }
    let wrench = p.allocation() * plan;
    let a0 = clip(wrench[0] / (2.0 * p.f_max) - 1.0);
    let w = crate::model::state::body_rates(state);
    let inertia = Vector3::from(p.inertia);
    let moments = Vector3::new(wrench[1], wrench[2], wrench[3]);
    let alpha = (moments - w.cross(&inertia.component_mul(&w))).component_div(&inertia);
    let substeps = (p.dt / fc.substep).round().max(1.0) as usize;
    let cascade = mode == ActionMode::Attitude;
    let k_rate = Vector3::from(fc.gains.rate);
    let first = w + alpha.component_div(&k_rate);
    let period = Vector3::from_fn(|i, _| {
        let k_att = if cascade && i < 2 {
            fc.gains.attitude
        } else {
            0.0
        };
        period_rate_command(alpha[i], w[i], k_rate[i], k_att, fc.substep, substeps)
    });
    // The boost over the first-substep inverse raises the first substep's rotor thrusts by
    // δ = A⁻¹ [0, I K_p (period − first)]; keep only the share λ that leaves them in
    // [0, f_max], so that a plan at a rotor bound is not pushed into the allocation's
    // saturation (which would give up collective for roll/pitch).
    let boost_moments = inertia.component_mul(&k_rate.component_mul(&(period - first)));
    let delta = fc.allocation_inverse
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
    let cmd = first + (period - first) * lambda.clamp(0.0, 1.0);
    if mode == ActionMode::Ctbr {
        let r = &limits.rates;
        return Some([
            a0,
            clip(cmd[0] / r[0]),
            clip(cmd[1] / r[1]),
            clip(cmd[2] / r[2]),
        ]);
    }
    let (phi, theta, psi) = (state[idx::PHI], state[idx::THETA], state[idx::PSI]);
    let q = UnitQuaternion::from_euler_angles(phi, theta, psi);
    let g = &fc.gains;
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
    Some([
        a0,
        clip(x[0] / limits.tilt),
        clip(x[1] / limits.tilt),
        clip(cmd[2] / limits.rates[2]),
    ])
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{airframe, rk4_step, RotorLayout};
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
                let a = plan_to_action_f64(mode, &limits, &fc, &plan, &x).unwrap();
                assert!(a.iter().all(|v| v.abs() < 0.999), "{mode:?} clips: {a:?}");
                let a32 = plan_to_action(mode, &limits, &fc, &plan, &x);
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
                let a = plan_to_action(mode, &limits, &fc, &plan, &bad);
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
}

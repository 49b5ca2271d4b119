//! Rate loop, attitude loop, allocation with saturation priority, and the plan → action
//! inverse used by the experts.
//!
//! Frames: body rates ω = (p, q, r) in rad/s about the FRD body axes; attitudes are body
//! FRD → world NED rotations; collective thrust T in N along −z_body; moments (L, M, N) in
//! N·m about the FRD body axes; rotor thrusts F1..F4 in N.

use nalgebra::{Matrix4, Quaternion, UnitQuaternion, Vector3, Vector4};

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
    let a = inv * Vector4::new(0.0, moments[0], moments[1], 0.0); // roll/pitch part
    let b = inv * Vector4::new(0.0, 0.0, 0.0, moments[2]); // yaw part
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
/// equation), allocated by [`allocate`].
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
    let a = action.map(|v| f64::from(v.clamp(-1.0, 1.0)));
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
/// Motor: a_i = 2 F_i / f_max − 1. Ctbr: a_0 = ΣF / (2 f_max) − 1; the rate loop is
/// inverted at the current rates with fresh memory (no damping term): the planned moments
/// M = (L, M, N rows of A) · plan give α = I⁻¹ (M − ω × I ω), ω_cmd = ω + α / K_p,
/// a_{1..3} = ω_cmd / limits.rates. Attitude: (p_c, q_c) as for ctbr; the attitude loop is
/// inverted starting from the small-angle guess (φ_c, θ_c) = (φ, θ) + (p_c, q_c) / K_att and
/// refined by Newton steps on [`attitude_to_rates`] (exact where it converges);
/// a_{1,2} = (φ_c, θ_c) / tilt, a_3 = r_c / rates[2]. Every component is clipped to
/// [−1, 1]; non-finite inputs give [`hover_action`].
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
    let cmd = w + alpha.component_div(&Vector3::from(fc.gains.rate));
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
    let residual = |x: [f64; 2]| {
        let out = attitude_to_rates(g, x[0], x[1], 0.0, &q);
        [out[0] - cmd[0], out[1] - cmd[1]]
    };
    let mut x = [phi + cmd[0] / g.attitude, theta + cmd[1] / g.attitude];
    for _ in 0..20 {
        let r0 = residual(x);
        if r0[0].abs().max(r0[1].abs()) < 1e-14 * (1.0 + cmd[0].abs() + cmd[1].abs()) {
            break;
        }
        let h = 1e-7;
        let rx = residual([x[0] + h, x[1]]);
        let ry = residual([x[0], x[1] + h]);
        let (j00, j10) = ((rx[0] - r0[0]) / h, (rx[1] - r0[1]) / h);
        let (j01, j11) = ((ry[0] - r0[0]) / h, (ry[1] - r0[1]) / h);
        let det = j00 * j11 - j01 * j10;
        if !(det.is_finite() && det.abs() > 1e-12) {
            break;
        }
        let step = [
            (j11 * r0[0] - j01 * r0[1]) / det,
            (j00 * r0[1] - j10 * r0[0]) / det,
        ];
        let next = [x[0] - step[0], x[1] - step[1]];
        if !(next[0].abs() < 1.5 && next[1].abs() < 1.5) {
            break; // leaving the commandable range: keep the last iterate
        }
        x = next;
    }
    Some([
        a0,
        clip(x[0] / limits.tilt),
        clip(x[1] / limits.tilt),
        clip(cmd[2] / limits.rates[2]),
    ])
}

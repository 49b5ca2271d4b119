//! Rate loop, attitude loop, allocation with saturation priority, and the plan → action
//! inverse used by the experts.
//!
//! Frames: body rates ω = (p, q, r) in rad/s about the FRD body axes; attitudes are body
//! FRD → world NED rotations; collective thrust T in N along −z_body; moments (L, M, N) in
//! N·m about the FRD body axes; rotor thrusts F1..F4 in N.

use nalgebra::{Matrix4, Quaternion, UnitQuaternion, Vector3};

use crate::model::{QuadParams, Thrust};

use super::allocation::allocate_with;

use super::command::{
    ActionMode, CommandLimits, InnerLoop, InnerLoopGains, LoopVariation, RotorCommand,
};
use super::crazyflie::{CrazyflieGains, CrazyflieLoop, CrazyflieMemory};

/// What the inner loops remember between substeps for one quadrotor.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LoopMemory {
    /// Body rates at the previous substep, rad/s (None right after a reset).
    pub previous_rates: Option<Vector3<f64>>,
    /// The firmware controller's PID state (`inner_loop="crazyflie"`).
    crazyflie: CrazyflieMemory,
    /// Time since the loops last ran, s, and the rotor thrusts they then gave (N), held
    /// until they run again; None right after a reset.
    held: Option<(f64, Thrust)>,
}

/// The inner loops of one airframe, designed on its *nominal* plant (a flight controller
/// does not know a randomized plant).
#[derive(Clone, Debug, PartialEq)]
pub struct FlightController {
    params: QuadParams,
    gains: InnerLoopGains,
    substep: f64,
    allocation_inverse: Matrix4<f64>,
    /// The firmware controller, where `inner_loop="crazyflie"`.
    crazyflie: Option<CrazyflieLoop>,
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
            crazyflie: None,
        }
    }

    /// The inner loops `kind` on the nominal plant `params`: `gains` for the rotorgym
    /// loops, `firmware` for the Crazyflie firmware's controller; the physics substep is
    /// `substep` seconds. Refuses the Crazyflie controller on a plus-layout airframe.
    pub fn with_loop(
        kind: InnerLoop,
        params: &QuadParams,
        gains: &InnerLoopGains,
        firmware: &CrazyflieGains,
        substep: f64,
    ) -> crate::error::Result<Self> {
        let mut fc = Self::new(params, gains, substep);
        if kind == InnerLoop::Crazyflie {
            let cf = CrazyflieLoop::new(params, firmware)?;
            // The experts' inverse reads these (the firmware's loop does not).
            fc.gains = cf.equivalent_gains(params);
            fc.crazyflie = Some(cf);
        }
        Ok(fc)
    }

    /// Which inner loops these are.
    pub fn kind(&self) -> InnerLoop {
        if self.crazyflie.is_some() {
            InnerLoop::Crazyflie
        } else {
            InnerLoop::Rotorgym
        }
    }

    /// The rate of the loops without variation, Hz: the firmware's loop rate, or the
    /// substep rate for the rotorgym loops (which run at every substep).
    pub fn loop_rate(&self) -> f64 {
        match &self.crazyflie {
            Some(cf) => cf.gains().loop_rate,
            None => 1.0 / self.substep,
        }
    }

    /// The period between the loops' updates without variation, s: one substep for the
    /// rotorgym loops; the firmware's loop period under `inner_loop="crazyflie"` (at least
    /// one substep: the firmware runs at most once per substep, holding its rotor thrusts
    /// over the substeps in between).
    pub fn loop_step(&self) -> f64 {
        match &self.crazyflie {
            Some(cf) => (1.0 / cf.gains().loop_rate).max(self.substep),
            None => self.substep,
        }
    }

    /// The firmware controller, under `inner_loop="crazyflie"`.
    pub fn crazyflie(&self) -> Option<&CrazyflieLoop> {
        self.crazyflie.as_ref()
    }

    /// The nominal plant.
    pub fn params(&self) -> &QuadParams {
        &self.params
    }

    /// The gains: rotorgym's loops', or the firmware's seen as rotorgym's
    /// ([`CrazyflieLoop::equivalent_gains`]) under `inner_loop="crazyflie"`.
    pub fn gains(&self) -> &InnerLoopGains {
        &self.gains
    }

    /// Length of the substep the loops run at, s.
    pub fn substep(&self) -> f64 {
        self.substep
    }

    /// The same loops run every `substep` seconds: what [`Self::with_loop`] builds with
    /// that substep. The firmware's loop keeps its own rate (at most once per substep).
    pub fn with_substep(&self, substep: f64) -> Self {
        Self {
            substep,
            ..self.clone()
        }
    }

    /// Inverse of the nominal plant's allocation matrix.
    pub fn allocation_inverse(&self) -> &Matrix4<f64> {
        &self.allocation_inverse
    }

    /// Rotor thrust commands (N, each in [0, f_max] of the nominal plant) for `command` at
    /// the body's attitude (body FRD → world NED) and body rates (rad/s, body FRD).
    ///
    /// `Thrust(f)` returns `f` unchanged (bit for bit; `memory` untouched); `Rates` runs the
    /// rate loop ([`rates_to_thrust`]); `Attitude` runs the attitude loop
    /// ([`attitude_to_rates`]) and then the rate loop. Under `inner_loop="crazyflie"` the
    /// firmware's controller runs instead, at its own loop rate ([`Self::thrust_varied`]
    /// with no variation).
    pub fn thrust(
        &self,
        command: &RotorCommand,
        attitude: &UnitQuaternion<f64>,
        rates: &Vector3<f64>,
        memory: &mut LoopMemory,
    ) -> Thrust {
        if self.crazyflie.is_some() {
            let nominal = LoopVariation::nominal(self.loop_rate());
            return self.thrust_varied(command, attitude, rates, memory, &nominal);
        }
        self.thrust_with(&self.gains, self.substep, command, attitude, rates, memory)
    }

    /// [`Self::thrust`] with the rotorgym loops' `gains`, run every `substep` seconds.
    fn thrust_with(
        &self,
        gains: &InnerLoopGains,
        substep: f64,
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
            } => rate_loop(self, gains, substep, collective, &cmd, rates, memory),
            RotorCommand::Attitude {
                collective,
                roll,
                pitch,
                yaw_rate,
            } => {
                let cmd = attitude_to_rates(gains, roll, pitch, yaw_rate, attitude);
                rate_loop(self, gains, substep, collective, &cmd, rates, memory)
            }
        }
    }

    /// [`Self::thrust`] for one body whose loops vary from the nominal by `variation`:
    /// every rate-loop gain × `rate_gain_scale` (its derivative gains also ×
    /// `rate_damping_scale`), every attitude-loop gain × `attitude_gain_scale`, and the loops run at `loop_rate` Hz (at most once per
    /// substep, holding their rotor thrusts in between; from the first substep after a
    /// reset). With no variation this is [`Self::thrust`] for the rotorgym loops, bit for
    /// bit; the Crazyflie controller always runs at its loop rate.
    pub fn thrust_varied(
        &self,
        command: &RotorCommand,
        attitude: &UnitQuaternion<f64>,
        rates: &Vector3<f64>,
        memory: &mut LoopMemory,
        variation: &LoopVariation,
    ) -> Thrust {
        if let RotorCommand::Thrust(f) = *command {
            return f;
        }
        let h = self.substep;
        let period = 1.0 / variation.loop_rate;
        let every_substep = period <= h * (1.0 + 1e-9);
        if self.crazyflie.is_none() && every_substep && variation.is_gain_nominal() {
            return self.thrust(command, attitude, rates, memory);
        }
        if let Some((elapsed, f)) = memory.held {
            let elapsed = elapsed + h;
            if !every_substep && elapsed < period * (1.0 - 1e-9) {
                memory.held = Some((elapsed, f));
                return f;
            }
        }
        let elapsed = match memory.held {
            Some((e, _)) if !every_substep => e + h - period,
            _ => 0.0,
        };
        let dt = if every_substep { h } else { period };
        let f = match &self.crazyflie {
            Some(cf) => cf.update(
                command,
                attitude,
                rates,
                &mut memory.crazyflie,
                variation,
                dt,
            ),
            None => {
                let gains = self.gains.scaled(variation);
                self.thrust_with(&gains, dt, command, attitude, rates, memory)
            }
        };
        memory.held = Some((elapsed, f));
        f
    }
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
    rate_loop(
        fc, &fc.gains, fc.substep, collective, rates_cmd, rates, memory,
    )
}

/// [`rates_to_thrust`] with `gains`, run every `substep` seconds.
fn rate_loop(
    fc: &FlightController,
    g: &InnerLoopGains,
    substep: f64,
    collective: f64,
    rates_cmd: &Vector3<f64>,
    rates: &Vector3<f64>,
    memory: &mut LoopMemory,
) -> Thrust {
    let measured_accel = match memory.previous_rates {
        Some(prev) => (rates - prev) / substep,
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

pub(super) fn command_of(
    mode: ActionMode,
    limits: &CommandLimits,
    a: &[f64; 4],
    f_max: f64,
) -> RotorCommand {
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

//! The experts' inverse through the Crazyflie firmware's controller (`inner_loop="crazyflie"`):
//! the firmware's memory followed from outside ([`FirmwareTracker`]) and the action that,
//! with that memory, makes the firmware's PIDs ask for the plan's moments
//! ([`plan_to_firmware_action`]).
//!
//! The firmware turns a yaw-rate command into a yaw set point (integrated at each update)
//! that its yaw-angle PID tracks, and its rate and attitude PIDs carry integrators: an
//! inverse that sees only the rate PIDs' P and D terms asks for a yaw rate the firmware
//! then delivers through its slow yaw-angle loop, and the plan's yaw moment is not the one
//! flown. Here the yaw set point and the integrals are replayed from the actions sent, and
//! inverted.
//!
//! Frames and units as in [`super::inner_loop`]; the firmware's own quantities (set points,
//! integrals) are in its degrees, as in [`super::crazyflie`].

use std::collections::VecDeque;

use nalgebra::{UnitQuaternion, Vector3};

use crate::model::state::body_rates;
use crate::model::{idx, State, Thrust};

use super::command::{ActionMode, CommandLimits, LoopVariation};
use super::crazyflie::{CrazyflieLoop, CrazyflieMemory, PidGains};
use super::inner_loop::{action_to_command, hover_action, FlightController};
use super::inverse::collective_and_rates;

/// The Crazyflie firmware controller's memory (yaw set point, PID integrals, last
/// measurements) as the policy commanding it follows it: after each control period the
/// firmware's updates are replayed with the action that acted, on the attitude and rates
/// interpolated between the states measured at the period's ends (spherically and
/// linearly). The yaw set point, a sum of the commands, is exact; the integrals are as
/// good as the interpolation.
#[derive(Clone, Debug, PartialEq)]
pub struct FirmwareTracker {
    memory: CrazyflieMemory,
    /// The state (public 12-vector) at the last action and that action (the one the
    /// environment took, when reported).
    last: Option<(State, [f32; 4])>,
    /// Actions sent and not yet acting (`action_delay` of them), oldest first.
    queue: VecDeque<[f32; 4]>,
    /// The hover action a delayed episode starts with.
    hover: [f32; 4],
}

impl FirmwareTracker {
    /// A tracker for the loops `fc` in `mode` with `delay` whole steps of action delay.
    pub fn new(fc: &FlightController, mode: ActionMode, delay: usize) -> Self {
        let hover = hover_action(mode, fc.params());
        Self {
            memory: CrazyflieMemory::default(),
            last: None,
            queue: std::iter::repeat_n(hover, delay).collect(),
            hover,
        }
    }

    /// Back to the firmware's state at an episode's start (not running, no history).
    pub fn reset(&mut self) {
        self.memory = CrazyflieMemory::default();
        self.last = None;
        for a in self.queue.iter_mut() {
            *a = self.hover;
        }
    }

    /// The firmware's memory now, as followed.
    pub fn memory(&self) -> &CrazyflieMemory {
        &self.memory
    }

    /// Reports the action the environment really took at the last step (e.g. a student's
    /// under DAgger), replacing the one recorded by [`Self::sent`].
    pub fn report_applied(&mut self, action: &[f32; 4]) {
        if let Some((_, a)) = &mut self.last {
            if action.iter().all(|v| v.is_finite()) {
                *a = *action;
            }
        }
    }

    /// Records `action`, sent at `state`.
    pub fn sent(&mut self, state: &State, action: &[f32; 4]) {
        self.last = Some((*state, *action));
    }

    /// Replays the firmware's updates over the period that ended at `state` (measured now),
    /// under the action acting over it, on the loops `fc` in `mode` with `limits`.
    pub fn catch_up(
        &mut self,
        fc: &FlightController,
        mode: ActionMode,
        limits: &CommandLimits,
        state: &State,
    ) {
        let (Some((from, sent)), Some(cf)) = (self.last.take(), fc.crazyflie()) else {
            return;
        };
        let acting = if self.queue.is_empty() {
            sent
        } else {
            self.queue.push_back(sent);
            self.queue
                .pop_front()
                .expect("a delay of at least one step")
        };
        if !(from.iter().chain(state.iter()).all(|v| v.is_finite())) {
            return;
        }
        let command = action_to_command(mode, limits, &acting, fc.params().f_max);
        let n = updates_per_period(fc, cf);
        let dt = 1.0 / cf.gains().loop_rate;
        // The nominal firmware: the experts plan on the nominal plant.
        let nominal = LoopVariation::nominal(cf.gains().loop_rate);
        let (q0, q1) = (attitude_of(&from), attitude_of(state));
        let (w0, w1) = (body_rates(&from), body_rates(state));
        for j in 0..n {
            let s = j as f64 / n as f64;
            let q = q0.try_slerp(&q1, s, 1e-9).unwrap_or(q0);
            let w = w0.lerp(&w1, s);
            cf.update(&command, &q, &w, &mut self.memory, &nominal, dt);
        }
    }
}

/// The attitude (body FRD → world NED) of the public state `s`.
fn attitude_of(s: &State) -> UnitQuaternion<f64> {
    UnitQuaternion::from_euler_angles(s[idx::PHI], s[idx::THETA], s[idx::PSI])
}

/// How many times the firmware's controller runs in one control period of `fc`'s plant.
fn updates_per_period(fc: &FlightController, cf: &CrazyflieLoop) -> usize {
    (fc.params().dt * cf.gains().loop_rate).round().max(1.0) as usize
}

/// The ZYX Euler-angle rates (φ̇, θ̇, ψ̇) (rad/s) of the public state `s`.
fn euler_rates(s: &State) -> Vector3<f64> {
    let (phi, theta) = (s[idx::PHI], s[idx::THETA]);
    let (p, q, r) = (s[idx::P], s[idx::Q], s[idx::R]);
    let (sp, cp) = phi.sin_cos();
    let c_theta = theta.cos();
    let turn = (q * sp + r * cp) / c_theta;
    Vector3::new(p + turn * theta.sin(), q * cp - r * sp, turn)
}

/// `ki / kp` of a PID (0 where kp is 0): the integral a rate offset of the P term cancels.
fn integral_ratio(g: &PidGains) -> f64 {
    if g.kp > 0.0 {
        g.ki / g.kp
    } else {
        0.0
    }
}

/// The normalized action in `mode` (ctbr or attitude) that makes the firmware's
/// controller of `fc`, holding `memory`, reproduce the planned rotor thrusts `plan` (N)
/// from `state` (public 12-vector); `rotor` as in [`super::plan_to_action`].
///
/// The collective and the rate set point c (deg/s here) that the rate PIDs must average
/// over the period are [`super::plan_to_action`]'s (the rate PIDs' P and D terms seen as
/// rotorgym's loop). Then, with n updates of h s per period and the memory's integrals:
///
/// - the rate PIDs' integrals I_r: the set point c − (ki/kp) I_r makes P + I ask for c;
/// - roll and pitch in ctbr: that set point is the command;
/// - roll and pitch in attitude mode: the attitude PIDs (on the Euler angles e) give
///   kp (e_c − e_j) − kd ė + ki I_a at update j; their mean over the period is the set point
///   for e_c = ē + (c' + kd ė − ki I_a) / kp, with ē = e + ė h (n − 1)/2 the mean angle;
/// - yaw (both modes): the firmware's yaw set point S moves by r_c h at each update and its
///   yaw-angle PID gives kp (S + (j + 1) h r_c − ψ_j) − kd ψ̇ + ki I_ψ; the yaw-rate command
///   r_c makes its mean the yaw set point c': r_c = ((c' + kd ψ̇ − ki I_ψ) / kp − (S − ψ̄)) /
///   (h (n + 1)/2). Before the firmware runs, S is the yaw it will start from.
///
/// Each component is clipped to [−1, 1]; non-finite inputs, or loops that are not the
/// firmware's, give [`hover_action`].
pub fn plan_to_firmware_action(
    mode: ActionMode,
    limits: &CommandLimits,
    fc: &FlightController,
    plan: &Thrust,
    state: &State,
    rotor: Option<&Thrust>,
    memory: &CrazyflieMemory,
) -> [f32; 4] {
    firmware_action(mode, limits, fc, plan, state, rotor, memory)
        .filter(|a| a.iter().all(|v| v.is_finite()))
        .map_or_else(|| hover_action(mode, fc.params()), |a| a.map(|v| v as f32))
}

fn firmware_action(
    mode: ActionMode,
    limits: &CommandLimits,
    fc: &FlightController,
    plan: &Thrust,
    state: &State,
    rotor: Option<&Thrust>,
    memory: &CrazyflieMemory,
) -> Option<[f64; 4]> {
    let cf = fc.crazyflie()?;
    if mode == ActionMode::Motor || !plan.iter().chain(state.iter()).all(|v| v.is_finite()) {
        return None;
    }
    let rotor = rotor.filter(|f| f.iter().all(|v| v.is_finite()));
    // A controller not running starts afresh (no integrals) at its next update.
    let memory = match memory.yaw_setpoint() {
        Some(_) => *memory,
        None => CrazyflieMemory::default(),
    };
    let (a0, c) = collective_and_rates(fc, plan, state, rotor, false);
    let g = cf.gains();
    let (n, h) = (updates_per_period(fc, cf) as f64, 1.0 / g.loop_rate);
    let rate_integral = memory.rate_integral();
    let setpoint =
        Vector3::from_fn(|k, _| c[k].to_degrees() - integral_ratio(&g.rate[k]) * rate_integral[k]);
    let angles = Vector3::new(state[idx::PHI], state[idx::THETA], state[idx::PSI]);
    let angles = angles.map(f64::to_degrees);
    let angle_rates = euler_rates(state).map(f64::to_degrees);
    let mean_angles = angles + angle_rates * (h * (n - 1.0) / 2.0);
    let att_integral = memory.attitude_integral();
    let yaw = &g.attitude[2];
    let yaw_rate = if yaw.kp > 0.0 {
        let offset = (setpoint[2] + yaw.kd * angle_rates[2] - yaw.ki * att_integral[2]) / yaw.kp;
        let s = memory.yaw_setpoint().unwrap_or(angles[2]);
        (offset - wrap_degrees(s - mean_angles[2])) / (h * (n + 1.0) / 2.0)
    } else {
        setpoint[2]
    };
    let clip = |v: f64| v.clamp(-1.0, 1.0);
    let a3 = clip(yaw_rate.to_radians() / limits.rates[2]);
    Some(match mode {
        ActionMode::Attitude => {
            let tilt = |k: usize| {
                let pid = &g.attitude[k];
                let demand = setpoint[k] + pid.kd * angle_rates[k] - pid.ki * att_integral[k];
                let offset = if pid.kp > 0.0 { demand / pid.kp } else { 0.0 };
                clip((mean_angles[k] + offset).to_radians() / limits.tilt)
            };
            [a0, tilt(0), tilt(1), a3]
        }
        _ => [
            a0,
            clip(setpoint[0].to_radians() / limits.rates[0]),
            clip(setpoint[1].to_radians() / limits.rates[1]),
            a3,
        ],
    })
}

/// An angle in degrees wrapped into [−180, 180].
fn wrap_degrees(a: f64) -> f64 {
    a - 360.0 * ((a + 180.0) / 360.0).floor()
}

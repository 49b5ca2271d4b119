//! Rate loop, attitude loop, allocation with saturation priority, and the plan → action
//! inverse used by the experts. (Implementation in progress: signatures are the contract.)

use nalgebra::{Matrix4, UnitQuaternion, Vector3};

use crate::model::{QuadParams, State, Thrust};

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
    /// the body's attitude (body FRD → world NED) and body rates (rad/s).
    pub fn thrust(
        &self,
        command: &RotorCommand,
        attitude: &UnitQuaternion<f64>,
        rates: &Vector3<f64>,
        memory: &mut LoopMemory,
    ) -> Thrust {
        let _ = (
            attitude,
            rates,
            memory,
            self.substep,
            &self.allocation_inverse,
        );
        match command {
            RotorCommand::Thrust(f) => *f,
            _ => todo!("inner loops"),
        }
    }
}

/// Rotor thrusts (N) that produce `collective` (N) and `moments` (N·m, body FRD) through
/// the allocation of `params`, saturated into [0, f_max] with priority roll/pitch, then
/// collective, then yaw.
pub fn allocate(params: &QuadParams, collective: f64, moments: &Vector3<f64>) -> Thrust {
    let _ = (params, collective, moments);
    todo!("allocation")
}

/// Rate command of the rate loop: commanded rates (rad/s) → rotor thrusts (N).
pub fn rates_to_thrust(
    fc: &FlightController,
    collective: f64,
    rates_cmd: &Vector3<f64>,
    rates: &Vector3<f64>,
    memory: &mut LoopMemory,
) -> Thrust {
    let _ = (fc, collective, rates_cmd, rates, memory);
    todo!("rate loop")
}

/// Attitude loop: roll, pitch (rad) and yaw rate (rad/s) commands at `attitude` → body-rate
/// command (rad/s).
pub fn attitude_to_rates(
    gains: &InnerLoopGains,
    roll: f64,
    pitch: f64,
    yaw_rate: f64,
    attitude: &UnitQuaternion<f64>,
) -> Vector3<f64> {
    let _ = (gains, roll, pitch, yaw_rate, attitude);
    todo!("attitude loop")
}

/// The normalized action in `mode` that makes the inner loop reproduce the planned rotor
/// thrusts `plan` (N) from `state`.
pub fn plan_to_action(
    mode: ActionMode,
    limits: &CommandLimits,
    fc: &FlightController,
    plan: &Thrust,
    state: &State,
) -> [f32; 4] {
    let _ = (mode, limits, fc, plan, state);
    todo!("plan to action")
}

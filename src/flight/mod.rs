//! The flight controller's inner loops, run inside the physics at every substep: the body-rate
//! loop (`action_mode="ctbr"`), the attitude loop on top of it (`action_mode="attitude"`),
//! and the moment allocation with saturation priority. Also the inverse used by the experts:
//! the command that makes the inner loop reproduce a planned set of rotor thrusts.
//!
//! Frames and units: body rates (p, q, r) in rad/s about the FRD body axes; attitude as the
//! body FRD → world NED rotation; collective thrust in N (along −z_body); rotor thrusts in N.

mod allocation;
mod command;
pub mod crazyflie;
mod firmware;
mod inner_loop;
mod inverse;
#[cfg(test)]
mod tests;

pub use allocation::allocate;
pub use command::{
    ActionMode, CommandLimits, InnerLoop, InnerLoopGains, LoopVariation, RotorCommand,
};
pub use crazyflie::{CrazyflieGains, CrazyflieLoop, CrazyflieMemory};
pub use firmware::{plan_to_firmware_action, FirmwareTracker};
pub use inner_loop::{
    action_to_command, attitude_to_rates, hover_action, rates_to_thrust, FlightController,
    LoopMemory,
};
pub use inverse::plan_to_action;

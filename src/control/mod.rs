//! Expert controllers of the thesis: linear MPC (ch. 3), SDRE (ch. 4), SDC-based NMPC
//! (ch. 5) and the NMPC + SDRE blend (ch. 6), behind one small [`Controller`] trait.
//!
//! Frames and units: states are the public 12-vector `[x y z φ θ ψ u v w p q r]` (NED world
//! position in m, ZYX Euler angles in rad, FRD body velocity in m/s and rates in rad/s);
//! actions are the four rotor thrusts in N, always finite and within [0, f_max].
//!
//! Every controller tracks the full 12-state reference in its heading frame
//! ([`ControlFrame`]) and, for a state outside its domain ([`in_domain`]: non-finite, or
//! |θ| ≥ [`DEFAULT_PITCH_GUARD`]) or when its solver fails or returns a non-finite result,
//! falls back to the saturated hover-LQR law (counted in [`Diagnostics`]). Every state
//! thus gives a finite action in [0, f_max].

pub mod actuator;
pub mod closed_loop;
mod controller;
pub mod defaults;
pub mod experts;
mod factory;
mod frame;
pub mod linalg;
pub mod name;
pub mod qp;
#[cfg(test)]
pub(crate) mod test_support;
#[cfg(test)]
mod tests;

pub use actuator::{Actuated, Actuators, MotorModel};
pub use closed_loop::{simulate, ClosedLoopResult};
pub use controller::{Controller, Diagnostics, SolveStatus, SolveTimes, SOLVE_TIME_CAPACITY};
pub use defaults::{default_weights, ControllerOptions, QpSolver, Weights, CONTROLLER_KEYWORDS};
pub use experts::fallback::{
    in_domain, input_weight_scale, saturate, saturate_with_priority, LqrFallback,
    DEFAULT_PITCH_GUARD,
};
pub use experts::mpc_core::build_qp;
pub use experts::{blended, kalman, mpc, nmpc, observed, sdre};
pub use experts::{Blended, KalmanFilter, LinearMpc, Observed, SdcNmpc, Sdre};
pub use factory::{make_controller, make_controller_for, CONTROLLER_NAMES};
pub use frame::{
    angle_error, reference_state, state_error, unwrap_angles, wrap_angle, wrap_angles,
    ControlFrame, DEFAULT_MAX_YAW_ERROR,
};
pub use linalg::{dare, dare_residual, expm, lqr, zoh, zoh_quadrotor};
pub use name::ControllerName;

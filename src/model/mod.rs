//! The quadrotor model: parameters, the public state, and the analytic 6-DoF dynamics.

pub mod dynamics;
pub mod params;
pub mod sdc;
pub mod state;

pub use dynamics::{derivative, rk4_integrate, rk4_step, rotor_wrench};
pub use params::{QuadParams, RotorLayout};
pub use state::{idx, State, Thrust};

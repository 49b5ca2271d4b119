//! The expert controllers: the linear MPC ([`mpc`]) and the SDC-NMPC ([`nmpc`]) on their
//! shared core (`mpc_core`: the QP's setup, references and solve), the SDRE ([`sdre`]), the
//! NMPC + SDRE blend ([`blended`]), the saturated hover-LQR fallback and the domain guard
//! ([`fallback`]), and the expert behind a Kalman observer ([`observed`], [`kalman`]).

pub mod blended;
pub mod fallback;
pub mod kalman;
pub mod mpc;
pub(in crate::control) mod mpc_core;
pub mod nmpc;
pub mod observed;
pub mod sdre;

pub use blended::Blended;
pub use kalman::KalmanFilter;
pub use mpc::LinearMpc;
pub use nmpc::SdcNmpc;
pub use observed::Observed;
pub use sdre::Sdre;

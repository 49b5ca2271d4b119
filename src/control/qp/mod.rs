//! The MPC quadratic program: its description and result ([`MpcQpSpec`], [`QpSolution`]),
//! the condensed QP of both MPCs ([`CondensedMpcQp`]), the exact active-set solve of its
//! box-constrained form, and the numerical solver behind the small [`QpBackend`] trait
//! (clarabel, [`ClarabelBackend`]).

mod active_set;
mod backend;
mod clarabel_backend;
mod condensed;
mod problem;

pub use backend::{BackendSolve, QpBackend};
pub use clarabel_backend::ClarabelBackend;
pub use condensed::CondensedMpcQp;
pub use problem::{MpcQpSpec, QpSolution};

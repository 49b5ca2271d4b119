//! The controllers' linear algebra: small fixed-size matrices ([`small`]), the matrix
//! exponential ([`expm`]) and zero-order-hold discretization ([`discretize`]), a blocked
//! dense Cholesky factorization ([`dense_cholesky`]), and the discrete algebraic Riccati
//! equation with the LQR gain ([`riccati`]; [`riccati_fixed`] on fixed-size arrays).

pub mod dense_cholesky;
pub mod discretize;
pub mod expm;
pub mod riccati;
pub mod riccati_fixed;
pub(crate) mod small;

pub use discretize::{zoh, zoh_quadrotor};
pub use expm::expm;
pub use riccati::{dare, dare_residual, lqr};

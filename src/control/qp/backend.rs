//! The interface between the condensed MPC QP and a numerical QP solver: the problems that
//! the exact shortcuts of [`super::CondensedMpcQp::solve`] (the unconstrained optimum, the
//! active-set solve) leave to it. [`super::ClarabelBackend`] is the one implementation.

use clarabel::solver::SolverStatus;
use nalgebra::DMatrix;

use super::problem::MpcQpSpec;
use crate::error::Result;

/// A solver's answer: the inputs z (u_0 … u_{M−1}, stacked), its status and iterations.
#[derive(Clone, Debug)]
pub struct BackendSolve {
    /// The solver's z.
    pub z: Vec<f64>,
    /// Its status (clarabel's).
    pub status: SolverStatus,
    /// Its iterations.
    pub iterations: u32,
}

/// A numerical solver of the MPC step's QP min ½ zᵀPz + qᵀz with P = 2H (H the condensed
/// Hessian, dense and symmetric) and q = 2f, subject to rows A z ≤ b.
///
/// The condensed QP calls [`QpBackend::solve_box`] for the input bounds alone and, when the
/// angles predicted from that answer break a limit, [`QpBackend::solve_with_rows`] with the
/// angle rows. A backend may keep state between solves (a factorization, a warm start): the
/// QP says when its Hessian changed and when to forget.
pub trait QpBackend {
    /// Sets the gap and feasibility tolerances; takes effect at the next solver build.
    fn set_tolerance(&mut self, tol: f64);
    /// The Hessian changed (a new prediction model); the next box solve must use it.
    fn hessian_changed(&mut self);
    /// Drops whatever was kept from earlier solves, so that the next solve starts as a new
    /// backend's would (at an episode's reset, and after a failed solve).
    fn reset(&mut self);
    /// Solves min zᵀHz + 2fᵀz (`q` = 2f) subject to `spec.lb` ≤ z ≤ `spec.ub` only.
    fn solve_box(&mut self, h: &DMatrix<f64>, q: &[f64], spec: &MpcQpSpec) -> Result<BackendSolve>;
    /// Solves the same cost subject to the dense rows `rows` z ≤ `b` (the box rows and the
    /// angle rows, built by the caller).
    fn solve_with_rows(
        &mut self,
        h: &DMatrix<f64>,
        q: &[f64],
        rows: &DMatrix<f64>,
        b: &[f64],
        spec: &MpcQpSpec,
    ) -> Result<BackendSolve>;
}

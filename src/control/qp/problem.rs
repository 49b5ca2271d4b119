//! The MPC quadratic program's description ([`MpcQpSpec`]) and the result of a solve
//! ([`QpSolution`]).

use clarabel::solver::SolverStatus;
use nalgebra::Vector4;

use crate::error::{Error, Result};

/// Dimensions, weights and bounds of an MPC quadratic program.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MpcQpSpec {
    /// Prediction horizon N, steps.
    pub n: usize,
    /// Control horizon M ≤ N, steps (inputs are held after M).
    pub m: usize,
    /// Diagonal state weights Q, state order.
    pub q: [f64; 12],
    /// Diagonal input-change weights R, per rotor.
    pub r: [f64; 4],
    /// Lower input bound, N (deviation from hover).
    pub lb: f64,
    /// Upper input bound, N (deviation from hover).
    pub ub: f64,
    /// Roll limit on predicted states, rad.
    pub phi_max: f64,
    /// Pitch limit on predicted states, rad.
    pub theta_max: f64,
    /// clarabel iteration limit.
    pub max_iter: u32,
}

impl MpcQpSpec {
    /// Refuses horizons other than N ≥ M ≥ 1.
    pub fn validate(&self) -> Result<()> {
        if self.m == 0 || self.n < self.m {
            return Err(Error::InvalidParameter(format!(
                "MPC horizons must satisfy N ≥ M ≥ 1, got N = {}, M = {}",
                self.n, self.m
            )));
        }
        Ok(())
    }
}

/// Result of one QP solve.
#[derive(Clone, Debug)]
pub struct QpSolution {
    /// Optimal inputs u_0 … u_{M−1} (deviation from hover, N per rotor).
    pub inputs: Vec<Vector4<f64>>,
    /// Optimal cost J (the full cost including its constant part).
    pub cost: f64,
    /// clarabel's interior-point iterations (summed over both solves if the angle rows were
    /// needed); 0 when clarabel did not run.
    pub iterations: u32,
    /// Active-set iterations (reduced Cholesky solves) of the box-constrained solve; 0 when
    /// it did not run.
    pub active_set_iterations: u32,
    /// clarabel's status of the final solve.
    pub status: SolverStatus,
    /// Whether the angle-constrained QP had to be solved.
    pub used_angle_rows: bool,
}

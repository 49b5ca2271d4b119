//! clarabel (an interior-point solver) behind [`QpBackend`]: the box-only QP's solver is
//! built once and updated in place (`update_P`, `update_q`, `update_b`), the QP with the
//! angle rows is built for each solve that needs it.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSolver, IPSolver, NonnegativeConeT, SupportedConeT,
};
use nalgebra::DMatrix;

use super::backend::{BackendSolve, QpBackend};
use super::problem::MpcQpSpec;
use crate::error::{Error, Result};

/// The clarabel backend (the default): see the module docs.
pub struct ClarabelBackend {
    tol: f64,
    /// The box-only QP's solver, reused from one solve to the next.
    solver: Option<DefaultSolver<f64>>,
    /// P's upper triangle, column by column.
    p_values: Vec<f64>,
    /// Whether the Hessian changed since `solver` was given it.
    p_dirty: bool,
    /// Jacobi scaling of the box-only QP handed to clarabel: z = diag(d) y with
    /// d_i = 1/√H_ii, so that its Hessian has a unit diagonal (clarabel's own
    /// equilibration is off for it).
    jacobi: Vec<f64>,
}

impl Default for ClarabelBackend {
    fn default() -> Self {
        Self {
            tol: 1e-8,
            solver: None,
            p_values: Vec::new(),
            p_dirty: true,
            jacobi: Vec::new(),
        }
    }
}

fn settings(max_iter: u32, tol: f64) -> DefaultSettings<f64> {
    DefaultSettings {
        verbose: false,
        presolve_enable: false,
        input_sparse_dropzeros: false,
        max_iter,
        tol_gap_abs: tol,
        tol_gap_rel: tol,
        tol_feas: tol,
        ..DefaultSettings::default()
    }
}

/// Column pointers and row indices of the upper triangle of a dense n × n matrix in CSC
/// order (column j holds rows 0..=j).
fn upper_pattern(n: usize) -> (Vec<usize>, Vec<usize>) {
    let mut colptr = Vec::with_capacity(n + 1);
    let mut rowval = Vec::with_capacity(n * (n + 1) / 2);
    colptr.push(0);
    for j in 0..n {
        rowval.extend(0..=j);
        colptr.push(rowval.len());
    }
    (colptr, rowval)
}

/// Upper triangle of a dense symmetric matrix in CSC order, scaled by `scale`.
fn upper_csc(h: &DMatrix<f64>, scale: f64) -> CscMatrix<f64> {
    let n = h.nrows();
    let (colptr, rowval) = upper_pattern(n);
    let nzval = (0..n)
        .flat_map(|j| (0..=j).map(move |i| (i, j)))
        .map(|(i, j)| scale * h[(i, j)])
        .collect();
    CscMatrix::new(n, n, colptr, rowval, nzval)
}

impl ClarabelBackend {
    /// Brings the box-only QP's clarabel solver up to date with H: builds it on first use
    /// (or after a failed solve), otherwise hands it a changed Hessian (the NMPC's model
    /// update). It solves, in y = z / d (the `jacobi` scaling), min y'Py/2 + q'y
    /// with P = 2 D H D and lb/d ≤ y ≤ ub/d as 2·4M rows; the caller sets q = 2 D f.
    fn ensure_solver(&mut self, h: &DMatrix<f64>, spec: &MpcQpSpec) -> Result<()> {
        if self.solver.is_some() && !self.p_dirty {
            return Ok(());
        }
        let nz = 4 * spec.m;
        self.jacobi.resize(nz, 1.0);
        for (i, d) in self.jacobi.iter_mut().enumerate() {
            *d = 1.0 / h[(i, i)].sqrt();
        }
        self.p_values.clear();
        for j in 0..nz {
            for i in 0..=j {
                self.p_values
                    .push(2.0 * self.jacobi[i] * h[(i, j)] * self.jacobi[j]);
            }
        }
        let mut b: Vec<f64> = self.jacobi.iter().map(|d| spec.ub / d).collect();
        b.extend(self.jacobi.iter().map(|d| -spec.lb / d));
        self.p_dirty = false;
        if let Some(solver) = self.solver.as_mut() {
            solver
                .update_P(&self.p_values)
                .map_err(|e| Error::Numerical(format!("clarabel update_P failed: {e}")))?;
            solver
                .update_b(&b)
                .map_err(|e| Error::Numerical(format!("clarabel update_b failed: {e}")))?;
            return Ok(());
        }
        let (colptr, rowval) = upper_pattern(nz);
        let p = CscMatrix::new(nz, nz, colptr, rowval, self.p_values.clone());
        let mut colptr = Vec::with_capacity(nz + 1);
        let mut rowval = Vec::with_capacity(2 * nz);
        let mut nzval = Vec::with_capacity(2 * nz);
        colptr.push(0);
        for j in 0..nz {
            rowval.push(j);
            nzval.push(1.0);
            rowval.push(nz + j);
            nzval.push(-1.0);
            colptr.push(rowval.len());
        }
        let a = CscMatrix::new(2 * nz, nz, colptr, rowval, nzval);
        let cones: [SupportedConeT<f64>; 1] = [NonnegativeConeT(2 * nz)];
        let settings = DefaultSettings {
            equilibrate_enable: false,
            ..settings(spec.max_iter, self.tol)
        };
        let solver = DefaultSolver::new(&p, &vec![0.0; nz], &a, &b, &cones, settings)
            .map_err(|e| Error::Numerical(format!("clarabel setup failed: {e}")))?;
        self.solver = Some(solver);
        Ok(())
    }
}

impl QpBackend for ClarabelBackend {
    fn set_tolerance(&mut self, tol: f64) {
        self.tol = tol;
        self.solver = None;
    }

    fn hessian_changed(&mut self) {
        self.p_dirty = true;
    }

    fn reset(&mut self) {
        self.solver = None;
    }

    fn solve_box(&mut self, h: &DMatrix<f64>, q: &[f64], spec: &MpcQpSpec) -> Result<BackendSolve> {
        self.ensure_solver(h, spec)?;
        let solver = self.solver.as_mut().expect("solver built above");
        let q_scaled: Vec<f64> = q.iter().zip(&self.jacobi).map(|(q, d)| q * d).collect();
        solver
            .update_q(&q_scaled)
            .map_err(|e| Error::Numerical(format!("clarabel update_q failed: {e}")))?;
        solver.solve();
        Ok(BackendSolve {
            z: solver
                .solution
                .x
                .iter()
                .zip(&self.jacobi)
                .map(|(y, d)| y * d)
                .collect(),
            status: solver.solution.status,
            iterations: solver.solution.iterations,
        })
    }

    fn solve_with_rows(
        &mut self,
        h: &DMatrix<f64>,
        q: &[f64],
        rows: &DMatrix<f64>,
        b: &[f64],
        spec: &MpcQpSpec,
    ) -> Result<BackendSolve> {
        let (m, nz) = rows.shape();
        let mut colptr = vec![0];
        let mut rowval = Vec::new();
        let mut nzval = Vec::new();
        for j in 0..nz {
            for i in 0..m {
                let v = rows[(i, j)];
                if v != 0.0 {
                    rowval.push(i);
                    nzval.push(v);
                }
            }
            colptr.push(rowval.len());
        }
        let a = CscMatrix::new(m, nz, colptr, rowval, nzval);
        let p = upper_csc(h, 2.0);
        let cones: [SupportedConeT<f64>; 1] = [NonnegativeConeT(m)];
        let mut solver =
            DefaultSolver::new(&p, q, &a, b, &cones, settings(spec.max_iter, self.tol))
                .map_err(|e| Error::Numerical(format!("clarabel setup failed: {e}")))?;
        solver.solve();
        Ok(BackendSolve {
            z: solver.solution.x.clone(),
            status: solver.solution.status,
            iterations: solver.solution.iterations,
        })
    }
}

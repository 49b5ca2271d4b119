//! Sparse (non-condensed) form of the same MPC QP as [`super::qp`].
//!
//! Variables z = [e_1 … e_N, u_0 … u_{M−1}] (12N + 4M), with e_k = x_k − r_k the predicted
//! state's error to its reference. Equalities (zero cone): e_1 − B u_0 = A x_0 − r_1 and
//! e_{k+1} − A e_k − B u_{min(k, M−1)} = A r_k − r_{k+1} for k = 1 … N−1 (the model
//! x_{k+1} = A x_k + B u_k written for the errors). Inequalities (nonnegative cone):
//! lb ≤ u_i ≤ ub and |φ_k| ≤ φ_max, |θ_k| ≤ θ_max as simple bounds on the errors, shifted
//! by the reference's angles. The cost is block diagonal (Q per stage, R̄ on the inputs)
//! and has no state constant. In the absolute states x_k the cost would carry the
//! constant Σ‖r_k‖²_Q and a linear term −2 Q r_k that grow with the distance from the
//! origin, and clarabel's relative gap tolerance, measured against them, would leave the
//! inputs less accurate the farther the quadrotor is from the origin (2.4e-5 N in u0 on
//! the moving reference at 1.2 m with position weight 1000); in errors it is the same
//! anywhere. The constraint matrix keeps dense A and B blocks (explicit zeros included)
//! so that a new model is written in place with `update_A`; a new state or reference only
//! changes `b` and `q`.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSolver, IPSolver, NonnegativeConeT, SupportedConeT, ZeroConeT,
};
use nalgebra::Vector4;

use super::qp::{MpcQpSpec, QpSolution};
use crate::error::{Error, Result};
use crate::model::sdc::{Mat12, Mat12x4};
use crate::model::{idx, State};

/// The sparse MPC QP with a reusable clarabel solver.
pub struct SparseMpcQp {
    /// Dimensions, weights and bounds.
    spec: MpcQpSpec,
    tol: f64,
    a: Mat12,
    b: Mat12x4,
    solver: Option<DefaultSolver<f64>>,
    a_values: Vec<f64>,
    model_dirty: bool,
}

impl SparseMpcQp {
    /// Creates the QP described by `spec`, as [`super::qp::CondensedMpcQp::new`].
    pub fn new(spec: MpcQpSpec) -> Result<Self> {
        spec.validate()?;
        Ok(Self {
            spec,
            tol: 1e-8,
            a: Mat12::zeros(),
            b: Mat12x4::zeros(),
            solver: None,
            a_values: Vec::new(),
            model_dirty: true,
        })
    }

    /// Sets the gap and feasibility tolerances (rebuilds the solver at the next solve).
    pub fn set_tolerance(&mut self, tol: f64) {
        self.tol = tol;
        self.solver = None;
    }

    /// Prediction horizon N.
    pub fn horizon(&self) -> usize {
        self.spec.n
    }

    /// Sets the discrete model x⁺ = A x + B u.
    pub fn set_model(&mut self, a: &Mat12, b: &Mat12x4) {
        self.a = *a;
        self.b = *b;
        self.model_dirty = true;
    }

    fn nx(&self) -> usize {
        12 * self.spec.n
    }

    /// Column-major constraint matrix: equality rows, then input bounds, then angles (the
    /// same for absolute states and for errors).
    fn build_a(&self) -> CscMatrix<f64> {
        let (n, m) = (self.spec.n, self.spec.m);
        let nx = self.nx();
        let nz = nx + 4 * m;
        let n_eq = 12 * n;
        let n_u = 8 * m;
        let rows = n_eq + n_u + 4 * n;
        let mut colptr = Vec::with_capacity(nz + 1);
        let mut rowval = Vec::new();
        let mut nzval = Vec::new();
        colptr.push(0);
        // State (error) columns e_{k+1}, k = 0..N−1: +I in equality block k, −A in block k+1.
        for k in 0..n {
            for s in 0..12 {
                rowval.push(12 * k + s);
                nzval.push(1.0);
                if k + 1 < n {
                    for i in 0..12 {
                        rowval.push(12 * (k + 1) + i);
                        nzval.push(-self.a[(i, s)]);
                    }
                }
                if s == idx::PHI || s == idx::THETA {
                    let a_i = if s == idx::PHI { 0 } else { 1 };
                    let r0 = n_eq + n_u + 4 * k + 2 * a_i;
                    rowval.push(r0);
                    nzval.push(1.0);
                    rowval.push(r0 + 1);
                    nzval.push(-1.0);
                }
                colptr.push(rowval.len());
            }
        }
        // Input columns u_j: −B in equality blocks k with min(k, M−1) = j; bounds.
        for j in 0..m {
            let ks: Vec<usize> = if j + 1 < m { vec![j] } else { (j..n).collect() };
            for c in 0..4 {
                for &k in &ks {
                    for i in 0..12 {
                        rowval.push(12 * k + i);
                        nzval.push(-self.b[(i, c)]);
                    }
                }
                rowval.push(n_eq + 4 * j + c);
                nzval.push(1.0);
                rowval.push(n_eq + 4 * m + 4 * j + c);
                nzval.push(-1.0);
                colptr.push(rowval.len());
            }
        }
        CscMatrix::new(rows, nz, colptr, rowval, nzval)
    }

    fn build_p(&self) -> CscMatrix<f64> {
        let (n, m) = (self.spec.n, self.spec.m);
        let nx = self.nx();
        let nz = nx + 4 * m;
        let mut colptr = vec![0];
        let mut rowval = Vec::new();
        let mut nzval = Vec::new();
        for k in 0..n {
            for s in 0..12 {
                rowval.push(12 * k + s);
                nzval.push(2.0 * self.spec.q[s]);
                colptr.push(rowval.len());
            }
        }
        for j in 0..m {
            for c in 0..4 {
                let col = nx + 4 * j + c;
                if j > 0 {
                    rowval.push(col - 4);
                    nzval.push(-2.0 * self.spec.r[c]);
                }
                rowval.push(col);
                nzval.push(2.0 * self.spec.r[c] * if j + 1 < m { 2.0 } else { 1.0 });
                colptr.push(rowval.len());
            }
        }
        let _ = nz;
        CscMatrix::new(nz, nz, colptr, rowval, nzval)
    }

    /// Solves from `x0` with previous input `u_prev` and references `refs[k−1]` for x_k.
    pub fn solve(
        &mut self,
        x0: &State,
        u_prev: &Vector4<f64>,
        refs: &[State],
    ) -> Result<QpSolution> {
        let (n, m) = (self.spec.n, self.spec.m);
        if refs.len() < n {
            return Err(Error::InvalidParameter(format!(
                "MPC needs {n} reference states, got {}",
                refs.len()
            )));
        }
        let nx = self.nx();
        let mut q = vec![0.0; nx + 4 * m];
        let mut c = 0.0;
        for cc in 0..4 {
            q[nx + cc] = -2.0 * self.spec.r[cc] * u_prev[cc];
            c += self.spec.r[cc] * u_prev[cc] * u_prev[cc];
        }
        let n_eq = 12 * n;
        let mut b = vec![0.0; n_eq + 8 * m + 4 * n];
        let first = self.a * x0 - refs[0];
        b[..12].copy_from_slice(first.as_slice());
        for k in 1..n {
            let rhs = self.a * refs[k - 1] - refs[k];
            b[12 * k..12 * (k + 1)].copy_from_slice(rhs.as_slice());
        }
        for i in 0..4 * m {
            b[n_eq + i] = self.spec.ub;
            b[n_eq + 4 * m + i] = -self.spec.lb;
        }
        for (k, r) in refs.iter().enumerate().take(n) {
            let r0 = n_eq + 8 * m + 4 * k;
            let (phi, theta) = (r[idx::PHI], r[idx::THETA]);
            b[r0] = self.spec.phi_max - phi;
            b[r0 + 1] = self.spec.phi_max + phi;
            b[r0 + 2] = self.spec.theta_max - theta;
            b[r0 + 3] = self.spec.theta_max + theta;
        }
        if self.solver.is_none() {
            let p = self.build_p();
            let a = self.build_a();
            let cones: [SupportedConeT<f64>; 2] =
                [ZeroConeT(n_eq), NonnegativeConeT(8 * m + 4 * n)];
            let settings = DefaultSettings {
                verbose: false,
                presolve_enable: false,
                input_sparse_dropzeros: false,
                max_iter: self.spec.max_iter,
                tol_gap_abs: self.tol,
                tol_gap_rel: self.tol,
                tol_feas: self.tol,
                ..DefaultSettings::default()
            };
            let solver = DefaultSolver::new(&p, &q, &a, &b, &cones, settings)
                .map_err(|e| Error::Numerical(format!("clarabel setup failed: {e}")))?;
            self.a_values = a.nzval;
            self.solver = Some(solver);
            self.model_dirty = false;
        }
        if self.model_dirty {
            let a = self.build_a();
            self.a_values.copy_from_slice(&a.nzval);
            let solver = self.solver.as_mut().expect("built above");
            solver
                .update_A(&self.a_values)
                .map_err(|e| Error::Numerical(format!("clarabel update_A failed: {e}")))?;
            self.model_dirty = false;
        }
        let solver = self.solver.as_mut().expect("built above");
        solver
            .update_q(&q)
            .map_err(|e| Error::Numerical(format!("clarabel update_q failed: {e}")))?;
        solver
            .update_b(&b)
            .map_err(|e| Error::Numerical(format!("clarabel update_b failed: {e}")))?;
        solver.solve();
        let z = &solver.solution.x;
        let inputs = (0..m)
            .map(|j| {
                Vector4::new(
                    z[nx + 4 * j],
                    z[nx + 4 * j + 1],
                    z[nx + 4 * j + 2],
                    z[nx + 4 * j + 3],
                )
            })
            .collect();
        Ok(QpSolution {
            inputs,
            cost: solver.solution.obj_val + c,
            iterations: solver.solution.iterations,
            active_set_iterations: 0,
            status: solver.solution.status,
            used_angle_rows: true,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::test_support::{
        fixture_cost, fixture_matrix, mpc_fixture, mpc_fixture_spec, mpc_moving_fixture, qp_case,
    };

    /// Solves every case of `fx` with the sparse QP: u0 to 1e-6 N and J (clarabel's
    /// objective plus the constant, and the fixture's cost of our inputs) to 1e-7 relative.
    fn check_fixture(fx: &serde_json::Value, cases: &[&str]) {
        let adm = fixture_matrix(&fx["Ad"]);
        let bdm = fixture_matrix(&fx["Bd"]);
        let ad = Mat12::from_fn(|i, j| adm[(i, j)]);
        let bd = Mat12x4::from_fn(|i, j| bdm[(i, j)]);
        let mut qp = SparseMpcQp::new(mpc_fixture_spec(fx)).unwrap();
        qp.set_model(&ad, &bd);
        for case in cases {
            let c = qp_case(fx, case);
            let t0 = std::time::Instant::now();
            let sol = qp.solve(&c.x0, &c.u_prev, &c.refs).unwrap();
            let dt = t0.elapsed();
            assert_eq!(sol.status, clarabel::solver::SolverStatus::Solved, "{case}");
            for i in 0..4 {
                assert!(
                    (sol.inputs[0][i] - c.u0[i]).abs() < 1e-6,
                    "{case} u0[{i}]: {} vs {}",
                    sol.inputs[0][i],
                    c.u0[i]
                );
            }
            assert!(
                (sol.cost - c.j).abs() < 1e-7 * c.j,
                "{case} J {} vs {}",
                sol.cost,
                c.j
            );
            let j = fixture_cost(fx, &c, &sol.inputs);
            assert!(
                (j - c.j).abs() < 1e-7 * c.j,
                "{case} J of inputs {j} vs {}",
                c.j
            );
            println!(
                "sparse {case}: {:.3} ms, {} iterations",
                dt.as_secs_f64() * 1e3,
                sol.iterations
            );
        }
    }

    #[test]
    fn sparse_form_reproduces_the_reference_qp() {
        check_fixture(&mpc_fixture(), &["step1", "step3"]);
    }

    #[test]
    fn sparse_form_reproduces_the_moving_reference_qp() {
        check_fixture(&mpc_moving_fixture(), &["moving", "moving_free"]);
    }
}

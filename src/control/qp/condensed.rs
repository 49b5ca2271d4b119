//! The condensed linear-MPC quadratic program (thesis eqs. 3.5–3.16, 3.18–3.23), shared
//! by the linear MPC (hover model) and the SDC-NMPC (A(x), B(x)).
//!
//! Prediction with a time-invariant discrete model over N steps and M control moves:
//! x_k = A^k x_0 + Σ_{j<k} A^{k−1−j} B u_{min(j, M−1)} (inputs held after M). With
//! G_m = A^m B and S_m = Σ_{l≤m} G_l, x_k = A^k x_0 + Σ_i Γ_{k,i} u_i with
//! Γ_{k,i} = G_{k−1−i} (i < M−1, i < k) and Γ_{k,M−1} = S_{k−M} (k ≥ M).
//!
//! Cost (eqs. 3.10–3.13, without the ½): J = Σ_{k=1..N} ‖x_k − r_k‖²_Q +
//! Σ_{j=0..M−1} ‖u_j − u_{j−1}‖²_R with u_{−1} = u_prev. The decision variables are the
//! inputs u_0 … u_{M−1} themselves (not the moves Δu); the problem is the same as the
//! thesis's Δu form but the rotor bounds become simple boxes. J = z'Hz + 2 f'z + c.
//!
//! The Hessian H = Σ_k Γ_k' Q Γ_k + R̄ exploits the block-Toeplitz structure: for
//! i ≤ j < M−1, H_ij = Σ_{m=0}^{N−1−j} G_{m+j−i}' Q G_m, which costs O(N M) 4×4 products
//! instead of the O(N M²) of a dense Γ'QΓ. The held column H_{i,M−1} and the linear term f
//! come from backward adjoint recursions (Λ_l = Q S_{l−M} + A' Λ_{l+1}, λ_l = Q e_l +
//! A' λ_{l+1}, then B' Λ, B' λ), O(N) 12×12 products instead of O(N M) 4×12 ones.
//!
//! Constraints: lb ≤ u_i ≤ ub on every input (the held ones equal u_{M−1}), and
//! |φ_k| ≤ φ_max, |θ_k| ≤ θ_max on every predicted state. The angle rows are added lazily:
//! the box-only QP is solved first (by the [`QpBackend`]; clarabel's solver is built once
//! and updated in place); only if its predicted angles break a limit is the full QP with
//! the 4N output rows built and solved. Both give the same optimum when the angle
//! limits are inactive, so this is exact.
//!
//! Before clarabel, two exact shortcuts: the unconstrained minimizer −H⁻¹f is returned when
//! it meets every bound (on by default), and, when enabled
//! ([`CondensedMpcQp::set_active_set`], the controllers' `qp_solver="active_set"`), the
//! box-constrained QP is solved by active sets, starting from the bounds the unconstrained
//! minimizer violates and ending only on a point whose KKT conditions it has checked.
//! Otherwise clarabel solves every QP whose unconstrained minimizer breaks a bound; it also
//! runs when the active-set solve does not certify an optimum within its iteration limit,
//! and when the angle rows are needed.

use clarabel::solver::SolverStatus;
use nalgebra::{DMatrix, DVector, SMatrix, SVector, Vector4};

use super::active_set::BoxQp;
use super::backend::{BackendSolve, QpBackend};
use super::clarabel_backend::ClarabelBackend;
use super::problem::{MpcQpSpec, QpSolution};
use crate::control::linalg::dense_cholesky::DenseCholesky;
use crate::control::linalg::small::{self, from_smatrix, Mat};
use crate::error::{Error, Result};
use crate::model::{idx, State};
use crate::simd::with_avx2;

type Mat4 = SMatrix<f64, 4, 4>;

/// The condensed MPC problem with its model-dependent blocks and a reusable solver, for a
/// prediction model of `NX` states: the 12 of the public state (the default), or 16 with
/// the rotor thrusts of a lagging motor model (`control::actuator`). The cost weighs the
/// first 12 states against the reference (`MpcQpSpec::q`); further states have no weight
/// and no reference.
pub struct CondensedMpcQp<const NX: usize = 12, B: QpBackend = ClarabelBackend> {
    /// Dimensions, weights and bounds.
    spec: MpcQpSpec,
    /// Diagonal state weights: `spec.q`, then 0 for the states beyond the 12.
    qd: SVector<f64, NX>,
    a: SMatrix<f64, NX, NX>,
    b: SMatrix<f64, NX, 4>,
    g: Vec<SMatrix<f64, NX, 4>>,
    s: Vec<SMatrix<f64, NX, 4>>,
    h: DMatrix<f64>,
    /// The numerical solver of what the exact shortcuts leave.
    backend: B,
    free: Vec<SVector<f64, NX>>,
    shortcut: bool,
    active_set: bool,
    /// The Cholesky factor of H; `chol_valid`: None while H changed since it was computed,
    /// else whether H had one.
    chol: DenseCholesky,
    chol_valid: Option<bool>,
}

/// diag(q) x for a diagonal weight `q`.
fn qd_times<const NX: usize>(q: &SVector<f64, NX>, x: &SMatrix<f64, NX, 4>) -> SMatrix<f64, NX, 4> {
    SMatrix::<f64, NX, 4>::from_fn(|r, c| q[r] * x[(r, c)])
}

/// xᵀ diag(q) (4 × NX) for a diagonal state weight `q`.
fn q_weighted_transpose<const NX: usize>(
    q: &SVector<f64, NX>,
    x: &SMatrix<f64, NX, 4>,
) -> SMatrix<f64, 4, NX> {
    let mut t = x.transpose();
    for c in 0..NX {
        let w = q[c];
        for rr in 0..4 {
            t[(rr, c)] *= w;
        }
    }
    t
}

/// Adds the 4 × 4 block `blk` at block (i, j) of the Hessian `h` and, off the diagonal,
/// its transpose at block (j, i).
fn add_block(h: &mut DMatrix<f64>, i: usize, j: usize, blk: &Mat4) {
    for rr in 0..4 {
        for cc in 0..4 {
            h[(4 * i + rr, 4 * j + cc)] += blk[(rr, cc)];
            if i != j {
                h[(4 * j + cc, 4 * i + rr)] += blk[(rr, cc)];
            }
        }
    }
}

with_avx2!(
    /// `g[k]` = A^k B and `sums[k]` = Σ_{l ≤ k} A^l B, k < N (the slices' length).
    input_responses<const NX: usize> => input_responses_at(a: &Mat<NX, NX>, b: &Mat<NX, 4>, g: &mut [SMatrix<f64, NX, 4>], sums: &mut [SMatrix<f64, NX, 4>])
);

#[inline(always)]
fn input_responses_at<const NX: usize>(
    a: &Mat<NX, NX>,
    b: &Mat<NX, 4>,
    g: &mut [SMatrix<f64, NX, 4>],
    sums: &mut [SMatrix<f64, NX, 4>],
) {
    let mut power = *b;
    let mut sum = *b;
    for (k, (g, s)) in g.iter_mut().zip(sums.iter_mut()).enumerate() {
        if k > 0 {
            power = small::mul(a, &power);
            sum = small::add(&sum, &power);
        }
        g.data.0 = power;
        s.data.0 = sum;
    }
}

with_avx2!(
    /// `prefix[l]` = Σ_{l' ≤ l} `gq[l']` `g[l']` (appended), the prefix sums of the Hessian's
    /// 4 × 4 blocks G_{l'+d}ᵀ Q G_{l'} along one block diagonal d (`gq` = the Gᵀ Q from d on).
    block_prefix_sums<const NX: usize> => block_prefix_sums_at(gq: &[Mat<4, NX>], g: &[SMatrix<f64, NX, 4>], prefix: &mut Vec<Mat<4, 4>>)
);

#[inline(always)]
fn block_prefix_sums_at<const NX: usize>(
    gq: &[Mat<4, NX>],
    g: &[SMatrix<f64, NX, 4>],
    prefix: &mut Vec<Mat<4, 4>>,
) {
    let mut acc = [[0.0; 4]; 4];
    for (a, b) in gq.iter().zip(g) {
        acc = small::add(&acc, &small::mul(a, &b.data.0));
        prefix.push(acc);
    }
}

impl<const NX: usize> CondensedMpcQp<NX> {
    /// Creates the QP described by `spec` (for a model of at least the 12 public states),
    /// solved by clarabel where the exact shortcuts do not serve.
    pub fn new(spec: MpcQpSpec) -> Result<Self> {
        Self::with_backend(spec, ClarabelBackend::default())
    }
}

impl<const NX: usize, B: QpBackend> CondensedMpcQp<NX, B> {
    /// Creates the QP described by `spec` with the numerical solver `backend`.
    pub fn with_backend(spec: MpcQpSpec, backend: B) -> Result<Self> {
        spec.validate()?;
        if NX < 12 {
            return Err(Error::InvalidParameter(format!(
                "MPC model needs at least the 12 public states, got {NX}"
            )));
        }
        let (n, m) = (spec.n, spec.m);
        Ok(Self {
            spec,
            qd: SVector::<f64, NX>::from_fn(|i, _| if i < 12 { spec.q[i] } else { 0.0 }),
            a: SMatrix::zeros(),
            b: SMatrix::zeros(),
            g: vec![SMatrix::zeros(); n],
            s: vec![SMatrix::zeros(); n],
            h: DMatrix::zeros(4 * m, 4 * m),
            backend,
            free: vec![SVector::zeros(); n + 1],
            shortcut: true,
            active_set: false,
            chol: DenseCholesky::zeros(4 * m),
            chol_valid: None,
        })
    }

    /// Sets clarabel's gap and feasibility tolerances (default 1e-8); takes effect when the
    /// solver is (re)built, so call it before the first solve.
    pub fn set_tolerance(&mut self, tol: f64) {
        self.backend.set_tolerance(tol);
    }

    /// Enables (default) or disables the unconstrained-first shortcut: the minimizer
    /// z* = −H⁻¹ f of the cost alone (a Cholesky solve) is computed first, and if it
    /// satisfies every input and angle bound it is returned as is — it then satisfies the
    /// KKT conditions of the constrained QP with zero multipliers, so it is the exact
    /// optimum. clarabel is called only when a bound would be violated. Disabled, clarabel
    /// solves every step.
    pub fn set_shortcut(&mut self, on: bool) {
        self.shortcut = on;
    }

    /// Enables or disables (default) the active-set solve of the box-constrained QP, used
    /// with the shortcut on when the unconstrained minimizer breaks a thrust bound: block
    /// principal pivoting on the KKT conditions from the bounds the unconstrained minimizer
    /// violates (see [`BoxQp`]). It returns only a point that meets the KKT conditions
    /// (bounds exactly, zero gradient on the free inputs and a gradient that pushes each
    /// held input onto its bound, both to 1e-10 of the problem's scale), which for the
    /// strictly convex QP is its unique optimum. Without one within [`PIVOT_MAX_ITER`]
    /// iterations clarabel solves the QP, as it does every such QP when this is disabled.
    pub fn set_active_set(&mut self, on: bool) {
        self.active_set = on;
    }

    /// Prediction horizon N.
    pub fn horizon(&self) -> usize {
        self.spec.n
    }

    /// Drops the reused clarabel solver; the next constrained solve builds it afresh. A
    /// reused solver keeps internal state from one solve to the next (its results then
    /// differ in the last bits from a fresh one's), so a controller calls this at reset to
    /// start every episode exactly as a new one, and after a failed solve so that a
    /// numerical failure is not carried on.
    pub fn reset_solver(&mut self) {
        self.backend.reset();
    }

    /// Sets the discrete prediction model x⁺ = A x + B u and rebuilds the Hessian.
    pub fn set_model(&mut self, a: &SMatrix<f64, NX, NX>, b: &SMatrix<f64, NX, 4>) {
        self.a = *a;
        self.b = *b;
        input_responses(&from_smatrix(a), &from_smatrix(b), &mut self.g, &mut self.s);
        let gq: Vec<Mat<4, NX>> = self
            .g
            .iter()
            .map(|g| from_smatrix(&q_weighted_transpose(&self.qd, g)))
            .collect();
        self.h.as_mut_slice().fill(0.0);
        self.add_free_move_blocks(&gq);
        self.add_held_column();
        self.add_input_weights();
        self.backend.hessian_changed();
        self.chol_valid = None;
    }

    /// Adds the free-move blocks H_ij, i ≤ j < M−1, of the Hessian (and their mirrors) from
    /// the input responses G_l and `gq` = G_lᵀ Q.
    fn add_free_move_blocks(&mut self, gq: &[Mat<4, NX>]) {
        let n = self.spec.n;
        let m = self.spec.m;
        let mut prefix = Vec::with_capacity(n);
        for d in 0..m.saturating_sub(1) {
            // prefix[L] = Σ_{l=0}^{L} G_{l+d}' Q G_l, needed for L = N−1−j, j = d..M−2.
            prefix.clear();
            block_prefix_sums(&gq[d..], &self.g[..n - d], &mut prefix);
            for j in d..m - 1 {
                let i = j - d;
                // H_ij with i ≤ j: Σ_{mm=0}^{N−1−j} G_{mm+d}' Q G_mm, i is the earlier move.
                let blk = small::to_smatrix(&prefix[n - 1 - j]);
                add_block(&mut self.h, i, j, &blk);
            }
        }
    }

    /// Adds the held column j = M−1 of the Hessian (and its mirror row):
    /// H_{i,M−1} = Σ_{k=M}^{N} G_{k−1−i}' Q S_{k−M} = B' Λ_{i+1} with the adjoint
    /// Λ_l = [l ≥ M] Q S_{l−M} + A' Λ_{l+1}, Λ_{N+1} = 0.
    fn add_held_column(&mut self) {
        let n = self.spec.n;
        let m = self.spec.m;
        let j = m - 1;
        let at = self.a.transpose();
        let mut lambda = SMatrix::<f64, NX, 4>::zeros();
        for l in (1..=n).rev() {
            lambda = at * lambda;
            if l >= m {
                lambda += qd_times(&self.qd, &self.s[l - m]);
            }
            if l <= j {
                add_block(&mut self.h, l - 1, j, &(self.b.transpose() * lambda));
            }
        }
        let mut acc = Mat4::zeros();
        for k in m..=n {
            acc += q_weighted_transpose(&self.qd, &self.s[k - m]) * self.s[k - m];
        }
        add_block(&mut self.h, j, j, &acc);
    }

    /// Adds R̄ (eq. 3.13), the input-move weights (1/N²), to the Hessian.
    fn add_input_weights(&mut self) {
        let m = self.spec.m;
        let h = &mut self.h;
        for jj in 0..m {
            for c in 0..4 {
                let w = self.spec.r[c];
                h[(4 * jj + c, 4 * jj + c)] += if jj + 1 < m { 2.0 * w } else { w };
                if jj + 1 < m {
                    h[(4 * jj + c, 4 * (jj + 1) + c)] -= w;
                    h[(4 * (jj + 1) + c, 4 * jj + c)] -= w;
                }
            }
        }
    }

    /// The dense Hessian H of J = z'Hz + 2 f'z + c (for tests).
    pub fn hessian(&self) -> &DMatrix<f64> {
        &self.h
    }

    fn linear_term(
        &mut self,
        x0: &SVector<f64, NX>,
        u_prev: &Vector4<f64>,
        refs: &[State],
    ) -> (DVector<f64>, f64) {
        let n = self.spec.n;
        let m = self.spec.m;
        let mut xk = *x0;
        let mut c = 0.0;
        for k in 1..=n {
            xk = self.a * xk;
            // The states beyond the 12 have no reference (and no weight).
            let mut e = xk;
            for (ei, ri) in e.iter_mut().zip(refs[k - 1].iter()) {
                *ei -= ri;
            }
            self.free[k] = e;
            for s in 0..NX {
                c += self.qd[s] * e[s] * e[s];
            }
        }
        // f_i = Σ_{k>i} G_{k−1−i}' Q e_k = B' λ_{i+1} (i < M−1) and f_{M−1} = Σ_{k≥M} S_{k−M}' Q e_k
        // = B' Σ_{l≥M} λ_l, with the adjoint λ_l = Q e_l + A' λ_{l+1}, λ_{N+1} = 0.
        let mut f = DVector::zeros(4 * m);
        let at = self.a.transpose();
        let mut lambda = SVector::<f64, NX>::zeros();
        let mut held = SVector::<f64, NX>::zeros();
        for l in (1..=n).rev() {
            let mut qe = self.free[l];
            for s in 0..NX {
                qe[s] *= self.qd[s];
            }
            lambda = qe + at * lambda;
            if l >= m {
                held += lambda;
            } else {
                let v = self.b.transpose() * lambda;
                for rr in 0..4 {
                    f[4 * (l - 1) + rr] = v[rr];
                }
            }
        }
        let v = self.b.transpose() * held;
        for rr in 0..4 {
            f[4 * (m - 1) + rr] = v[rr];
        }
        for rr in 0..4 {
            f[rr] -= self.spec.r[rr] * u_prev[rr];
            c += self.spec.r[rr] * u_prev[rr] * u_prev[rr];
        }
        (f, c)
    }

    /// Solves the QP from state `x0` (the model's coordinates), previous input `u_prev` and
    /// references `refs[k−1]` for the first 12 states of x_k, k = 1..N.
    pub fn solve(
        &mut self,
        x0: &SVector<f64, NX>,
        u_prev: &Vector4<f64>,
        refs: &[State],
    ) -> Result<QpSolution> {
        if refs.len() < self.spec.n {
            return Err(Error::InvalidParameter(format!(
                "MPC needs {} reference states, got {}",
                self.spec.n,
                refs.len()
            )));
        }
        let (f, c) = self.linear_term(x0, u_prev, refs);
        if !(f.iter().all(|v| v.is_finite()) && c.is_finite()) {
            return Err(Error::Numerical(
                "MPC QP: the linear term is not finite (state or reference too large)".into(),
            ));
        }
        let mut active_set_iterations = 0;
        if self.shortcut {
            let (sol, it) = self.shortcut_solution(x0, &f, c);
            active_set_iterations = it;
            if let Some(sol) = sol {
                return Ok(sol);
            }
        }
        let mut sol = self.backend_solution(x0, &f, c)?;
        sol.active_set_iterations = active_set_iterations;
        Ok(sol)
    }

    /// The exact shortcuts from `x0` with linear term `f` and constant `c`: the
    /// unconstrained minimizer when it meets every bound, else (when enabled) the certified
    /// active-set optimum of the box-constrained QP, either only if its predicted angles
    /// stay within the limits; with the active-set iterations spent.
    fn shortcut_solution(
        &mut self,
        x0: &SVector<f64, NX>,
        f: &DVector<f64>,
        c: f64,
    ) -> (Option<QpSolution>, u32) {
        let mut active_set_iterations = 0;
        if let Some(z) = self.unconstrained_optimum(f) {
            let z = if self.within_bounds(&z) {
                Some(z)
            } else if self.active_set {
                let chol = &self.chol;
                let (z, it) = BoxQp::new(&self.h, chol, f, &z, &self.spec).solve();
                active_set_iterations = it;
                z
            } else {
                None
            };
            if let Some(z) = z.filter(|z| !self.angles_violated(x0, z.as_slice())) {
                let mut sol = self.solution(z.as_slice(), f, c, 0, SolverStatus::Solved, false);
                sol.active_set_iterations = active_set_iterations;
                return (Some(sol), active_set_iterations);
            }
        }
        (None, active_set_iterations)
    }

    /// The backend's solution from `x0` with linear term `f` and constant `c`: the
    /// box-constrained QP, then, if its predicted angles break a limit, the QP with the
    /// angle rows. A failed solve resets the backend.
    fn backend_solution(
        &mut self,
        x0: &SVector<f64, NX>,
        f: &DVector<f64>,
        c: f64,
    ) -> Result<QpSolution> {
        let q: Vec<f64> = f.iter().map(|v| 2.0 * v).collect();
        let BackendSolve {
            mut z,
            mut status,
            mut iterations,
        } = self.backend.solve_box(&self.h, &q, &self.spec)?;
        let mut used_angle_rows = false;
        if matches!(status, SolverStatus::Solved | SolverStatus::AlmostSolved)
            && self.angles_violated(x0, &z)
        {
            let (rows, b) = self.angle_rows(x0);
            let with_rows = self
                .backend
                .solve_with_rows(&self.h, &q, &rows, &b, &self.spec)?;
            z = with_rows.z;
            status = with_rows.status;
            iterations += with_rows.iterations;
            used_angle_rows = true;
        }
        if !matches!(status, SolverStatus::Solved | SolverStatus::AlmostSolved) {
            // A failed solve can leave the backend's internal state off; start afresh.
            self.backend.reset();
        }
        Ok(self.solution(&z, f, c, iterations, status, used_angle_rows))
    }

    /// The unconstrained minimizer −H⁻¹f; `None` when H has no Cholesky factor or the
    /// minimizer is not finite.
    fn unconstrained_optimum(&mut self, f: &DVector<f64>) -> Option<DVector<f64>> {
        if self.chol_valid.is_none() {
            self.chol_valid = Some(self.chol.refactor(&self.h));
        }
        if self.chol_valid != Some(true) {
            return None;
        }
        let z = -self.chol.solve(f);
        z.iter().all(|v| v.is_finite()).then_some(z)
    }

    /// Whether `z` meets every thrust bound to 1e-12 N.
    fn within_bounds(&self, z: &DVector<f64>) -> bool {
        let tol = 1e-12;
        z.iter()
            .all(|v| *v >= self.spec.lb - tol && *v <= self.spec.ub + tol)
    }

    /// The moves `z` as a [`QpSolution`], with the cost zᵀHz + 2fᵀz + c.
    fn solution(
        &self,
        z: &[f64],
        f: &DVector<f64>,
        c: f64,
        iterations: u32,
        status: SolverStatus,
        used_angle_rows: bool,
    ) -> QpSolution {
        let zv = DVector::from_column_slice(z);
        let cost = zv.dot(&(&self.h * &zv)) + 2.0 * f.dot(&zv) + c;
        let inputs = (0..self.spec.m)
            .map(|i| Vector4::new(z[4 * i], z[4 * i + 1], z[4 * i + 2], z[4 * i + 3]))
            .collect();
        QpSolution {
            inputs,
            cost,
            iterations,
            active_set_iterations: 0,
            status,
            used_angle_rows,
        }
    }

    fn input_at(&self, z: &[f64], j: usize) -> Vector4<f64> {
        let i = j.min(self.spec.m - 1);
        Vector4::new(z[4 * i], z[4 * i + 1], z[4 * i + 2], z[4 * i + 3])
    }

    /// Predicted states x_1..x_N for inputs `z`.
    pub fn predict(&self, x0: &SVector<f64, NX>, z: &[f64]) -> Vec<SVector<f64, NX>> {
        let mut out = Vec::with_capacity(self.spec.n);
        let mut x = *x0;
        for k in 0..self.spec.n {
            x = self.a * x + self.b * self.input_at(z, k);
            out.push(x);
        }
        out
    }

    fn angles_violated(&self, x0: &SVector<f64, NX>, z: &[f64]) -> bool {
        let tol = 1e-9;
        self.predict(x0, z).iter().any(|x| {
            x[idx::PHI].abs() > self.spec.phi_max + tol
                || x[idx::THETA].abs() > self.spec.theta_max + tol
        })
    }

    /// The constraint rows of the QP with the angle limits, dense, and their bounds: the
    /// 2·4M box rows, then for each predicted state k: +φ, −φ, +θ, −θ.
    fn angle_rows(&self, x0: &SVector<f64, NX>) -> (DMatrix<f64>, Vec<f64>) {
        let nz = 4 * self.spec.m;
        let n = self.spec.n;
        let m = self.spec.m;
        let rows = 2 * nz + 4 * n;
        let mut dense = DMatrix::<f64>::zeros(rows, nz);
        let mut b = vec![0.0; rows];
        for j in 0..nz {
            dense[(j, j)] = 1.0;
            dense[(nz + j, j)] = -1.0;
            b[j] = self.spec.ub;
            b[nz + j] = -self.spec.lb;
        }
        let mut xfree = *x0;
        for k in 1..=n {
            xfree = self.a * xfree;
            for (a_i, (ang, lim)) in [
                (idx::PHI, self.spec.phi_max),
                (idx::THETA, self.spec.theta_max),
            ]
            .into_iter()
            .enumerate()
            {
                let r0 = 2 * nz + 4 * (k - 1) + 2 * a_i;
                for i in 0..(m - 1).min(k) {
                    for c in 0..4 {
                        let v = self.g[k - 1 - i][(ang, c)];
                        dense[(r0, 4 * i + c)] = v;
                        dense[(r0 + 1, 4 * i + c)] = -v;
                    }
                }
                if k >= m {
                    for c in 0..4 {
                        let v = self.s[k - m][(ang, c)];
                        dense[(r0, 4 * (m - 1) + c)] = v;
                        dense[(r0 + 1, 4 * (m - 1) + c)] = -v;
                    }
                }
                b[r0] = lim - xfree[ang];
                b[r0 + 1] = lim + xfree[ang];
            }
        }
        (dense, b)
    }
}

#[cfg(test)]
#[path = "condensed_tests.rs"]
mod tests;

//! Condensed linear-MPC quadratic program (thesis eqs. 3.5–3.16, 3.18–3.23) and its
//! clarabel glue, shared by the linear MPC (hover model) and the SDC-NMPC (A(x), B(x)).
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
//! the box-only QP is solved first (its clarabel solver is built once and updated in place
//! with `update_P`/`update_q`); only if its predicted angles break a limit is the full QP
//! with the 4N output rows built and solved. Both give the same optimum when the angle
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

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus, SupportedConeT,
};
use nalgebra::{DMatrix, DVector, SMatrix, SVector, Vector4};

use super::dense_cholesky::DenseCholesky;
use super::small::{self, from_smatrix, Mat};
use crate::error::{Error, Result};
#[cfg(test)]
use crate::model::sdc::{Mat12, Mat12x4};
use crate::model::{idx, State};
use crate::simd::with_avx2;

type Mat4 = SMatrix<f64, 4, 4>;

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

/// The condensed MPC problem with its model-dependent blocks and a reusable solver, for a
/// prediction model of `NX` states: the 12 of the public state (the default), or 16 with
/// the rotor thrusts of a lagging motor model (`control::actuator`). The cost weighs the
/// first 12 states against the reference (`MpcQpSpec::q`); further states have no weight
/// and no reference.
pub struct CondensedMpcQp<const NX: usize = 12> {
    /// Dimensions, weights and bounds.
    spec: MpcQpSpec,
    /// Diagonal state weights: `spec.q`, then 0 for the states beyond the 12.
    qd: SVector<f64, NX>,
    tol: f64,
    a: SMatrix<f64, NX, NX>,
    b: SMatrix<f64, NX, 4>,
    g: Vec<SMatrix<f64, NX, 4>>,
    s: Vec<SMatrix<f64, NX, 4>>,
    h: DMatrix<f64>,
    p_values: Vec<f64>,
    p_dirty: bool,
    /// Jacobi scaling of the box-only QP handed to clarabel: z = diag(d) y with
    /// d_i = 1/√H_ii, so that its Hessian has a unit diagonal (clarabel's own
    /// equilibration is off for it).
    jacobi: Vec<f64>,
    solver: Option<DefaultSolver<f64>>,
    free: Vec<SVector<f64, NX>>,
    shortcut: bool,
    active_set: bool,
    /// The Cholesky factor of H; `chol_valid`: None while H changed since it was computed,
    /// else whether H had one.
    chol: DenseCholesky,
    chol_valid: Option<bool>,
}

/// Iteration limit of the active-set solve of the box-constrained QP; beyond it clarabel
/// solves the QP.
const PIVOT_MAX_ITER: u32 = 200;
/// Block pivots in a row that may fail to lower the number of infeasible inputs before the
/// active-set solve moves one input at a time.
const BLOCK_TRIALS: u32 = 6;

/// The box-constrained QP min ½z'Hz + f'z, lb ≤ z ≤ ub of one solve (the thrust bounds
/// only), solved exactly by active sets: each working set W holds its inputs at given
/// values and leaves the others free, and the minimizer for W comes either from the
/// Schur form z = z* + (H⁻¹)_{:,W} λ with (H⁻¹)_{WW} λ = z_W − z*_W (few held inputs; the
/// columns of H⁻¹ come from the factor of H, each when first needed) or from the reduced
/// Hessian H_FF z_F = −(f_F + H_FW z_W) (few free ones). z* = −H⁻¹f.
struct BoxQp<'a> {
    h: &'a DMatrix<f64>,
    chol: &'a DenseCholesky,
    f: &'a DVector<f64>,
    z_unc: &'a DVector<f64>,
    /// Lower and upper input bounds, N.
    lb: f64,
    ub: f64,
    /// Columns of H⁻¹, computed when first needed.
    hinv_cols: Vec<Option<DVector<f64>>>,
    /// Stationarity and multiplier-sign tolerance on the gradient g = Hz + f (units of f).
    tol_g: f64,
}

impl<'a> BoxQp<'a> {
    /// The problem with Hessian `h`, its factor `chol`, linear term `f` and unconstrained
    /// minimizer `z_unc` = −H⁻¹f, on the thrust bounds of `spec`.
    fn new(
        h: &'a DMatrix<f64>,
        chol: &'a DenseCholesky,
        f: &'a DVector<f64>,
        z_unc: &'a DVector<f64>,
        spec: &MpcQpSpec,
    ) -> Self {
        let (lb, ub) = (spec.lb, spec.ub);
        // The gradient is compared with the problem's own scale.
        let scale = f.amax().max(h.amax() * lb.abs().max(ub.abs())).max(1.0);
        Self {
            h,
            chol,
            f,
            z_unc,
            lb,
            ub,
            hinv_cols: vec![None; f.len()],
            tol_g: 1e-10 * scale,
        }
    }

    /// The minimizer with the inputs `fixed` held at `values` and the inputs `free` free;
    /// `None` if a factorization fails.
    fn with_fixed(
        &mut self,
        fixed: &[usize],
        values: &[f64],
        free: &[usize],
    ) -> Option<DVector<f64>> {
        let nz = self.f.len();
        let q = fixed.len();
        let mut z;
        if q == 0 {
            z = self.z_unc.clone();
        } else if q <= free.len() {
            for &i in fixed {
                if self.hinv_cols[i].is_none() {
                    let mut e = DVector::zeros(nz);
                    e[i] = 1.0;
                    self.hinv_cols[i] = Some(self.chol.solve(&e));
                }
            }
            let cols: Vec<&DVector<f64>> = fixed
                .iter()
                .map(|&i| self.hinv_cols[i].as_ref().expect("computed above"))
                .collect();
            let s = DMatrix::from_fn(q, q, |a, b| cols[b][fixed[a]]);
            let rhs = DVector::from_fn(q, |a, _| values[a] - self.z_unc[fixed[a]]);
            let lambda = s.cholesky()?.solve(&rhs);
            z = self.z_unc.clone();
            for (a, col) in cols.iter().enumerate() {
                z.axpy(lambda[a], col, 1.0);
            }
        } else {
            let nf = free.len();
            let hff = DMatrix::from_fn(nf, nf, |a, b| self.h[(free[a], free[b])]);
            let rhs = DVector::from_fn(nf, |a, _| {
                let i = free[a];
                -(self.f[i]
                    + fixed
                        .iter()
                        .zip(values)
                        .map(|(&j, v)| self.h[(i, j)] * v)
                        .sum::<f64>())
            });
            let zf = hff.cholesky()?.solve(&rhs);
            z = DVector::zeros(nz);
            for (a, &i) in free.iter().enumerate() {
                z[i] = zf[a];
            }
        }
        for (&i, v) in fixed.iter().zip(values) {
            z[i] = *v;
        }
        z.iter().all(|v| v.is_finite()).then_some(z)
    }

    /// The gradient g = Hz + f.
    fn gradient(&self, z: &DVector<f64>) -> DVector<f64> {
        self.h * z + self.f
    }

    /// Whether `z` (within the bounds) meets the KKT conditions with gradient `g`: zero
    /// gradient on the inputs strictly inside, and on a bound one that pushes onto it.
    fn is_kkt(&self, z: &DVector<f64>, g: &DVector<f64>) -> bool {
        z.iter().zip(g.iter()).all(|(&zi, &gi)| {
            if zi <= self.lb {
                gi >= -self.tol_g
            } else if zi >= self.ub {
                gi <= self.tol_g
            } else {
                gi.abs() <= self.tol_g
            }
        })
    }

    /// Block principal pivoting (Júdice and Pires 1994, for the box-constrained linear
    /// complementarity problem of the KKT conditions), from the bounds z* violates: hold
    /// the working set on its bounds, minimize over the rest, then move every infeasible
    /// input (free beyond a bound, or held with a gradient pulling it off its bound) to
    /// the other side, which is the primal-dual active-set iteration (Hintermüller, Ito
    /// and Kunisch 2002) and converges in a few steps here. Block moves can cycle; when
    /// [`BLOCK_TRIALS`] of them in a row have not lowered the least number of infeasible
    /// inputs so far, only the infeasible input of least index is moved (Murty's rule,
    /// finite for the positive definite H) until that number falls. Returns the optimum
    /// once no input is infeasible and the KKT check passes, and the iterations spent;
    /// `None` after [`PIVOT_MAX_ITER`] iterations or when a factorization fails.
    fn solve(&mut self) -> (Option<DVector<f64>>, u32) {
        let nz = self.f.len();
        let (lb, ub) = (self.lb, self.ub);
        let tol_z = 1e-9;
        // −1: held on lb, +1: held on ub, 0: free.
        let mut side: Vec<i8> = self
            .z_unc
            .iter()
            .map(|&v| i8::from(v > ub) - i8::from(v < lb))
            .collect();
        let (mut fixed, mut values, mut free) = (Vec::new(), Vec::new(), Vec::new());
        let mut least_infeasible = usize::MAX;
        let mut trials = BLOCK_TRIALS;
        let mut moves = Vec::with_capacity(nz);
        for it in 1..=PIVOT_MAX_ITER {
            fixed.clear();
            values.clear();
            free.clear();
            for (i, s) in side.iter().enumerate() {
                match s {
                    0 => free.push(i),
                    _ => {
                        fixed.push(i);
                        values.push(if *s > 0 { ub } else { lb });
                    }
                }
            }
            let Some(mut z) = self.with_fixed(&fixed, &values, &free) else {
                return (None, it);
            };
            let g = self.gradient(&z);
            moves.clear();
            for i in 0..nz {
                let next = match side[i] {
                    0 if z[i] > ub + tol_z => 1,
                    0 if z[i] < lb - tol_z => -1,
                    1 if g[i] > self.tol_g => 0,
                    -1 if g[i] < -self.tol_g => 0,
                    s => s,
                };
                if next != side[i] {
                    moves.push((i, next));
                }
            }
            if moves.is_empty() {
                for v in z.iter_mut() {
                    *v = v.clamp(lb, ub);
                }
                let g = self.gradient(&z);
                return (self.is_kkt(&z, &g).then_some(z), it);
            }
            if moves.len() < least_infeasible {
                least_infeasible = moves.len();
                trials = BLOCK_TRIALS;
            } else {
                trials = trials.saturating_sub(1);
            }
            let count = if trials > 0 { moves.len() } else { 1 };
            for &(i, next) in &moves[..count] {
                side[i] = next;
            }
        }
        (None, PIVOT_MAX_ITER)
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

/// diag(q) x for a diagonal weight `q`.
fn qd_times<const NX: usize>(q: &SVector<f64, NX>, x: &SMatrix<f64, NX, 4>) -> SMatrix<f64, NX, 4> {
    SMatrix::<f64, NX, 4>::from_fn(|r, c| q[r] * x[(r, c)])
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

/// Dimensions, weights and bounds of an MPC quadratic program (condensed or sparse).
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

impl<const NX: usize> CondensedMpcQp<NX> {
    /// Creates the QP described by `spec` (for a model of at least the 12 public states).
    pub fn new(spec: MpcQpSpec) -> Result<Self> {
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
            tol: 1e-8,
            a: SMatrix::zeros(),
            b: SMatrix::zeros(),
            g: vec![SMatrix::zeros(); n],
            s: vec![SMatrix::zeros(); n],
            h: DMatrix::zeros(4 * m, 4 * m),
            p_values: Vec::new(),
            p_dirty: true,
            jacobi: vec![1.0; 4 * m],
            solver: None,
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
        self.tol = tol;
        self.solver = None;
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
        self.solver = None;
    }

    /// Sets the discrete prediction model x⁺ = A x + B u and rebuilds the Hessian.
    pub fn set_model(&mut self, a: &SMatrix<f64, NX, NX>, b: &SMatrix<f64, NX, 4>) {
        self.a = *a;
        self.b = *b;
        let n = self.spec.n;
        let m = self.spec.m;
        let qd = self.qd;
        input_responses(&from_smatrix(a), &from_smatrix(b), &mut self.g, &mut self.s);
        let qt = |x: &SMatrix<f64, NX, 4>| -> SMatrix<f64, 4, NX> {
            let mut t = x.transpose();
            for c in 0..NX {
                let w = qd[c];
                for rr in 0..4 {
                    t[(rr, c)] *= w;
                }
            }
            t
        };
        let gq: Vec<Mat<4, NX>> = self.g.iter().map(|g| from_smatrix(&qt(g))).collect();
        let h = &mut self.h;
        h.as_mut_slice().fill(0.0);
        let put = |h: &mut DMatrix<f64>, i: usize, j: usize, blk: &Mat4| {
            for rr in 0..4 {
                for cc in 0..4 {
                    h[(4 * i + rr, 4 * j + cc)] += blk[(rr, cc)];
                    if i != j {
                        h[(4 * j + cc, 4 * i + rr)] += blk[(rr, cc)];
                    }
                }
            }
        };
        // Free-move blocks i ≤ j < M−1.
        let mut prefix = Vec::with_capacity(n);
        for d in 0..m.saturating_sub(1) {
            // prefix[L] = Σ_{l=0}^{L} G_{l+d}' Q G_l, needed for L = N−1−j, j = d..M−2.
            prefix.clear();
            block_prefix_sums(&gq[d..], &self.g[..n - d], &mut prefix);
            for j in d..m - 1 {
                let i = j - d;
                // H_ij with i ≤ j: Σ_{mm=0}^{N−1−j} G_{mm+d}' Q G_mm, i is the earlier move.
                let blk = small::to_smatrix(&prefix[n - 1 - j]);
                put(h, i, j, &blk);
            }
        }
        // Held column j = M−1: H_{i,M−1} = Σ_{k=M}^{N} G_{k−1−i}' Q S_{k−M} = B' Λ_{i+1}
        // with the adjoint Λ_l = [l ≥ M] Q S_{l−M} + A' Λ_{l+1}, Λ_{N+1} = 0.
        let j = m - 1;
        let at = self.a.transpose();
        let mut lambda = SMatrix::<f64, NX, 4>::zeros();
        for l in (1..=n).rev() {
            lambda = at * lambda;
            if l >= m {
                lambda += qd_times(&qd, &self.s[l - m]);
            }
            if l <= j {
                put(h, l - 1, j, &(b.transpose() * lambda));
            }
        }
        let mut acc = Mat4::zeros();
        for k in m..=n {
            acc += qt(&self.s[k - m]) * self.s[k - m];
        }
        put(h, j, j, &acc);
        // R̄ (eq. 3.13).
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
        self.p_dirty = true;
        self.chol_valid = None;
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
            if let Some(z) = self.unconstrained_optimum(&f) {
                let z = if self.within_bounds(&z) {
                    Some(z)
                } else if self.active_set {
                    let chol = &self.chol;
                    let (z, it) = BoxQp::new(&self.h, chol, &f, &z, &self.spec).solve();
                    active_set_iterations = it;
                    z
                } else {
                    None
                };
                if let Some(z) = z.filter(|z| !self.angles_violated(x0, z.as_slice())) {
                    let mut sol =
                        self.solution(z.as_slice(), &f, c, 0, SolverStatus::Solved, false);
                    sol.active_set_iterations = active_set_iterations;
                    return Ok(sol);
                }
            }
        }
        let q: Vec<f64> = f.iter().map(|v| 2.0 * v).collect();
        self.ensure_solver()?;
        let solver = self.solver.as_mut().expect("solver built above");
        let q_scaled: Vec<f64> = q.iter().zip(&self.jacobi).map(|(q, d)| q * d).collect();
        solver
            .update_q(&q_scaled)
            .map_err(|e| Error::Numerical(format!("clarabel update_q failed: {e}")))?;
        solver.solve();
        let mut status = solver.solution.status;
        let mut iterations = solver.solution.iterations;
        let mut z: Vec<f64> = solver
            .solution
            .x
            .iter()
            .zip(&self.jacobi)
            .map(|(y, d)| y * d)
            .collect();
        let mut used_angle_rows = false;
        if matches!(status, SolverStatus::Solved | SolverStatus::AlmostSolved)
            && self.angles_violated(x0, &z)
        {
            let (z2, st2, it2) = self.solve_with_angle_rows(x0, &q)?;
            z = z2;
            status = st2;
            iterations += it2;
            used_angle_rows = true;
        }
        if !matches!(status, SolverStatus::Solved | SolverStatus::AlmostSolved) {
            // A failed solve can leave clarabel's internal state off; start afresh.
            self.solver = None;
        }
        let mut sol = self.solution(&z, &f, c, iterations, status, used_angle_rows);
        sol.active_set_iterations = active_set_iterations;
        Ok(sol)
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

    /// Brings the box-only QP's clarabel solver up to date with H: builds it on first use
    /// (or after a failed solve), otherwise hands it a changed Hessian (the NMPC's model
    /// update). It solves, in y = z / d (the `jacobi` scaling), min y'Py/2 + q'y
    /// with P = 2 D H D and lb/d ≤ y ≤ ub/d as 2·4M rows; the caller sets q = 2 D f.
    fn ensure_solver(&mut self) -> Result<()> {
        if self.solver.is_some() && !self.p_dirty {
            return Ok(());
        }
        let nz = 4 * self.spec.m;
        for (i, d) in self.jacobi.iter_mut().enumerate() {
            *d = 1.0 / self.h[(i, i)].sqrt();
        }
        self.p_values.clear();
        for j in 0..nz {
            for i in 0..=j {
                self.p_values
                    .push(2.0 * self.jacobi[i] * self.h[(i, j)] * self.jacobi[j]);
            }
        }
        let mut b: Vec<f64> = self.jacobi.iter().map(|d| self.spec.ub / d).collect();
        b.extend(self.jacobi.iter().map(|d| -self.spec.lb / d));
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
            ..settings(self.spec.max_iter, self.tol)
        };
        let solver = DefaultSolver::new(&p, &vec![0.0; nz], &a, &b, &cones, settings)
            .map_err(|e| Error::Numerical(format!("clarabel setup failed: {e}")))?;
        self.solver = Some(solver);
        Ok(())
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

    fn solve_with_angle_rows(
        &self,
        x0: &SVector<f64, NX>,
        q: &[f64],
    ) -> Result<(Vec<f64>, SolverStatus, u32)> {
        let nz = 4 * self.spec.m;
        let n = self.spec.n;
        let m = self.spec.m;
        // Dense rows: 2 nz box rows, then for each k: +φ, −φ, +θ, −θ.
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
        let mut colptr = vec![0];
        let mut rowval = Vec::new();
        let mut nzval = Vec::new();
        for j in 0..nz {
            for i in 0..rows {
                let v = dense[(i, j)];
                if v != 0.0 {
                    rowval.push(i);
                    nzval.push(v);
                }
            }
            colptr.push(rowval.len());
        }
        let a = CscMatrix::new(rows, nz, colptr, rowval, nzval);
        let p = upper_csc(&self.h, 2.0);
        let cones: [SupportedConeT<f64>; 1] = [NonnegativeConeT(rows)];
        let mut solver = DefaultSolver::new(
            &p,
            q,
            &a,
            &b,
            &cones,
            settings(self.spec.max_iter, self.tol),
        )
        .map_err(|e| Error::Numerical(format!("clarabel setup failed: {e}")))?;
        solver.solve();
        Ok((
            solver.solution.x.clone(),
            solver.solution.status,
            solver.solution.iterations,
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::test_support::{
        fixture_cost, fixture_matrix, mpc_fixture, mpc_fixture_spec, mpc_moving_fixture, qp_case,
    };

    fn to_mat12(d: &DMatrix<f64>) -> Mat12 {
        Mat12::from_fn(|i, j| d[(i, j)])
    }
    fn to_mat12x4(d: &DMatrix<f64>) -> Mat12x4 {
        Mat12x4::from_fn(|i, j| d[(i, j)])
    }

    /// The condensed QP of fixture `fx` on its own model.
    fn fixture_qp(fx: &serde_json::Value) -> CondensedMpcQp {
        let mut qp = CondensedMpcQp::new(mpc_fixture_spec(fx)).unwrap();
        qp.set_model(
            &to_mat12(&fixture_matrix(&fx["Ad"])),
            &to_mat12x4(&fixture_matrix(&fx["Bd"])),
        );
        qp
    }

    /// Solves `case` of `fx` and checks it against the fixture: u0 to `u0_tol` (N), J to
    /// 1e-7 relative (the QP's own cost and the fixture's cost of our inputs, summed by
    /// simulation), and every move Δu_i to 1e-5 N or, where the fixture's two solvers
    /// (OSQP and clarabel) differ by more, to twice their difference: late moves of a
    /// constrained case barely change J and are only determined that well. Returns the
    /// solution.
    fn check_case(
        fx: &serde_json::Value,
        qp: &mut CondensedMpcQp,
        case: &str,
        u0_tol: f64,
    ) -> QpSolution {
        let c = qp_case(fx, case);
        let sol = qp.solve(&c.x0, &c.u_prev, &c.refs).unwrap();
        assert_eq!(sol.status, SolverStatus::Solved, "{case}");
        for i in 0..4 {
            assert!(
                (sol.inputs[0][i] - c.u0[i]).abs() < u0_tol,
                "{case} u0[{i}]: {} vs {}",
                sol.inputs[0][i],
                c.u0[i]
            );
        }
        let j = fixture_cost(fx, &c, &sol.inputs);
        assert!((j - c.j).abs() < 1e-7 * c.j, "{case} J {j} vs {}", c.j);
        assert!(
            (sol.cost - c.j).abs() < 1e-7 * c.j,
            "{case} QP J {} vs {}",
            sol.cost,
            c.j
        );
        let osqp = fx
            .get(format!("{case}_z_osqp").as_str())
            .map(|v| fixture_matrix(v).as_slice().to_vec());
        let mut prev = c.u_prev;
        for (i, u) in sol.inputs.iter().enumerate() {
            for k in 0..4 {
                let spread = osqp
                    .as_ref()
                    .map_or(0.0, |z| (z[4 * i + k] - c.moves[4 * i + k]).abs());
                assert!(
                    (u[k] - prev[k] - c.moves[4 * i + k]).abs() < 1e-5_f64.max(2.0 * spread),
                    "{case} Δu[{i}][{k}]: {} vs {}",
                    u[k] - prev[k],
                    c.moves[4 * i + k]
                );
            }
            prev = *u;
        }
        sol
    }

    /// The solve paths (shortcut, active set): the default, clarabel for every
    /// constrained QP, clarabel for every QP.
    const PATHS: [(bool, bool); 3] = [(true, true), (true, false), (false, false)];

    #[test]
    fn reproduces_the_reference_qp() {
        let fx = mpc_fixture();
        let mut qp = fixture_qp(&fx);
        for (shortcut, active_set) in PATHS {
            qp.set_shortcut(shortcut);
            qp.set_active_set(active_set);
            for case in ["step1", "step3"] {
                check_case(&fx, &mut qp, case, 1e-6);
            }
        }
    }

    /// Which inputs (of u_0 … u_{M−1}, per rotor) are on a thrust bound, to 1e-6 N.
    fn on_bounds(spec: &MpcQpSpec, inputs: &[Vector4<f64>]) -> Vec<bool> {
        inputs
            .iter()
            .flat_map(|u| u.iter().copied().collect::<Vec<_>>())
            .map(|v| (v - spec.lb).abs() < 1e-6 || (v - spec.ub).abs() < 1e-6)
            .collect()
    }

    /// The fixture's inputs u_j = u_prev + Σ_{i ≤ j} Δu_i of `case`.
    fn fixture_inputs(c: &crate::control::test_support::QpCase) -> Vec<Vector4<f64>> {
        let mut u = c.u_prev;
        c.moves
            .chunks(4)
            .map(|d| {
                u += Vector4::new(d[0], d[1], d[2], d[3]);
                u
            })
            .collect()
    }

    /// The moving reference: the free response A^k x0, the u_prev term of the first move
    /// and per-state weights. With 80 of 100 bounds active a constrained solve must run
    /// (the active-set one when on, else clarabel); without active bounds the shortcut
    /// −H⁻¹f is the optimum.
    #[test]
    fn reproduces_the_moving_reference_qp() {
        let fx = mpc_moving_fixture();
        let spec = mpc_fixture_spec(&fx);
        assert_eq!(spec.q[0], 1000.0);
        assert_eq!(spec.q[11], 1.0);
        let active = on_bounds(&spec, &fixture_inputs(&qp_case(&fx, "moving")));
        assert_eq!(active.iter().filter(|a| **a).count(), 80);
        let mut qp = fixture_qp(&fx);
        for (shortcut, active_set) in PATHS {
            qp.set_shortcut(shortcut);
            qp.set_active_set(active_set);
            let sol = check_case(&fx, &mut qp, "moving", 1e-6);
            if active_set {
                assert!(sol.active_set_iterations > 0 && sol.iterations == 0);
            } else {
                assert!(sol.iterations > 0, "bounds active: clarabel must run");
            }
            // Every bound active in the reference is active here (two more inputs end
            // within 1e-6 N of a bound, as in the reference's OSQP solution).
            let ours = on_bounds(&spec, &sol.inputs);
            for (i, (a, o)) in active.iter().zip(&ours).enumerate() {
                assert!(!a || *o, "input {i} should be on its bound");
            }
            let sol = check_case(&fx, &mut qp, "moving_free", 1e-7);
            assert!(on_bounds(&spec, &sol.inputs).iter().all(|a| !a));
            assert_eq!(sol.iterations == 0, shortcut, "shortcut {shortcut}");
        }
        // The shortcut's minimizer by hand: z = −H⁻¹ f from the Hessian and linear term.
        let c = qp_case(&fx, "moving_free");
        let (f, _) = qp.linear_term(&c.x0, &c.u_prev, &c.refs);
        let z = -qp.hessian().clone().cholesky().unwrap().solve(&f);
        for i in 0..4 {
            assert!(
                (z[i] - c.u0[i]).abs() < 1e-8,
                "−H⁻¹f u0[{i}]: {} vs {}",
                z[i],
                c.u0[i]
            );
        }
    }

    /// The QPs of NMPC steps on `random` references whose unconstrained minimizer breaks a
    /// thrust bound (two episodes, flown by the NMPC in the environment): the active-set
    /// solve certifies each without clarabel, its point meets the KKT conditions (checked
    /// here from H and f directly), its cost is no higher than that of clarabel's solution
    /// of the same QP at tolerance 1e-12 and lower by at most 1e-10 of it, and its inputs
    /// equal clarabel's to 1e-4 N. (clarabel converges onto the active-set point as its
    /// tolerance tightens: its inputs differ by up to 5.9e-3, 5.8e-4 and 5.9e-6 N and its
    /// cost is higher by up to 2.8e-8, 1.6e-10 and 2.0e-12 of it at tolerances 1e-8 (the
    /// controllers'), 1e-10 and 1e-12.)
    #[test]
    fn active_set_matches_clarabel_on_constrained_nmpc_qps() {
        use crate::control::mpc_core::{build_qp, fill_refs};
        use crate::control::{in_domain, unwrap_angles, zoh_quadrotor, ControlFrame, Controller};
        use crate::control::{ControllerOptions, SdcNmpc};
        use crate::env::{thrust_to_action, Env, EnvConfig, Task};
        use crate::model::sdc::sdc_matrices;
        use crate::scenario::ScenarioName;

        let config = EnvConfig::new(Task::Track(ScenarioName::Random));
        let params = config.params.clone();
        let cfg = ControllerOptions::default()
            .resolve("nmpc", "random")
            .unwrap();
        let hover = Vector4::repeat(params.hover_thrust());
        let (mut checked, mut worst_dz, mut worst_dj) = (0, 0.0_f64, 0.0_f64);
        for seed in 0..2 {
            let mut env = Env::new(config.clone(), seed).unwrap();
            let mut snap = env.reset(Some(seed), None);
            let mut nmpc = SdcNmpc::new(&params, &cfg).unwrap();
            let mut qp = build_qp(&params, &cfg).unwrap();
            qp.set_active_set(true);
            let mut clarabel = build_qp(&params, &cfg).unwrap();
            clarabel.set_active_set(false);
            clarabel.set_tolerance(1e-12);
            let mut refs = Vec::new();
            let mut u_prev = Vector4::zeros();
            for _ in 0..env.episode().max_steps() {
                let scenario = env.episode().reference();
                let frame = ControlFrame::new(&snap.measurement, 0.0, cfg.max_yaw_error);
                let x = frame.state(&snap.measurement);
                if in_domain(&x, cfg.pitch_guard) {
                    let (a, b) = sdc_matrices(&params, &x);
                    let (ad, bd) = zoh_quadrotor(&a, &b, params.dt).unwrap();
                    qp.set_model(&ad, &bd);
                    fill_refs(&params, scenario, snap.t, &frame, &mut refs, cfg.horizon);
                    let x0 = unwrap_angles(&x, &frame.reference(&params, scenario, snap.t));
                    let sol = qp.solve(&x0, &u_prev, &refs).unwrap();
                    if sol.active_set_iterations > 0 {
                        assert_eq!(sol.iterations, 0, "certified without clarabel");
                        assert_eq!(sol.status, SolverStatus::Solved);
                        clarabel.set_model(&ad, &bd);
                        let cl = clarabel.solve(&x0, &u_prev, &refs).unwrap();
                        assert_eq!(cl.status, SolverStatus::Solved);
                        let z = DVector::from_iterator(
                            4 * cfg.control_horizon,
                            sol.inputs.iter().flat_map(|u| u.iter().copied()),
                        );
                        let zc = DVector::from_iterator(
                            4 * cfg.control_horizon,
                            cl.inputs.iter().flat_map(|u| u.iter().copied()),
                        );
                        // KKT of min z'Hz + 2f'z over the box: g = Hz + f.
                        let (f, _) = qp.linear_term(&x0, &u_prev, &refs);
                        let h = qp.hessian();
                        let g = h * &z + &f;
                        let (lb, ub) =
                            (-params.hover_thrust(), params.f_max - params.hover_thrust());
                        let tol = 1e-9 * f.amax().max(h.amax() * lb.abs().max(ub));
                        for i in 0..z.len() {
                            assert!(z[i] >= lb && z[i] <= ub, "bound {i}: {}", z[i]);
                            let ok = if z[i] == lb {
                                g[i] >= -tol
                            } else if z[i] == ub {
                                g[i] <= tol
                            } else {
                                g[i].abs() <= tol
                            };
                            assert!(ok, "KKT {i}: z {} g {} tol {tol}", z[i], g[i]);
                        }
                        let dj = (cl.cost - sol.cost) / cl.cost.abs();
                        assert!(
                            dj > -1e-12 && dj < 1e-10,
                            "cost {} vs {}",
                            sol.cost,
                            cl.cost
                        );
                        let dz = (&z - &zc).amax();
                        assert!(dz < 1e-4, "inputs differ by {dz} N");
                        worst_dz = worst_dz.max(dz);
                        worst_dj = worst_dj.max(dj);
                        checked += 1;
                    }
                }
                let thrust = nmpc.act(&snap.measurement, snap.t, scenario);
                let (next, report) = env.step(&thrust_to_action(&thrust, params.f_max)).unwrap();
                nmpc.observe(&next.thrust);
                u_prev = next.thrust - hover;
                snap = next;
                if report.terminated {
                    break;
                }
            }
        }
        println!(
            "{checked} constrained QPs, max |z − z_clarabel| {worst_dz:e} N, max ΔJ/J {worst_dj:e}"
        );
        assert!(checked >= 50, "only {checked} constrained QPs");
    }

    #[test]
    #[ignore = "timing study; run with --ignored --nocapture"]
    fn qp_timing_study() {
        let fx = mpc_fixture();
        let ad = to_mat12(&fixture_matrix(&fx["Ad"]));
        let bd = to_mat12x4(&fixture_matrix(&fx["Bd"]));
        for tol in [1e-8, 1e-6, 1e-5] {
            for case in ["step1", "step3"] {
                let mut qp = CondensedMpcQp::new(mpc_fixture_spec(&fx)).unwrap();
                qp.set_tolerance(tol);
                qp.set_model(&ad, &bd);
                let rr = fixture_matrix(&fx[format!("{case}_Rref").as_str()]);
                let refs: Vec<State> = (0..40).map(|k| State::from_fn(|i, _| rr[(k, i)])).collect();
                let t0 = std::time::Instant::now();
                let mut it = 0;
                let mut u = Vector4::zeros();
                for _ in 0..200 {
                    let sol = qp.solve(&State::zeros(), &Vector4::zeros(), &refs).unwrap();
                    it = sol.iterations;
                    u = sol.inputs[0];
                }
                let t_solve = t0.elapsed().as_secs_f64() / 200.0;
                let t1 = std::time::Instant::now();
                for _ in 0..200 {
                    qp.set_model(&ad, &bd);
                }
                let t_model = t1.elapsed().as_secs_f64() / 200.0;
                println!(
                    "tol {tol:e} {case}: solve {:.3} ms ({it} it), set_model {:.3} ms, u0 {:?}",
                    t_solve * 1e3,
                    t_model * 1e3,
                    u.as_slice()
                );
            }
        }
    }

    #[test]
    fn toeplitz_hessian_matches_dense_condensing() {
        let params = crate::model::QuadParams::default();
        let mut x = State::zeros();
        x[idx::PHI] = 0.3;
        x[idx::THETA] = -0.2;
        x[idx::U] = 1.0;
        x[idx::Q] = 0.5;
        let (ac, bc) = crate::model::sdc::sdc_matrices(&params, &x);
        let (ad, bd) = crate::control::discretize::zoh(
            &DMatrix::from_fn(12, 12, |i, j| ac[(i, j)]),
            &DMatrix::from_fn(12, 4, |i, j| bc[(i, j)]),
            0.01,
        )
        .unwrap();
        let (n, m) = (12, 5);
        let q: [f64; 12] = std::array::from_fn(|i| 1.0 + i as f64);
        let r = [0.1, 0.2, 0.3, 0.4];
        let mut qp = CondensedMpcQp::new(MpcQpSpec {
            n,
            m,
            q,
            r,
            lb: -1.0,
            ub: 1.0,
            phi_max: 3.0,
            theta_max: 1.5,
            max_iter: 100,
        })
        .unwrap();
        qp.set_model(&to_mat12(&ad), &to_mat12x4(&bd));
        // Dense Γ built column by column from unit inputs through the prediction.
        let nz = 4 * m;
        let mut gamma = DMatrix::<f64>::zeros(12 * n, nz);
        for col in 0..nz {
            let mut z = vec![0.0; nz];
            z[col] = 1.0;
            let xs = qp.predict(&State::zeros(), &z);
            for (k, xk) in xs.iter().enumerate() {
                for s in 0..12 {
                    gamma[(12 * k + s, col)] = xk[s];
                }
            }
        }
        let qbar = DMatrix::from_diagonal(&DVector::from_fn(12 * n, |i, _| q[i % 12]));
        let mut h = gamma.transpose() * qbar * &gamma;
        for j in 0..m {
            for c in 0..4 {
                h[(4 * j + c, 4 * j + c)] += if j + 1 < m { 2.0 } else { 1.0 } * r[c];
                if j + 1 < m {
                    h[(4 * j + c, 4 * j + 4 + c)] -= r[c];
                    h[(4 * j + 4 + c, 4 * j + c)] -= r[c];
                }
            }
        }
        let err = (&h - qp.hessian()).amax();
        assert!(err < 1e-9 * h.amax(), "Hessian mismatch {err}");
    }
}

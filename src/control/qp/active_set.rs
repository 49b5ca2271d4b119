//! The exact active-set solve of the box-constrained QP (`qp_solver="active_set"`): block
//! principal pivoting on its KKT conditions, certified before it is returned.

use nalgebra::{DMatrix, DVector};

use super::problem::MpcQpSpec;
use crate::control::linalg::dense_cholesky::DenseCholesky;

/// Iteration limit of the active-set solve of the box-constrained QP; beyond it clarabel
/// solves the QP.
pub(super) const PIVOT_MAX_ITER: u32 = 200;
/// Block pivots in a row that may fail to lower the number of infeasible inputs before the
/// active-set solve moves one input at a time.
const BLOCK_TRIALS: u32 = 6;

/// The box-constrained QP min ½z'Hz + f'z, lb ≤ z ≤ ub of one solve (the thrust bounds
/// only), solved exactly by active sets: each working set W holds its inputs at given
/// values and leaves the others free, and the minimizer for W comes either from the
/// Schur form z = z* + (H⁻¹)_{:,W} λ with (H⁻¹)_{WW} λ = z_W − z*_W (few held inputs; the
/// columns of H⁻¹ come from the factor of H, each when first needed) or from the reduced
/// Hessian H_FF z_F = −(f_F + H_FW z_W) (few free ones). z* = −H⁻¹f.
pub(super) struct BoxQp<'a> {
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
    pub(super) fn new(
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
    pub(super) fn solve(&mut self) -> (Option<DVector<f64>>, u32) {
        let nz = self.f.len();
        let (lb, ub) = (self.lb, self.ub);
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
            self.working_set(&side, &mut fixed, &mut values, &mut free);
            let Some(mut z) = self.with_fixed(&fixed, &values, &free) else {
                return (None, it);
            };
            let g = self.gradient(&z);
            self.infeasible_moves(&side, &z, &g, &mut moves);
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

    /// The working set of `side` (−1: held on lb, +1: held on ub, 0: free): the held
    /// inputs into `fixed` with their bound values (N) into `values`, the others into `free`.
    fn working_set(
        &self,
        side: &[i8],
        fixed: &mut Vec<usize>,
        values: &mut Vec<f64>,
        free: &mut Vec<usize>,
    ) {
        let (lb, ub) = (self.lb, self.ub);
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
    }

    /// The infeasible inputs of the minimizer `z` (N) with gradient `g` for the working
    /// set `side`, each with the side it moves to, into `moves`: a free input beyond a
    /// bound (by more than 1e-9 N) goes onto it, a held one whose gradient pulls it off its
    /// bound goes free.
    fn infeasible_moves(
        &self,
        side: &[i8],
        z: &DVector<f64>,
        g: &DVector<f64>,
        moves: &mut Vec<(usize, i8)>,
    ) {
        let (lb, ub) = (self.lb, self.ub);
        let tol_z = 1e-9;
        moves.clear();
        for i in 0..self.f.len() {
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
    }
}

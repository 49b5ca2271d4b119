//! Linear MPC on the hover model (thesis ch. 3).
//!
//! Model: the ZOH discretization (Ts = `params.dt`) of the hover linearization, in the
//! heading frame of [`super::ControlFrame`] (where the state's yaw is 0, the heading the
//! model is linearized at; the model is translation invariant, so the absolute state in
//! that frame is used directly) and with inputs u = F − F_h. Horizons N = 40, M = 25 by default; cost and
//! constraints as in [`super::qp`]. The Hessian is constant, so each step only updates the
//! linear term of the reused clarabel solver.

use std::time::Instant;

use nalgebra::Vector4;

use super::defaults::ControllerConfig;
use super::qp::{CondensedMpcQp, MpcQpSpec};
use super::{
    saturate, to_dmatrix, unwrap_angles, ControlFrame, Controller, Diagnostics, LqrFallback,
    SolveStatus,
};
use crate::error::Result;
use crate::model::sdc::{hover_linearization, Mat12, Mat12x4};
use crate::model::{QuadParams, State, Thrust};
use crate::scenario::Scenario;

/// Linear MPC with the hover model.
pub struct LinearMpc {
    params: QuadParams,
    qp: CondensedMpcQp,
    fallback: LqrFallback,
    u_prev: Vector4<f64>,
    refs: Vec<State>,
    max_yaw_error: f64,
    diag: Diagnostics,
}

/// Builds the condensed QP of a configuration.
pub(crate) fn build_qp(params: &QuadParams, cfg: &ControllerConfig) -> Result<CondensedMpcQp> {
    let fh = params.hover_thrust();
    let mut qp = CondensedMpcQp::new(MpcQpSpec {
        n: cfg.horizon,
        m: cfg.control_horizon,
        q: cfg.weights.q,
        r: cfg.weights.r,
        lb: -fh,
        ub: params.f_max - fh,
        phi_max: cfg.max_roll,
        theta_max: cfg.max_pitch,
        max_iter: cfg.max_iter,
    })?;
    qp.set_shortcut(!cfg.clarabel_every_step);
    Ok(qp)
}

/// Fills `refs[k−1]` with the reference state at t + k Ts in `frame`, k = 1..N.
pub(crate) fn fill_refs(
    params: &QuadParams,
    reference: &dyn Scenario,
    t: f64,
    frame: &ControlFrame,
    refs: &mut Vec<State>,
    n: usize,
) {
    refs.clear();
    for k in 1..=n {
        refs.push(frame.reference(params, reference, t + k as f64 * params.dt));
    }
}

/// The shared MPC step: solve, then apply u_0 or fall back. Returns the thrust. `state`,
/// `refs` and `x_ref_now` are in the controller's [`ControlFrame`].
#[allow(clippy::too_many_arguments)]
pub(crate) fn mpc_step(
    params: &QuadParams,
    qp: &mut CondensedMpcQp,
    fallback: &LqrFallback,
    u_prev: &mut Vector4<f64>,
    refs: &[State],
    state: &State,
    x_ref_now: &State,
    diag: &mut Diagnostics,
    start: Instant,
) -> Thrust {
    let fh = params.hover_thrust();
    let mut status = SolveStatus::NonFinite;
    let mut iterations = 0;
    let mut thrust = None;
    if state.iter().all(|v| v.is_finite()) {
        // The QP works on the absolute state; moving its angles by whole turns to within π
        // of the reference makes every predicted error the wrapped one (the hover and SDC
        // models do not depend on the angles' whole turns).
        let x0 = unwrap_angles(state, x_ref_now);
        match qp.solve(&x0, u_prev, refs) {
            Ok(sol) => {
                status = SolveStatus::from_clarabel(sol.status);
                iterations = sol.iterations;
                let u0 = sol.inputs[0];
                if status.is_ok() && u0.iter().all(|v| v.is_finite()) {
                    thrust = Some(saturate(&(Thrust::repeat(fh) + u0), params));
                } else if status.is_ok() {
                    status = SolveStatus::NonFinite;
                }
            }
            Err(_) => status = SolveStatus::NumericalError,
        }
    }
    let fell_back = thrust.is_none();
    let f = thrust.unwrap_or_else(|| fallback.act(state, x_ref_now));
    *u_prev = f - Thrust::repeat(fh);
    diag.record(start.elapsed().as_secs_f64(), iterations, status, fell_back);
    f
}

impl LinearMpc {
    /// Linear MPC with a resolved configuration.
    pub fn new(params: &QuadParams, cfg: &ControllerConfig) -> Result<Self> {
        params.validate()?;
        let (a, b) = hover_linearization(params);
        let (ad, bd) = super::zoh(&to_dmatrix(&a), &to_dmatrix(&b), params.dt)?;
        let mut qp = build_qp(params, cfg)?;
        qp.set_model(
            &Mat12::from_fn(|i, j| ad[(i, j)]),
            &Mat12x4::from_fn(|i, j| bd[(i, j)]),
        );
        Ok(Self {
            params: params.clone(),
            qp,
            fallback: LqrFallback::new(params, &cfg.weights.q, &cfg.weights.r)?,
            u_prev: Vector4::zeros(),
            refs: Vec::with_capacity(cfg.horizon),
            max_yaw_error: cfg.max_yaw_error,
            diag: Diagnostics::default(),
        })
    }
}

impl Controller for LinearMpc {
    fn name(&self) -> &'static str {
        "mpc"
    }

    fn reset(&mut self) {
        self.u_prev = Vector4::zeros();
        self.diag.clear();
    }

    fn act(&mut self, state: &State, t: f64, reference: &dyn Scenario) -> Thrust {
        let start = Instant::now();
        let n = self.qp.horizon();
        let frame = ControlFrame::new(state, 0.0, self.max_yaw_error);
        fill_refs(&self.params, reference, t, &frame, &mut self.refs, n);
        let x_ref = frame.reference(&self.params, reference, t);
        mpc_step(
            &self.params,
            &mut self.qp,
            &self.fallback,
            &mut self.u_prev,
            &self.refs,
            &frame.state(state),
            &x_ref,
            &mut self.diag,
            start,
        )
    }

    fn diagnostics(&self) -> &Diagnostics {
        &self.diag
    }
}

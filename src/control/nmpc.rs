//! SDC-based nonlinear MPC (thesis ch. 5, eqs. 5.2–5.6).
//!
//! At every step the SDC matrices A(x_k), B(x_k) of [`crate::model::sdc`] at the current
//! state (in the heading frame of [`super::ControlFrame`]) are ZOH-discretized and replace the hover model in the condensed MPC QP. As in the
//! thesis, the frozen pair is applied to the whole predicted state over the horizon:
//! x_{j+1} = A_d(x_k) x_j + B_d(x_k) u_j. Because the SDC form is exact, the prediction's
//! first derivative at x_k equals the nonlinear model's (including gravity and the
//! attitude coupling), so the prediction is consistent about the current state; it is
//! only the freezing over the horizon that approximates. The Hessian changes every step
//! and is rebuilt in O(N M) with the block-Toeplitz recursion, then written into the reused
//! clarabel solver with `update_P`.

use std::time::Instant;

use nalgebra::Vector4;

use super::defaults::ControllerConfig;
use super::mpc::{build_qp, fill_refs, mpc_step};
use super::qp::CondensedMpcQp;
use super::{to_dmatrix, ControlFrame, Controller, Diagnostics, LqrFallback};
use crate::error::Result;
use crate::model::sdc::{sdc_matrices, Mat12, Mat12x4};
use crate::model::{QuadParams, State, Thrust};
use crate::scenario::Scenario;

/// SDC-NMPC controller.
pub struct SdcNmpc {
    params: QuadParams,
    qp: CondensedMpcQp,
    fallback: LqrFallback,
    u_prev: Vector4<f64>,
    refs: Vec<State>,
    max_yaw_error: f64,
    pitch_guard: f64,
    diag: Diagnostics,
}

impl SdcNmpc {
    /// SDC-NMPC with a resolved configuration.
    pub fn new(params: &QuadParams, cfg: &ControllerConfig) -> Result<Self> {
        params.validate()?;
        Ok(Self {
            params: params.clone(),
            qp: build_qp(params, cfg)?,
            fallback: LqrFallback::new(params, &cfg.weights.q, &cfg.weights.r)?,
            u_prev: Vector4::zeros(),
            refs: Vec::with_capacity(cfg.horizon),
            max_yaw_error: cfg.max_yaw_error,
            pitch_guard: cfg.pitch_guard,
            diag: Diagnostics::default(),
        })
    }

    /// Rebuilds the prediction model at `state`; false if it could not be built.
    fn update_model(&mut self, state: &State) -> bool {
        if !super::in_domain(state, self.pitch_guard) {
            return false;
        }
        let (a, b) = sdc_matrices(&self.params, state);
        match super::zoh(&to_dmatrix(&a), &to_dmatrix(&b), self.params.dt) {
            Ok((ad, bd)) => {
                self.qp.set_model(
                    &Mat12::from_fn(|i, j| ad[(i, j)]),
                    &Mat12x4::from_fn(|i, j| bd[(i, j)]),
                );
                true
            }
            Err(_) => false,
        }
    }
}

impl Controller for SdcNmpc {
    fn name(&self) -> &'static str {
        "nmpc"
    }

    fn reset(&mut self) {
        self.u_prev = Vector4::zeros();
        self.qp.reset_solver();
        self.diag.clear();
    }

    fn act(&mut self, state: &State, t: f64, reference: &dyn Scenario) -> Thrust {
        let start = Instant::now();
        let frame = ControlFrame::new(state, 0.0, self.max_yaw_error);
        let x_ref = frame.reference(&self.params, reference, t);
        let state = &frame.state(state);
        if !self.update_model(state) {
            let f = self.fallback.act(state, &x_ref);
            self.u_prev = f - Thrust::repeat(self.params.hover_thrust());
            self.diag.record(
                start.elapsed().as_secs_f64(),
                0,
                super::SolveStatus::NonFinite,
                true,
            );
            return f;
        }
        let n = self.qp.horizon();
        fill_refs(&self.params, reference, t, &frame, &mut self.refs, n);
        mpc_step(
            &self.params,
            &mut self.qp,
            &self.fallback,
            &mut self.u_prev,
            &self.refs,
            state,
            &x_ref,
            self.pitch_guard,
            &mut self.diag,
            start,
        )
    }

    fn observe(&mut self, applied: &Thrust) {
        if applied.iter().all(|v| v.is_finite()) {
            self.u_prev = applied - Thrust::repeat(self.params.hover_thrust());
        }
    }

    fn diagnostics(&self) -> &Diagnostics {
        &self.diag
    }
}

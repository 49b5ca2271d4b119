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

use super::defaults::ControllerConfig;
use super::mpc_core::MpcCore;
use super::qp::CondensedMpcQp;
use super::{Controller, Diagnostics};
use crate::error::Result;
use crate::model::sdc::sdc_matrices;
use crate::model::{QuadParams, State, Thrust};
use crate::scenario::Scenario;

/// SDC-NMPC controller.
pub struct SdcNmpc {
    core: MpcCore,
}

impl SdcNmpc {
    /// SDC-NMPC with a resolved configuration.
    pub fn new(params: &QuadParams, cfg: &ControllerConfig) -> Result<Self> {
        Ok(Self {
            core: MpcCore::new(params, cfg)?,
        })
    }
}

/// Rebuilds the prediction model of `qp` at the (control-frame) `state`; false outside
/// the controller's domain (see [`super::in_domain`]) or when the model cannot be built.
fn update_model(
    params: &QuadParams,
    qp: &mut CondensedMpcQp,
    state: &State,
    pitch_guard: f64,
) -> bool {
    if !super::in_domain(state, pitch_guard) {
        return false;
    }
    let (a, b) = sdc_matrices(params, state);
    match super::zoh_quadrotor(&a, &b, params.dt) {
        Ok((ad, bd)) => {
            qp.set_model(&ad, &bd);
            true
        }
        Err(_) => false,
    }
}

impl Controller for SdcNmpc {
    fn name(&self) -> &'static str {
        "nmpc"
    }

    fn reset(&mut self) {
        self.core.reset();
    }

    fn act(&mut self, state: &State, t: f64, reference: &dyn Scenario) -> Thrust {
        self.core.act(state, t, reference, update_model)
    }

    fn observe(&mut self, applied: &Thrust) {
        self.core.observe(applied);
    }

    fn diagnostics(&self) -> &Diagnostics {
        self.core.diagnostics()
    }
}

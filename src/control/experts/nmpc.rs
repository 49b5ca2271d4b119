//! SDC-based nonlinear MPC (thesis ch. 5, eqs. 5.2–5.6).
//!
//! At every step the SDC matrices A(x_k), B(x_k) of [`crate::model::sdc`] (with the split
//! [`VELOCITY_SHARE`] of their ω × v terms) at the current
//! state (in the heading frame of [`crate::control::ControlFrame`]) are ZOH-discretized and replace the hover model in the condensed MPC QP. As in the
//! thesis, the frozen pair is applied to the whole predicted state over the horizon:
//! x_{j+1} = A_d(x_k) x_j + B_d(x_k) u_j. Because the SDC form is exact, the prediction's
//! first derivative at x_k equals the nonlinear model's (including gravity and the
//! attitude coupling), so the prediction is consistent about the current state; it is
//! only the freezing over the horizon that approximates. The Hessian changes every step
//! and is rebuilt in O(N M) with the block-Toeplitz recursion, then written into the reused
//! clarabel solver with `update_P`.
//!
//! With lagging motors ([`SdcNmpc::lagged`]) A(x), B(x) are augmented with the rotor thrusts
//! (`control::actuator`): 16 states, the thrust commands as inputs, discretized exactly.

use super::mpc_core::MpcCore;
use crate::control::actuator::Discretization;
use crate::control::controller::{Controller, Diagnostics};
use crate::control::defaults::ControllerConfig;
use crate::control::qp::CondensedMpcQp;
use crate::error::Result;
use crate::model::sdc::sdc_matrices_split;
use crate::model::{QuadParams, State, Thrust};
use crate::scenario::Scenario;

/// Share of the ω × v terms of the SDC model on its velocity columns, the rest on the rate
/// columns ([`sdc_matrices_split`]). Both are exact at the current state; they differ in
/// what the model frozen over the horizon predicts. With every term on the velocity
/// columns (the SDRE's split) the prediction has a pitch rate move no velocity, and in a
/// fast climb the NMPC then drives a growing pitch oscillation. `examples/sdc_split.rs`
/// measures it on 50 held-out `random` references (seeds 10000–10049): shares 1.0 / 0.75
/// give 3 / 0 crashes and 1.53 / 0.37 cm mean RMS, the thesis scenarios moving by −2 % to
/// +13 %; 0.5 flies too but costs the helix 43 %. The blend keeps share 1 for its NMPC:
/// with 0.75 its helix RMS rises from 1.10 to 1.94 cm (though its 2 crashes go).
pub const VELOCITY_SHARE: f64 = 0.75;

/// SDC-NMPC controller, predicting `NX` states (12, or 16 with lagging motors).
pub struct SdcNmpc<const NX: usize = 12> {
    core: MpcCore<NX>,
    /// Share of the SDC model's ω × v terms on its velocity columns.
    velocity_share: f64,
}

impl SdcNmpc<12> {
    /// SDC-NMPC with a resolved configuration.
    pub fn new(params: &QuadParams, cfg: &ControllerConfig) -> Result<Self> {
        Ok(Self {
            core: MpcCore::new(params, cfg, Discretization::instantaneous())?,
            velocity_share: VELOCITY_SHARE,
        })
    }
}

impl SdcNmpc<16> {
    /// SDC-NMPC predicting with rotor thrusts that lag their commands by `tau` (s, > 0).
    pub fn lagged(params: &QuadParams, cfg: &ControllerConfig, tau: f64) -> Result<Self> {
        Ok(Self {
            core: MpcCore::new(params, cfg, Discretization::lagged(tau))?,
            velocity_share: VELOCITY_SHARE,
        })
    }
}

impl<const NX: usize> SdcNmpc<NX> {
    /// The same controller with `share` of the SDC model's ω × v terms on its velocity
    /// columns (1: the SDRE's split, which the blend's NMPC keeps). Clamped to [0, 1]; a
    /// NaN keeps [`VELOCITY_SHARE`].
    pub fn with_velocity_share(mut self, share: f64) -> Self {
        if !share.is_nan() {
            self.velocity_share = share.clamp(0.0, 1.0);
        }
        self
    }
}

/// Rebuilds the prediction model of `qp` at the (control-frame) `state`; false outside
/// the controller's domain (see [`super::fallback::in_domain`]) or when the model cannot be built.
fn update_model<const NX: usize>(
    params: &QuadParams,
    model: &Discretization<NX>,
    qp: &mut CondensedMpcQp<NX>,
    state: &State,
    pitch_guard: f64,
    velocity_share: f64,
) -> bool {
    if !super::fallback::in_domain(state, pitch_guard) {
        return false;
    }
    let (a, b) = sdc_matrices_split(params, state, velocity_share);
    match model.apply(params, &a, &b) {
        Ok((ad, bd)) => {
            qp.set_model(&ad, &bd);
            true
        }
        Err(_) => false,
    }
}

impl<const NX: usize> Controller for SdcNmpc<NX> {
    fn name(&self) -> &'static str {
        "nmpc"
    }

    fn reset(&mut self) {
        self.core.reset();
    }

    fn act(&mut self, state: &State, t: f64, reference: &dyn Scenario) -> Thrust {
        let share = self.velocity_share;
        self.core.act(
            state,
            t,
            reference,
            |params, model, qp, state, pitch_guard| {
                update_model(params, model, qp, state, pitch_guard, share)
            },
        )
    }

    fn observe(&mut self, applied: &Thrust) {
        self.core.observe(applied);
    }

    fn set_rotor_thrust(&mut self, rotor: &Thrust) {
        self.core.set_rotor_thrust(rotor);
    }

    fn diagnostics(&self) -> &Diagnostics {
        self.core.diagnostics()
    }
}

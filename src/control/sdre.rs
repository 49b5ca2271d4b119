//! State-dependent Riccati equation controller (thesis ch. 4).
//!
//! Every step, in the heading frame of [`super::ControlFrame`]: A(x), B(x) from the exact
//! SDC factorization → ZOH over Ts → DARE (eq. 4.5)
//! → K(x) (eq. 4.6) → F = F_h − K(x) (x − x_ref), saturated to [0, f_max]. A failed
//! Riccati solve (or a non-finite state) falls back to the hover-LQR gain.

use std::time::Instant;

use super::defaults::ControllerConfig;
use super::{
    riccati_fixed, saturate, state_error, ControlFrame, Controller, Diagnostics, LqrFallback,
    SolveStatus, DEFAULT_MAX_YAW_ERROR, DEFAULT_PITCH_GUARD,
};
use crate::error::Result;
use crate::model::sdc::sdc_matrices;
use crate::model::{QuadParams, State, Thrust};
use crate::scenario::Scenario;
use nalgebra::SMatrix;

/// SDRE controller.
pub struct Sdre {
    params: QuadParams,
    q: SMatrix<f64, 12, 12>,
    r: SMatrix<f64, 4, 4>,
    fallback: LqrFallback,
    max_yaw_error: f64,
    pitch_guard: f64,
    diag: Diagnostics,
}

impl Sdre {
    /// SDRE with a resolved configuration (uses `cfg.weights`).
    pub fn new(params: &QuadParams, cfg: &ControllerConfig) -> Result<Self> {
        Ok(Self::with_weights(params, &cfg.weights.q, &cfg.weights.r)?
            .with_max_yaw_error(cfg.max_yaw_error)
            .with_pitch_guard(cfg.pitch_guard))
    }

    /// The same controller handing over to its fallback from |θ| ≥ `pitch_guard` (rad).
    pub fn with_pitch_guard(mut self, pitch_guard: f64) -> Self {
        self.pitch_guard = pitch_guard;
        self
    }

    /// The same controller acting on a yaw error bounded by `max_yaw_error` (rad; see
    /// [`ControlFrame`]).
    pub fn with_max_yaw_error(mut self, max_yaw_error: f64) -> Self {
        self.max_yaw_error = max_yaw_error;
        self
    }

    /// SDRE with diagonal weights `q` (12) and `r` (4) and the default yaw-error bound.
    pub fn with_weights(params: &QuadParams, q: &[f64; 12], r: &[f64; 4]) -> Result<Self> {
        params.validate()?;
        Ok(Self {
            params: params.clone(),
            q: SMatrix::from_diagonal(&(*q).into()),
            r: SMatrix::from_diagonal(&(*r).into()),
            fallback: LqrFallback::new(params, q, r)?,
            max_yaw_error: DEFAULT_MAX_YAW_ERROR,
            pitch_guard: DEFAULT_PITCH_GUARD,
            diag: Diagnostics::default(),
        })
    }

    /// The SDRE gain K(x) (4×12) at `state`; an error outside the controller's domain
    /// (a non-finite state or |θ| ≥ the pitch guard).
    pub fn gain(&self, state: &State) -> Result<SMatrix<f64, 4, 12>> {
        if !super::in_domain(state, self.pitch_guard) {
            return Err(crate::error::Error::InvalidState(format!(
                "SDRE needs a finite state with |theta| < {} rad",
                self.pitch_guard
            )));
        }
        let (a, b) = sdc_matrices(&self.params, state);
        let (ad, bd) = super::zoh_quadrotor(&a, &b, self.params.dt)?;
        let (k, _) = riccati_fixed::lqr_quadrotor(&ad, &bd, &self.q, &self.r)?;
        Ok(k)
    }
}

impl Controller for Sdre {
    fn name(&self) -> &'static str {
        "sdre"
    }

    fn reset(&mut self) {
        self.diag.clear();
    }

    fn act(&mut self, state: &State, t: f64, reference: &dyn Scenario) -> Thrust {
        let start = Instant::now();
        let frame = ControlFrame::new(state, 0.0, self.max_yaw_error);
        let x_ref = frame.reference(&self.params, reference, t);
        let state = &frame.state(state);
        let fh = Thrust::repeat(self.params.hover_thrust());
        let (f, status) = match self.gain(state) {
            Ok(k) => {
                let f = fh - k * state_error(state, &x_ref);
                if f.iter().all(|v| v.is_finite()) {
                    (Some(saturate(&f, &self.params)), SolveStatus::Solved)
                } else {
                    (None, SolveStatus::NonFinite)
                }
            }
            Err(crate::error::Error::InvalidState(_)) => (None, SolveStatus::NonFinite),
            Err(_) => (None, SolveStatus::NumericalError),
        };
        let fell_back = f.is_none();
        let f = f.unwrap_or_else(|| self.fallback.act(state, &x_ref));
        self.diag
            .record(start.elapsed().as_secs_f64(), 0, status, fell_back);
        f
    }

    fn diagnostics(&self) -> &Diagnostics {
        &self.diag
    }
}

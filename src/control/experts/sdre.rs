//! State-dependent Riccati equation controller (thesis ch. 4).
//!
//! Every step, in the heading frame of [`crate::control::ControlFrame`]: A(x), B(x) from the exact
//! SDC factorization → ZOH over Ts → DARE (eq. 4.5)
//! → K(x) (eq. 4.6) → F = F_h − K(x) (x − x_ref), saturated to [0, f_max]. A failed
//! Riccati solve (or a non-finite state) falls back to the hover-LQR gain.
//!
//! With lagging motors ([`Sdre::lagged`]) A(x), B(x) are augmented with the rotor thrusts
//! (`control::actuator`) and the gain K(x) (4 × 16) acts on [x − x_ref; F − F_h], the
//! rotors' present thrust deviations included.

use std::time::Instant;

use super::fallback::{saturate_with_priority, LqrFallback, DEFAULT_PITCH_GUARD};
use crate::control::actuator::{Discretization, RotorDeviation};
use crate::control::controller::{Controller, Diagnostics, SolveStatus};
use crate::control::defaults::ControllerConfig;
use crate::control::frame::{state_error, ControlFrame, DEFAULT_MAX_YAW_ERROR};
use crate::control::linalg::riccati_fixed;
use crate::error::Result;
use crate::model::sdc::sdc_matrices;
use crate::model::{QuadParams, State, Thrust};
use crate::scenario::Scenario;
use nalgebra::SMatrix;

/// SDRE controller on a model of `NX` states (12, or 16 with lagging motors).
pub struct Sdre<const NX: usize = 12> {
    params: QuadParams,
    q: SMatrix<f64, NX, NX>,
    r: SMatrix<f64, 4, 4>,
    model: Discretization<NX>,
    /// The rotor thrusts now (16-state model only).
    rotor: RotorDeviation,
    fallback: LqrFallback,
    max_yaw_error: f64,
    pitch_guard: f64,
    diag: Diagnostics,
}

impl Sdre<12> {
    /// SDRE with a resolved configuration (uses `cfg.weights`).
    pub fn new(params: &QuadParams, cfg: &ControllerConfig) -> Result<Self> {
        Ok(Self::with_weights(params, &cfg.weights.q, &cfg.weights.r)?
            .with_max_yaw_error(cfg.max_yaw_error)
            .with_pitch_guard(cfg.pitch_guard))
    }

    /// SDRE with diagonal weights `q` (12) and `r` (4) and the default yaw-error bound.
    pub fn with_weights(params: &QuadParams, q: &[f64; 12], r: &[f64; 4]) -> Result<Self> {
        Self::with_model(params, q, r, Discretization::instantaneous())
    }
}

impl Sdre<16> {
    /// SDRE with a resolved configuration planning with rotor thrusts that lag their
    /// commands by `tau` (s, > 0).
    pub fn lagged(params: &QuadParams, cfg: &ControllerConfig, tau: f64) -> Result<Self> {
        Ok(
            Self::lagged_with_weights(params, &cfg.weights.q, &cfg.weights.r, tau)?
                .with_max_yaw_error(cfg.max_yaw_error)
                .with_pitch_guard(cfg.pitch_guard),
        )
    }

    /// [`Sdre::lagged`] with diagonal weights `q` (12; the rotor thrusts get none) and `r`.
    pub fn lagged_with_weights(
        params: &QuadParams,
        q: &[f64; 12],
        r: &[f64; 4],
        tau: f64,
    ) -> Result<Self> {
        Self::with_model(params, q, r, Discretization::lagged(tau))
    }
}

impl<const NX: usize> Sdre<NX> {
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

    fn with_model(
        params: &QuadParams,
        q: &[f64; 12],
        r: &[f64; 4],
        model: Discretization<NX>,
    ) -> Result<Self> {
        params.validate()?;
        let scale = super::fallback::input_weight_scale(params);
        Ok(Self {
            params: params.clone(),
            q: SMatrix::from_fn(|i, j| if i == j && i < 12 { q[i] } else { 0.0 }),
            r: SMatrix::from_fn(|i, j| if i == j { r[i] * scale } else { 0.0 }),
            model,
            rotor: RotorDeviation::new(params),
            fallback: LqrFallback::new(params, q, r)?,
            max_yaw_error: DEFAULT_MAX_YAW_ERROR,
            pitch_guard: DEFAULT_PITCH_GUARD,
            diag: Diagnostics::default(),
        })
    }

    /// The SDRE gain K(x) (4 × NX) at `state`; an error outside the controller's domain
    /// (a non-finite state or |θ| ≥ the pitch guard).
    pub fn gain(&self, state: &State) -> Result<SMatrix<f64, 4, NX>> {
        if !super::fallback::in_domain(state, self.pitch_guard) {
            return Err(crate::error::Error::InvalidState(format!(
                "SDRE needs a finite state with |theta| < {} rad",
                self.pitch_guard
            )));
        }
        let (a, b) = sdc_matrices(&self.params, state);
        let (ad, bd) = self.model.apply(&self.params, &a, &b)?;
        let (k, _) = riccati_fixed::lqr_fixed(&ad, &bd, &self.q, &self.r)?;
        Ok(k)
    }
}

pub use super::fallback::{bounded_position_error, MAX_POSITION_ERROR};

impl<const NX: usize> Controller for Sdre<NX> {
    fn name(&self) -> &'static str {
        "sdre"
    }

    fn reset(&mut self) {
        self.rotor.reset();
        self.diag.clear();
    }

    fn set_rotor_thrust(&mut self, rotor: &Thrust) {
        self.rotor.set(rotor);
    }

    fn act(&mut self, state: &State, t: f64, reference: &dyn Scenario) -> Thrust {
        let start = Instant::now();
        let frame = ControlFrame::new(state, 0.0, self.max_yaw_error);
        let x_ref = frame.reference(&self.params, reference, t);
        let state = &frame.state(state);
        let fh = Thrust::repeat(self.params.hover_thrust());
        let (f, status) = match self.gain(state) {
            Ok(k) => {
                let e = self
                    .rotor
                    .lift::<NX>(&bounded_position_error(&state_error(state, &x_ref)));
                let f = fh - k * e;
                if f.iter().all(|v| v.is_finite()) {
                    (
                        Some(saturate_with_priority(&f, &self.params)),
                        SolveStatus::Solved,
                    )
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

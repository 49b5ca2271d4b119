//! NMPC + SDRE blend (thesis ch. 6, eq. 6.1): U = α U_nmpc + (1 − α) U_sdre.
//!
//! Both parts act on the same state every step; the convex combination of two thrusts in
//! [0, f_max] stays in [0, f_max]. α defaults to thesis Table 6.1. The NMPC part uses the
//! configuration's weights, the SDRE part `cfg.sdre_weights`.

use std::time::Instant;

use super::defaults::ControllerConfig;
use super::{saturate, Controller, Diagnostics, SdcNmpc, Sdre};
use crate::error::Result;
use crate::model::{QuadParams, State, Thrust};
use crate::scenario::Scenario;

/// The blended controller.
pub struct Blended {
    params: QuadParams,
    alpha: f64,
    nmpc: SdcNmpc,
    sdre: Sdre,
    diag: Diagnostics,
}

impl Blended {
    /// Blend with a resolved configuration.
    pub fn new(params: &QuadParams, cfg: &ControllerConfig) -> Result<Self> {
        Ok(Self {
            params: params.clone(),
            alpha: cfg.alpha,
            nmpc: SdcNmpc::new(params, cfg)?,
            sdre: Sdre::with_weights(params, &cfg.sdre_weights.q, &cfg.sdre_weights.r)?
                .with_max_yaw_error(cfg.max_yaw_error),
            diag: Diagnostics::default(),
        })
    }

    /// The blend factor α.
    pub fn alpha(&self) -> f64 {
        self.alpha
    }
}

impl Controller for Blended {
    fn name(&self) -> &'static str {
        "blended"
    }

    fn reset(&mut self) {
        self.nmpc.reset();
        self.sdre.reset();
        self.diag.clear();
    }

    fn act(&mut self, state: &State, t: f64, reference: &dyn Scenario) -> Thrust {
        let start = Instant::now();
        let fn_ = self.nmpc.act(state, t, reference);
        let fs = self.sdre.act(state, t, reference);
        let f = saturate(&(fn_ * self.alpha + fs * (1.0 - self.alpha)), &self.params);
        let dn = self.nmpc.diagnostics();
        let ds = self.sdre.diagnostics();
        let fell_back = dn.last_was_fallback || ds.last_was_fallback;
        let status = if dn.last_was_fallback {
            dn.status
        } else {
            ds.status
        };
        let iterations = dn.iterations;
        self.diag
            .record(start.elapsed().as_secs_f64(), iterations, status, fell_back);
        f
    }

    fn diagnostics(&self) -> &Diagnostics {
        &self.diag
    }
}

//! NMPC + SDRE blend (thesis ch. 6, eq. 6.1): U = α U_nmpc + (1 − α) U_sdre.
//!
//! Both parts act on the same state every step; the convex combination of two thrusts in
//! [0, f_max] stays in [0, f_max]. The blended thrust is what is applied, so it (not the
//! NMPC's own output) is the NMPC's previous input u_{−1} at the next step. α defaults to thesis Table 6.1. The NMPC part uses the
//! configuration's weights, the SDRE part `cfg.sdre_weights`.

use std::time::Instant;

use super::fallback::saturate;
use super::nmpc::SdcNmpc;
use super::sdre::Sdre;
use crate::control::controller::{Controller, Diagnostics};
use crate::control::defaults::ControllerConfig;
use crate::error::Result;
use crate::model::{QuadParams, State, Thrust};
use crate::scenario::Scenario;

/// The blended controller, its parts predicting `NX` states (12, or 16 with lagging
/// motors).
pub struct Blended<const NX: usize = 12> {
    params: QuadParams,
    alpha: f64,
    nmpc: SdcNmpc<NX>,
    sdre: Sdre<NX>,
    diag: Diagnostics,
}

impl<const NX: usize> Blended<NX> {
    /// The same blend with its NMPC's SDC split set to `share` (see
    /// [`SdcNmpc::with_velocity_share`]; the blend's own default is 1).
    pub fn with_nmpc_velocity_share(mut self, share: f64) -> Self {
        self.nmpc = self.nmpc.with_velocity_share(share);
        self
    }

    /// The blend factor α.
    pub fn alpha(&self) -> f64 {
        self.alpha
    }
}

impl Blended<16> {
    /// Blend with a resolved configuration whose parts plan with rotor thrusts that lag
    /// their commands by `tau` (s, > 0).
    pub fn lagged(params: &QuadParams, cfg: &ControllerConfig, tau: f64) -> Result<Self> {
        Ok(Self {
            params: params.clone(),
            alpha: cfg.alpha,
            nmpc: SdcNmpc::lagged(params, cfg, tau)?.with_velocity_share(1.0),
            sdre: Sdre::lagged_with_weights(params, &cfg.sdre_weights.q, &cfg.sdre_weights.r, tau)?
                .with_max_yaw_error(cfg.max_yaw_error)
                .with_pitch_guard(cfg.pitch_guard),
            diag: Diagnostics::default(),
        })
    }
}

impl Blended<12> {
    /// Blend with a resolved configuration.
    pub fn new(params: &QuadParams, cfg: &ControllerConfig) -> Result<Self> {
        Ok(Self {
            params: params.clone(),
            alpha: cfg.alpha,
            // The SDRE's split of the SDC model (see `nmpc::VELOCITY_SHARE`).
            nmpc: SdcNmpc::new(params, cfg)?.with_velocity_share(1.0),
            sdre: Sdre::with_weights(params, &cfg.sdre_weights.q, &cfg.sdre_weights.r)?
                .with_max_yaw_error(cfg.max_yaw_error)
                .with_pitch_guard(cfg.pitch_guard),
            diag: Diagnostics::default(),
        })
    }
}

impl<const NX: usize> Controller for Blended<NX> {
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
        // The blend is what is applied: it is the NMPC's previous input at the next step.
        self.nmpc.observe(&f);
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

    fn observe(&mut self, applied: &Thrust) {
        self.nmpc.observe(applied);
    }

    fn set_rotor_thrust(&mut self, rotor: &Thrust) {
        self.nmpc.set_rotor_thrust(rotor);
        self.sdre.set_rotor_thrust(rotor);
    }

    fn diagnostics(&self) -> &Diagnostics {
        &self.diag
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::defaults::ControllerOptions;
    use crate::control::test_support::Circle;
    use crate::model::idx;

    fn circle() -> Circle {
        Circle::standard()
    }

    fn state(t: f64) -> State {
        let mut x = State::zeros();
        x[idx::Z] = -1.0;
        x[idx::X] = 0.05 * t;
        x[idx::THETA] = -0.02;
        x[idx::U] = 0.3;
        x
    }

    /// The NMPC inside the blend remembers the blended thrust (what is applied) as its
    /// previous input: the blend's second action equals α NMPC + (1 − α) SDRE of parts
    /// acting alone, where the NMPC was told the blend's first action.
    #[test]
    fn the_nmpc_part_remembers_the_blended_input() {
        let p = QuadParams::default();
        let cfg = ControllerOptions::default()
            .resolve("blended", "helix")
            .unwrap();
        let mut blend = Blended::new(&p, &cfg).unwrap();
        let mut nmpc = SdcNmpc::new(&p, &cfg).unwrap().with_velocity_share(1.0);
        let mut own = SdcNmpc::new(&p, &cfg).unwrap().with_velocity_share(1.0);
        let mut sdre = Sdre::with_weights(&p, &cfg.sdre_weights.q, &cfg.sdre_weights.r)
            .unwrap()
            .with_max_yaw_error(cfg.max_yaw_error)
            .with_pitch_guard(cfg.pitch_guard);
        let c = circle();
        let f0 = blend.act(&state(0.0), 0.0, &c);
        nmpc.act(&state(0.0), 0.0, &c);
        own.act(&state(0.0), 0.0, &c);
        nmpc.observe(&f0);
        let f1 = blend.act(&state(0.01), 0.01, &c);
        let n1 = nmpc.act(&state(0.01), 0.01, &c);
        let s1 = sdre.act(&state(0.01), 0.01, &c);
        let expected = saturate(&(n1 * blend.alpha() + s1 * (1.0 - blend.alpha())), &p);
        assert_eq!(f1, expected);
        // An NMPC that remembers its own output instead acts differently.
        let o1 = own.act(&state(0.01), 0.01, &c);
        assert_ne!(n1, o1);
    }
}

//! Linear MPC on the hover model (thesis ch. 3).
//!
//! Model: the ZOH discretization (Ts = `params.dt`) of the hover linearization, in the
//! heading frame of [`crate::control::ControlFrame`] (where the state's yaw is 0, the heading the
//! model is linearized at; the model is translation invariant, so the absolute state in
//! that frame is used directly) and with inputs u = F − F_h. Horizons N = 40, M = 25 by default; cost and
//! constraints as in [`crate::control::qp`]. The Hessian is constant, so each step only updates the
//! linear term of the reused clarabel solver.
//!
//! With lagging motors ([`LinearMpc::lagged`]) the model is the hover linearization
//! augmented with the rotor thrusts (`control::actuator`): 16 states, the same inputs (the
//! thrust commands), discretized exactly.

use super::mpc_core::MpcCore;
use crate::control::actuator::Discretization;
use crate::control::controller::{Controller, Diagnostics};
use crate::control::defaults::ControllerConfig;
use crate::error::Result;
use crate::model::sdc::hover_linearization;
use crate::model::{QuadParams, State, Thrust};
use crate::scenario::Scenario;

/// Linear MPC with the hover model, predicting `NX` states (12, or 16 with lagging motors).
pub struct LinearMpc<const NX: usize = 12> {
    core: MpcCore<NX>,
}

impl LinearMpc<12> {
    /// Linear MPC with a resolved configuration.
    pub fn new(params: &QuadParams, cfg: &ControllerConfig) -> Result<Self> {
        Self::with_model(params, cfg, Discretization::instantaneous())
    }
}

impl LinearMpc<16> {
    /// Linear MPC predicting with rotor thrusts that lag their commands by `tau` (s, > 0).
    pub fn lagged(params: &QuadParams, cfg: &ControllerConfig, tau: f64) -> Result<Self> {
        Self::with_model(params, cfg, Discretization::lagged(tau))
    }
}

impl<const NX: usize> LinearMpc<NX> {
    fn with_model(
        params: &QuadParams,
        cfg: &ControllerConfig,
        model: Discretization<NX>,
    ) -> Result<Self> {
        let mut core = MpcCore::new(params, cfg, model)?;
        let (a, b) = hover_linearization(params);
        let (ad, bd) = core.model.apply(params, &a, &b)?;
        core.qp.set_model(&ad, &bd);
        Ok(Self { core })
    }
}

impl<const NX: usize> Controller for LinearMpc<NX> {
    fn name(&self) -> &'static str {
        "mpc"
    }

    fn reset(&mut self) {
        self.core.reset();
    }

    fn act(&mut self, state: &State, t: f64, reference: &dyn Scenario) -> Thrust {
        // The hover model is fixed; the domain check is the shared step's.
        self.core.act(state, t, reference, |_, _, _, _, _| true)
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::defaults::ControllerOptions;
    use crate::control::experts::fallback::saturate;
    use crate::control::experts::mpc_core::fill_refs;
    use crate::control::frame::ControlFrame;
    use crate::control::test_support::Circle;
    use crate::model::idx;
    use nalgebra::Vector4;

    /// `observe` sets the previous input of the ΔU penalty: after it, the MPC's action is
    /// the first input of its QP solved directly with u_prev = applied − F_h; and a fresh
    /// MPC's first action is that of the QP with u_prev = 0.
    #[test]
    fn the_observed_input_is_the_previous_input() {
        let p = QuadParams::default();
        let cfg = ControllerOptions::default()
            .resolve("mpc", "smooth")
            .unwrap();
        let c = Circle::standard();
        let mut x = State::zeros();
        x[idx::Z] = -1.0;
        x[idx::PHI] = 0.05;
        let mut mpc = LinearMpc::new(&p, &cfg).unwrap();
        let mut reference = LinearMpc::new(&p, &cfg).unwrap();
        let fh = Thrust::repeat(p.hover_thrust());
        let solve = |m: &mut LinearMpc, x: &State, t: f64, u_prev: Vector4<f64>| {
            let frame = ControlFrame::new(x, 0.0, cfg.max_yaw_error);
            fill_refs(&p, &c, t, &frame, &mut m.core.refs, cfg.horizon);
            let sol = m
                .core
                .qp
                .solve(&frame.state(x), &u_prev, &m.core.refs)
                .unwrap();
            saturate(&(fh + sol.inputs[0]), &p)
        };
        let f0 = mpc.act(&x, 0.0, &c);
        assert_eq!(f0, solve(&mut reference, &x, 0.0, Vector4::zeros()));
        let applied = Thrust::new(0.3, 2.2, 1.0, 0.0);
        mpc.observe(&applied);
        x[idx::THETA] = -0.03;
        let f1 = mpc.act(&x, 0.01, &c);
        assert_eq!(f1, solve(&mut reference, &x, 0.01, applied - fh));
        assert_ne!(f1, solve(&mut reference, &x, 0.01, f0 - fh));
    }
}

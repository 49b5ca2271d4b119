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
    pitch_guard: f64,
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

/// The shared MPC step: solve, then apply u_0 or fall back (outside the controller's
/// domain, see [`super::in_domain`], or when the solve fails). Returns the thrust. `state`,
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
    pitch_guard: f64,
    diag: &mut Diagnostics,
    start: Instant,
) -> Thrust {
    let fh = params.hover_thrust();
    let mut status = SolveStatus::NonFinite;
    let mut iterations = 0;
    let mut thrust = None;
    if super::in_domain(state, pitch_guard) {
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
            pitch_guard: cfg.pitch_guard,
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
        self.qp.reset_solver();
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::test_support::Circle;
    use crate::control::ControllerOptions;
    use crate::model::idx;

    /// `observe` sets the previous input of the ΔU penalty: after it, the MPC's action is
    /// the first input of its QP solved directly with u_prev = applied − F_h; and a fresh
    /// MPC's first action is that of the QP with u_prev = 0.
    #[test]
    fn the_observed_input_is_the_previous_input() {
        let p = QuadParams::default();
        let cfg = ControllerOptions::default()
            .resolve("mpc", "smooth")
            .unwrap();
        let c = Circle {
            radius: 1.0,
            period: 5.0,
            duration: 3.0,
        };
        let mut x = State::zeros();
        x[idx::Z] = -1.0;
        x[idx::PHI] = 0.05;
        let mut mpc = LinearMpc::new(&p, &cfg).unwrap();
        let mut reference = LinearMpc::new(&p, &cfg).unwrap();
        let fh = Thrust::repeat(p.hover_thrust());
        let solve = |m: &mut LinearMpc, x: &State, t: f64, u_prev: Vector4<f64>| {
            let frame = ControlFrame::new(x, 0.0, cfg.max_yaw_error);
            fill_refs(&p, &c, t, &frame, &mut m.refs, cfg.horizon);
            let sol = m.qp.solve(&frame.state(x), &u_prev, &m.refs).unwrap();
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

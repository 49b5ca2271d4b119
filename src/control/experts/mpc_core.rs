//! The part the linear MPC and the SDC-NMPC share: the condensed QP with its reused
//! clarabel solver, the LQR fallback, the previous input of the ΔU penalty, the reference
//! over the horizon, the bounds and the diagnostics, and the step that solves and applies
//! u_0 or falls back. The two controllers differ only in their prediction model: fixed at
//! hover for [`super::mpc::LinearMpc`], rebuilt at every state for [`super::nmpc::SdcNmpc`].

use std::time::Instant;

use nalgebra::Vector4;

use super::fallback::{saturate, LqrFallback};
use crate::control::actuator::{Discretization, RotorDeviation};
use crate::control::controller::{Diagnostics, SolveStatus};
use crate::control::defaults::ControllerConfig;
use crate::control::frame::{unwrap_angles, ControlFrame};
use crate::control::qp::{CondensedMpcQp, MpcQpSpec};
use crate::error::Result;
use crate::model::{QuadParams, State, Thrust};
use crate::scenario::Scenario;

/// The shared state and step of the MPC controllers (see the module docs), for a
/// prediction model of `NX` states.
pub(crate) struct MpcCore<const NX: usize = 12> {
    pub(crate) params: QuadParams,
    pub(crate) qp: CondensedMpcQp<NX>,
    pub(crate) model: Discretization<NX>,
    fallback: LqrFallback,
    /// Previous input u = F − F_h (N), the one really applied.
    u_prev: Vector4<f64>,
    /// The rotor thrusts now: the last 4 states of the 16-state model (unused by the
    /// 12-state one).
    rotor: RotorDeviation,
    /// Reference states over the horizon, in the control frame.
    pub(crate) refs: Vec<State>,
    max_yaw_error: f64,
    pub(crate) pitch_guard: f64,
    diag: Diagnostics,
}

impl<const NX: usize> MpcCore<NX> {
    /// The core of a resolved configuration predicting with `model`; the QP has no
    /// prediction model yet.
    pub(crate) fn new(
        params: &QuadParams,
        cfg: &ControllerConfig,
        model: Discretization<NX>,
    ) -> Result<Self> {
        params.validate()?;
        Ok(Self {
            params: params.clone(),
            qp: build_qp(params, cfg)?,
            model,
            fallback: fallback_for(params, cfg, &model)?,
            u_prev: Vector4::zeros(),
            rotor: RotorDeviation::new(params),
            refs: Vec::with_capacity(cfg.horizon),
            max_yaw_error: cfg.max_yaw_error,
            pitch_guard: cfg.pitch_guard,
            diag: Diagnostics::default(),
        })
    }

    /// Back to a fresh episode: zero previous input, a new solver, empty diagnostics.
    pub(crate) fn reset(&mut self) {
        self.u_prev = Vector4::zeros();
        self.rotor.reset();
        self.qp.reset_solver();
        self.diag.clear();
    }

    /// Remembers the thrust that was really applied (N); a non-finite one is ignored.
    pub(crate) fn observe(&mut self, applied: &Thrust) {
        if applied.iter().all(|v| v.is_finite()) {
            self.u_prev = applied - Thrust::repeat(self.params.hover_thrust());
        }
    }

    /// Sets the rotor thrusts now (N); a non-finite one is ignored.
    pub(crate) fn set_rotor_thrust(&mut self, rotor: &Thrust) {
        self.rotor.set(rotor);
    }

    pub(crate) fn diagnostics(&self) -> &Diagnostics {
        &self.diag
    }

    /// One control step at the world-frame `state` and time `t` (s). `update_model` may
    /// replace the QP's prediction model at the control-frame state first; when it returns
    /// false the step takes the fallback law (counted as a non-finite solve).
    pub(crate) fn act(
        &mut self,
        state: &State,
        t: f64,
        reference: &dyn Scenario,
        update_model: impl FnOnce(
            &QuadParams,
            &Discretization<NX>,
            &mut CondensedMpcQp<NX>,
            &State,
            f64,
        ) -> bool,
    ) -> Thrust {
        let start = Instant::now();
        let frame = ControlFrame::new(state, 0.0, self.max_yaw_error);
        let x_ref = frame.reference(&self.params, reference, t);
        let state = &frame.state(state);
        if !update_model(
            &self.params,
            &self.model,
            &mut self.qp,
            state,
            self.pitch_guard,
        ) {
            let f = self
                .fallback
                .act_with_rotors(state, &x_ref, self.rotor.deviation());
            self.u_prev = f - Thrust::repeat(self.params.hover_thrust());
            self.diag.record(
                start.elapsed().as_secs_f64(),
                0,
                SolveStatus::NonFinite,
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
            &self.rotor,
            &self.refs,
            state,
            &x_ref,
            self.pitch_guard,
            &mut self.diag,
            start,
        )
    }
}

/// The fallback law of an MPC predicting with `model`: the 12-state hover LQR with the
/// MPC's weights for instantaneous thrust; with lagging motors the lag-aware hover LQR
/// ([`LqrFallback::lagged`]) with the SDRE's weights and the lagged SDRE's input-weight
/// factor ([`crate::control::defaults::LAGGED_SDRE_INPUT_WEIGHT_FACTOR`]), so that it is
/// the lagged SDRE's law frozen at hover.
fn fallback_for<const NX: usize>(
    params: &QuadParams,
    cfg: &ControllerConfig,
    model: &Discretization<NX>,
) -> Result<LqrFallback> {
    if model.tau > 0.0 {
        let factor = crate::control::defaults::LAGGED_SDRE_INPUT_WEIGHT_FACTOR;
        let r = cfg.sdre_weights.r.map(|r| r * factor);
        LqrFallback::lagged(params, &cfg.sdre_weights.q, &r, model.tau)
    } else {
        LqrFallback::new(params, &cfg.weights.q, &cfg.weights.r)
    }
}

/// Builds the condensed QP of a configuration (weights, horizons, thrust bounds about
/// hover, angle limits, and the QP solver options `clarabel_every_step` and `qp_solver`);
/// its model is set afterwards with [`CondensedMpcQp::set_model`].
pub fn build_qp<const NX: usize>(
    params: &QuadParams,
    cfg: &ControllerConfig,
) -> Result<CondensedMpcQp<NX>> {
    let fh = params.hover_thrust();
    let mut qp = CondensedMpcQp::<NX>::new(MpcQpSpec {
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
    qp.set_active_set(cfg.qp_solver == crate::control::defaults::QpSolver::ActiveSet);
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
/// domain, see [`super::fallback::in_domain`], or when the solve fails). Returns the thrust. `state`,
/// `refs` and `x_ref_now` are in the controller's [`ControlFrame`].
#[allow(clippy::too_many_arguments)]
fn mpc_step<const NX: usize>(
    params: &QuadParams,
    qp: &mut CondensedMpcQp<NX>,
    fallback: &LqrFallback,
    u_prev: &mut Vector4<f64>,
    rotor: &RotorDeviation,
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
    if super::fallback::in_domain(state, pitch_guard) {
        // The QP works on the absolute state; moving its angles by whole turns to within π
        // of the reference makes every predicted error the wrapped one (the hover and SDC
        // models do not depend on the angles' whole turns).
        let x0 = rotor.lift::<NX>(&unwrap_angles(state, x_ref_now));
        match qp.solve(&x0, u_prev, refs) {
            Ok(sol) => {
                status = SolveStatus::from_clarabel(sol.status);
                iterations = sol.iterations + sol.active_set_iterations;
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
    let f = thrust.unwrap_or_else(|| fallback.act_with_rotors(state, x_ref_now, rotor.deviation()));
    *u_prev = f - Thrust::repeat(fh);
    diag.record(start.elapsed().as_secs_f64(), iterations, status, fell_back);
    f
}

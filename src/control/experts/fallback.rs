//! The law every controller falls back to: the saturated hover LQR, with the domain
//! check that sends a state to it and the thrust saturation.

use nalgebra::SMatrix;

use crate::control::frame::state_error;
use crate::control::linalg::discretize::zoh_quadrotor;
use crate::control::linalg::riccati_fixed::lqr_quadrotor;
use crate::error::Result;
use crate::model::sdc::hover_linearization;
use crate::model::{idx, QuadParams, State, Thrust};

/// Default |θ| (rad, about 74.5°) from which every controller hands over to its fallback
/// law, the saturated hover LQR (option `pitch_guard`).
///
/// Chosen by measurement (`pitch_guard_study` in `tests/control_closed_loop.rs`): the SDC
/// matrices and their Riccati solution stay well defined up to |θ| = 1.55 (relative DARE
/// residual below 1e-14, gains within 1.5× of hover's), but the frozen, discretized SDC
/// model the NMPC predicts with does not: its median error over 0.1 s against the
/// nonlinear model is 1.45×, 1.75×, 2.7×, 4.3×, 8.6× and 44× the error at hover at |θ| =
/// 1.2, 1.3, 1.4, 1.45, 1.5 and 1.55 (worst case 6.9×, 12.6×, 52×, …), and the Euler
/// kinematics it relies on scale with 1/cos θ (3.7 at 1.3, 14 at 1.5). 1.3 rad is the last
/// of these before the error grows steeply. From rest at θ0 = 0.8 … 1.55 the linear MPC
/// and the NMPC recover with every guard tried (1.0 … π/2); the blend recovers up to 1.5
/// with this guard but not from 1.55, where it did with the former guard at π/2 − 1e-6
/// (its SDRE part does not recover from tilts of 0.8 rad or more with any guard).
pub const DEFAULT_PITCH_GUARD: f64 = 1.3;

/// Whether a (controller-frame) state is one a controller acts on: finite, and |θ| below
/// `pitch_guard` (rad). Every other state — NaN or inf anywhere, |θ| at or beyond the guard
/// (including |θ| ≥ π/2, where ZYX Euler angles are singular) — gets the fallback law,
/// the saturated hover LQR of [`LqrFallback`] (the hover thrust for a non-finite state),
/// and is counted in [`Diagnostics::fallback_count`].
pub fn in_domain(x: &State, pitch_guard: f64) -> bool {
    x.iter().all(|v| v.is_finite()) && x[idx::THETA].abs() < pitch_guard
}

/// Clamps thrusts into [0, f_max]; a non-finite entry becomes the hover thrust.
pub fn saturate(f: &Thrust, params: &QuadParams) -> Thrust {
    f.map(|v| {
        if v.is_finite() {
            v.clamp(0.0, params.f_max)
        } else {
            params.hover_thrust().clamp(0.0, params.f_max)
        }
    })
}

/// The factor on the input weights R of the laws F = F_h − K (x − x_ref) (the SDRE and
/// the hover-LQR fallback) for the airframe `params`: (F_h,thesis / F_h)²,
/// with F_h = m g / 4 the hover thrust (exactly 1 on the thesis airframe).
///
/// R weighs the thrust deviation F − F_h in N², so the same R would let a light airframe
/// spend its whole thrust range for a fraction of the cost the thesis airframe pays (a
/// Crazyflie's F_h is 1/18 of the thesis quadrotor's): on the cf2x the unscaled weights
/// gave a bang-bang law that overturned on every scenario. Scaled, R weighs the thrust
/// deviation as a fraction of hover, as on the thesis airframe.
pub fn input_weight_scale(params: &QuadParams) -> f64 {
    let ratio = QuadParams::default().hover_thrust() / params.hover_thrust();
    ratio * ratio
}

/// Saturates thrusts into [0, f_max] keeping the roll and pitch moments first: thrusts
/// already within the bounds come back unchanged (bit for bit); others are re-allocated
/// from their collective and moments by [`crate::flight::allocate`] (roll/pitch moments,
/// then collective, then yaw). A plain clamp of an unconstrained law that asks for more
/// than the rotors give (all four at f_max for a climb, say) would give up the roll and
/// pitch moments with the excess and let the attitude diverge. Non-finite entries give
/// hover thrust as in [`saturate`].
pub fn saturate_with_priority(f: &Thrust, params: &QuadParams) -> Thrust {
    if f.iter()
        .all(|v| v.is_finite() && *v >= 0.0 && *v <= params.f_max)
    {
        return *f;
    }
    if f.iter().any(|v| !v.is_finite()) {
        return saturate(f, params);
    }
    let w = params.allocation() * f;
    crate::flight::allocate(params, w[0], &nalgebra::Vector3::new(w[1], w[2], w[3]))
}

/// The saturated hover-LQR law F = F_h − K_h (x − x_ref), the fallback of every controller,
/// saturated with roll/pitch priority ([`saturate_with_priority`]).
#[derive(Clone, Debug)]
pub struct LqrFallback {
    k: SMatrix<f64, 4, 12>,
    params: QuadParams,
}

impl LqrFallback {
    /// LQR on the ZOH hover model with diagonal weights `q` (12) and `r` (4), the latter
    /// scaled to the airframe by [`input_weight_scale`].
    pub fn new(params: &QuadParams, q: &[f64; 12], r: &[f64; 4]) -> Result<Self> {
        let scale = input_weight_scale(params);
        let r = r.map(|w| w * scale);
        let (a, b) = hover_linearization(params);
        let (ad, bd) = zoh_quadrotor(&a, &b, params.dt)?;
        let (k, _) = lqr_quadrotor(
            &ad,
            &bd,
            &SMatrix::from_diagonal(&(*q).into()),
            &SMatrix::from_diagonal(&r.into()),
        )?;
        Ok(Self {
            k,
            params: params.clone(),
        })
    }

    /// Thrusts (N) for `x` tracking `x_ref`; the hover thrust if `x` is not finite.
    pub fn act(&self, x: &State, x_ref: &State) -> Thrust {
        let e = state_error(x, x_ref);
        if e.iter().any(|v| !v.is_finite()) {
            return saturate(&Thrust::repeat(self.params.hover_thrust()), &self.params);
        }
        saturate_with_priority(
            &(Thrust::repeat(self.params.hover_thrust()) - self.k * e),
            &self.params,
        )
    }
}

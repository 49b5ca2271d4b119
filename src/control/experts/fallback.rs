//! The law every controller falls back to: the saturated hover LQR, with the domain
//! check that sends a state to it and the thrust saturation.

#[cfg(test)]
use nalgebra::SVector;
use nalgebra::{Matrix4, SMatrix, Vector4};

use crate::control::actuator::zoh_lagged;
use crate::control::frame::state_error;
use crate::control::linalg::discretize::zoh_quadrotor;
use crate::control::linalg::riccati_fixed::{lqr_fixed, lqr_quadrotor};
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

/// Largest position error the SDRE and the lag-aware fallback act on, m (see
/// [`bounded_position_error`]).
pub const MAX_POSITION_ERROR: f64 = 0.3;

/// The state error `e` with its position part scaled down to a norm of at most
/// [`MAX_POSITION_ERROR`] (unchanged, bit for bit, within it). The SDRE's gain is the LQR
/// gain of the model frozen at the current state: a set point a metre away asks it for
/// tilts and rates far outside the range where that model holds, and with its rotors
/// saturated it overturns (`Hover-v0` starts up to ~1 m from the set point). Bounded, the
/// quadrotor heads for the set point at the speed the gain gives a 0.3 m error and the law
/// stays the LQR's near it. Every thesis scenario keeps its error far inside the bound.
pub fn bounded_position_error(e: &State) -> State {
    let n = (e[0] * e[0] + e[1] * e[1] + e[2] * e[2]).sqrt();
    if n.is_nan() || n <= MAX_POSITION_ERROR {
        return *e;
    }
    let mut out = *e;
    let s = MAX_POSITION_ERROR / n;
    for i in 0..3 {
        out[i] *= s;
    }
    out
}

/// The saturated hover-LQR law F = F_h − K_h (x − x_ref), the fallback of every controller,
/// saturated with roll/pitch priority ([`saturate_with_priority`]).
///
/// The MPCs planning with lagging motors fall back to its lag-aware form
/// ([`LqrFallback::lagged`]): F = F_h − K_x e − K_F (F_rotor − F_h), the LQR of the
/// 16-state hover model with the rotor thrusts as states, acting on the bounded position
/// error ([`bounded_position_error`]) as the lagged SDRE does. The 12-state law ignores the
/// lag, and on the Crazyflie's lagging rotors (τ_m = 0.15 s) its closed loop about hover is
/// unstable (tested below).
#[derive(Clone, Debug)]
pub struct LqrFallback {
    k: SMatrix<f64, 4, 12>,
    /// Gain on the rotor thrust deviations F − F_h (lag-aware law only).
    k_rotor: Option<Matrix4<f64>>,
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
            k_rotor: None,
            params: params.clone(),
        })
    }

    /// The lag-aware law for rotor thrusts lagging their commands by `tau` (s, > 0): LQR
    /// on the lag-augmented ZOH hover model ([`zoh_lagged`]) with diagonal weights `q` on
    /// the 12 states (none on the rotor thrusts) and `r` (4), the latter scaled to the
    /// airframe by [`input_weight_scale`]; it acts on the bounded position error.
    pub fn lagged(params: &QuadParams, q: &[f64; 12], r: &[f64; 4], tau: f64) -> Result<Self> {
        let scale = input_weight_scale(params);
        let (a, b) = hover_linearization(params);
        let (ad, bd) = zoh_lagged(&a, &b, tau, params.dt)?;
        let q16 = SMatrix::<f64, 16, 16>::from_fn(|i, j| if i == j && i < 12 { q[i] } else { 0.0 });
        let r4 = Matrix4::from_fn(|i, j| if i == j { r[i] * scale } else { 0.0 });
        let (k, _) = lqr_fixed(&ad, &bd, &q16, &r4)?;
        Ok(Self {
            k: k.fixed_columns::<12>(0).into_owned(),
            k_rotor: Some(k.fixed_columns::<4>(12).into_owned()),
            params: params.clone(),
        })
    }

    /// Thrusts (N) for `x` tracking `x_ref` with the rotor thrust deviations `rotor`
    /// (F − F_h, N) now: [`LqrFallback::act`] for the 12-state law (which ignores
    /// `rotor`), the lag-aware law otherwise; the hover thrust if `x` is not finite.
    pub fn act_with_rotors(&self, x: &State, x_ref: &State, rotor: &Vector4<f64>) -> Thrust {
        let Some(k_rotor) = self.k_rotor else {
            return self.act(x, x_ref);
        };
        let e = bounded_position_error(&state_error(x, x_ref));
        if e.iter().chain(rotor.iter()).any(|v| !v.is_finite()) {
            return saturate(&Thrust::repeat(self.params.hover_thrust()), &self.params);
        }
        saturate_with_priority(
            &(Thrust::repeat(self.params.hover_thrust()) - self.k * e - k_rotor * rotor),
            &self.params,
        )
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::experts::Sdre;
    use crate::model::sdc::hover_linearization;

    fn cf2x() -> QuadParams {
        crate::airframe::airframe("cf2x").unwrap().params
    }

    const Q: [f64; 12] = crate::control::defaults::HOVER_Q;
    const R: [f64; 4] = [1.0; 4];
    const TAU: f64 = 0.15;

    /// The lag-aware fallback is the lagged SDRE frozen at hover: the SDRE builds its gain
    /// from the SDC matrices at the hover state (`sdc_matrices`), the fallback from the
    /// hover linearization, so the two meet only if both are right.
    #[test]
    fn the_lagged_fallback_is_the_lagged_sdre_at_hover() {
        let p = cf2x();
        let fallback = LqrFallback::lagged(&p, &Q, &R, TAU).unwrap();
        let mut hover = State::zeros();
        hover[idx::Z] = -1.0;
        let k = Sdre::lagged_with_weights(&p, &Q, &R, TAU)
            .unwrap()
            .gain(&hover)
            .unwrap();
        let mut x = hover;
        x[idx::X] = 0.02;
        x[idx::PHI] = 0.01;
        x[idx::Q] = -0.05;
        let rotor = Vector4::new(1e-3, -2e-3, 0.5e-3, 0.0);
        let e = state_error(&x, &hover);
        let lifted = SVector::<f64, 16>::from_fn(|i, _| if i < 12 { e[i] } else { rotor[i - 12] });
        let expected = Thrust::repeat(p.hover_thrust()) - k * lifted;
        let got = fallback.act_with_rotors(&x, &hover, &rotor);
        for i in 0..4 {
            assert!(
                (got[i] - expected[i]).abs() <= 1e-9 * p.hover_thrust(),
                "rotor {i}: {} vs {}",
                got[i],
                expected[i]
            );
        }
    }

    /// With the rotor lag in the loop, the lag-aware gain is stabilizing (a perturbation of
    /// the discretized 16-state hover model decays in 10 s to 1.7e-5 of its size, held to
    /// 1.25× that), while the 12-state law on the same lagging rotors diverges (measured:
    /// grown 3.9e14×, held to more than 1e12×).
    #[test]
    fn the_lagged_fallback_stabilizes_the_lagging_rotors_and_the_plain_law_does_not() {
        let p = cf2x();
        let (a, b) = hover_linearization(&p);
        let (ad, bd) = zoh_lagged(&a, &b, TAU, p.dt).unwrap();
        let lagged = LqrFallback::lagged(&p, &Q, &R, TAU).unwrap();
        let plain = LqrFallback::new(&p, &Q, &R).unwrap();
        let closed = |k12: &SMatrix<f64, 4, 12>, kr: &Matrix4<f64>| {
            let k =
                SMatrix::<f64, 4, 16>::from_fn(
                    |i, j| if j < 12 { k12[(i, j)] } else { kr[(i, j - 12)] },
                );
            ad - bd * k
        };
        let decay = |m: &SMatrix<f64, 16, 16>| {
            let mut x = SVector::<f64, 16>::from_element(0.01);
            for _ in 0..1000 {
                x = m * x;
            }
            x.norm() / SVector::<f64, 16>::from_element(0.01).norm()
        };
        let with_lag = decay(&closed(&lagged.k, &lagged.k_rotor.unwrap()));
        let without = decay(&closed(&plain.k, &Matrix4::zeros()));
        assert!(
            with_lag < 1.25 * 1.7e-5,
            "lag-aware law after 10 s: {with_lag} (plain: {without})"
        );
        assert!(without > 1e12, "the plain law on lagging rotors: {without}");
    }
}

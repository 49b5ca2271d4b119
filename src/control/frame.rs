//! The heading frame the controllers plan in ([`ControlFrame`]), its reference state, and
//! the Euler-angle error helpers that keep a ±π crossing from looking like a 2π error.

use nalgebra::Vector3;

use crate::model::{idx, QuadParams, State};
use crate::scenario::Scenario;

/// Default bound on the yaw error a controller acts on, rad (see [`ControlFrame`]).
///
/// Chosen by measurement (helix from ψ0 = 3.0, 3.1 spinning at 1 rad/s and −3.1 rad, with
/// and without sensor noise, `tests/expert_yaw.rs`): at 1.0 rad the SDRE still crashes
/// from five of the six starts; at 0.5, 0.3 and 0.2 rad every expert flies to the end, the
/// average RMS falling as the bound falls (SDRE 0.085–0.113, 0.066–0.102, 0.051–0.094 m;
/// NMPC 0.023–0.025, 0.020–0.021, 0.018 m). 0.3 rad is the smallest of these above every
/// yaw excursion of the default flights (at most 0.23 rad, the SDRE at the corners of
/// `lines`), so it changes none of the default tracking figures.
pub const DEFAULT_MAX_YAW_ERROR: f64 = 0.3;

/// The frame a controller plans in at one step: the world frame (NED) turned about its z
/// axis by the heading ψ_h, the yaw of the state (rad, wrapped to (−π, π]), with the
/// reference flown at a yaw within a bounded error of the state's.
///
/// Why: the linear MPC's hover model is linearized at ψ = 0, and the tilt and velocity
/// references of thesis ch. 3–6 are written for a quadrotor at ψ ≈ ψ_ref. Far from there a
/// pitch forward no longer moves the quadrotor north, and the linear MPC and SDRE flew into
/// the ground from a start near ψ = π. In the heading frame the state's own yaw is 0, so
/// every model the controllers use (the hover model, the SDC matrices A(x), which depend
/// on ψ only through the rotation of the position rows, and the hover-LQR fallback) is
/// evaluated at the state's heading. The models are invariant under this rotation (the
/// dynamics do not depend on the position, and ψ only turns the horizontal plane).
///
/// **Bounded yaw error.** The controllers act on a yaw error of at most e_max =
/// `max_yaw_error` (rad; default [`DEFAULT_MAX_YAW_ERROR`]): the yaw they are asked to
/// reach is ψ_r = ψ_h − clamp(wrap(ψ_h − ψ_ref), −e_max, e_max), in the frame
/// ψ'_r = ψ_r − ψ_h. A yaw error of up to π through a model linearized about the current
/// heading would demand more yaw moment than the rotors give (k = 0.01 m of yaw moment per
/// N) and take the thrust needed to stay aloft; bounded, the heading turns back at a
/// bounded rate while the position is tracked. ψ_ref is 0 in every scenario (DESIGN §3).
///
/// **Reference.** The reference is the scenario flown by a quadrotor at the yaw ψ_r: its
/// position turned into the frame, p' = R_z(ψ_h)ᵀ p (m); its body velocity R_z(ψ_r)ᵀ v (m/s)
/// and its tilt from the acceleration in its own heading, R_z(ψ_r)ᵀ a (see
/// [`ControlFrame::reference`]). Whenever the yaw error is within the bound, ψ_r = ψ_ref =
/// 0 exactly, so the velocity, tilt and rate references are those of [`reference_state`]
/// bit for bit and only the position turns with the frame; at ψ_h = 0 the frame is the
/// identity. (Turning the velocity and tilt references by ψ_h instead halved the SDRE's
/// helix and spiral figures but made its `lines` corners harsher: 3–5 % worse in `motor`
/// mode and a crash in `ctbr` mode; it is not used.)
///
/// What changes in the frame: position p' = R_z(ψ_h)ᵀ p (m); yaw ψ' = wrap(ψ − ψ_h), so
/// the state's yaw is 0 (rad). Roll, pitch, body velocity and body rates are unchanged
/// (ZYX: yaw is the outermost rotation).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControlFrame {
    heading: f64,
    cos: f64,
    sin: f64,
    yaw_ref: f64,
    ref_cos: f64,
    ref_sin: f64,
}

/// (sin a, cos a), exactly (0, 1) at a = 0.
fn sin_cos(a: f64) -> (f64, f64) {
    if a == 0.0 {
        (0.0, 1.0)
    } else {
        a.sin_cos()
    }
}

/// R_z(a)ᵀ v for a = atan2(sin, cos) given as (cos, sin); v itself at a = 0.
fn turn(cos: f64, sin: f64, v: &Vector3<f64>) -> Vector3<f64> {
    if sin == 0.0 && cos == 1.0 {
        return *v;
    }
    Vector3::new(cos * v.x + sin * v.y, -sin * v.x + cos * v.y, v.z)
}

impl ControlFrame {
    /// The frame at the (world-frame) `state` for the world yaw reference `psi_ref` (rad)
    /// and the yaw-error bound `max_yaw_error` (rad, > 0). A non-finite yaw gives the
    /// world frame (heading 0), so a non-finite state stays non-finite in the frame.
    pub fn new(state: &State, psi_ref: f64, max_yaw_error: f64) -> Self {
        let psi = state[idx::PSI];
        let heading = if psi.is_finite() {
            wrap_angle(psi)
        } else {
            0.0
        };
        let (sin, cos) = sin_cos(heading);
        let e = angle_error(heading, psi_ref);
        let e_max = max_yaw_error.abs();
        let yaw_ref = if e.is_finite() {
            -e.clamp(-e_max, e_max)
        } else {
            0.0
        };
        // ψ_r = ψ_h + ψ'_r: exactly ψ_ref = 0 when the error is within the bound.
        let (ref_sin, ref_cos) = sin_cos(wrap_angle(heading + yaw_ref));
        Self {
            heading,
            cos,
            sin,
            yaw_ref,
            ref_cos,
            ref_sin,
        }
    }

    /// The world frame with a zero yaw reference (the frame of [`reference_state`]).
    pub fn world() -> Self {
        Self {
            heading: 0.0,
            cos: 1.0,
            sin: 0.0,
            yaw_ref: 0.0,
            ref_cos: 1.0,
            ref_sin: 0.0,
        }
    }

    /// The heading ψ_h of the frame, rad.
    pub fn heading(&self) -> f64 {
        self.heading
    }

    /// The yaw reference in the frame, ψ'_r, rad (at most the yaw-error bound from 0).
    pub fn yaw_reference(&self) -> f64 {
        self.yaw_ref
    }

    /// A world vector in the frame: R_z(ψ_h)ᵀ v.
    pub fn vector(&self, v: &Vector3<f64>) -> Vector3<f64> {
        turn(self.cos, self.sin, v)
    }

    /// A world vector in the heading of the reference: R_z(ψ_r)ᵀ v.
    fn reference_vector(&self, v: &Vector3<f64>) -> Vector3<f64> {
        turn(self.ref_cos, self.ref_sin, v)
    }

    /// The (world-frame) state `x` in the frame: its position turned, its yaw less ψ_h.
    pub fn state(&self, x: &State) -> State {
        if self.heading == 0.0 {
            return *x;
        }
        let mut out = *x;
        let p = self.vector(&Vector3::new(x[idx::X], x[idx::Y], x[idx::Z]));
        out.fixed_rows_mut::<3>(idx::X).copy_from(&p);
        out[idx::PSI] = angle_error(x[idx::PSI], self.heading);
        out
    }

    /// The 12-state reference at time `t` (s) in the frame:
    ///
    /// - position: the scenario's position, turned into the frame (m);
    /// - attitude: the small-angle hover relation between tilt and the horizontal
    ///   acceleration a_r = R_z(ψ_r)ᵀ a in the reference's heading, θ_ref = −a_r,x / g,
    ///   φ_ref = a_r,y / g (rad); yaw ψ'_r (rad);
    /// - body velocity: R_z(ψ_r)ᵀ v, the reference's velocity in its heading. Rotating it
    ///   on by the tilt would need the attitude; at the small reference tilts that rotation
    ///   is within cos θ_ref of the identity, so it is left out (m/s);
    /// - body rates: the time derivative of (φ_ref, θ_ref) by a central difference of
    ///   ±Ts/2 (the scenarios give no jerk), r_ref = 0 (rad/s).
    pub fn reference(&self, params: &QuadParams, reference: &dyn Scenario, t: f64) -> State {
        let g = params.gravity;
        let rp = reference.reference(t);
        let acc = self.reference_vector(&rp.acceleration);
        let mut x = State::zeros();
        x.fixed_rows_mut::<3>(idx::X)
            .copy_from(&self.vector(&rp.position));
        x.fixed_rows_mut::<3>(idx::U)
            .copy_from(&self.reference_vector(&rp.velocity));
        x[idx::PHI] = acc.y / g;
        x[idx::THETA] = -acc.x / g;
        x[idx::PSI] = self.yaw_ref;
        let h = 0.5 * params.dt;
        let a_plus = self.reference_vector(&reference.reference(t + h).acceleration);
        let a_minus = self.reference_vector(&reference.reference((t - h).max(0.0)).acceleration);
        let span = t + h - (t - h).max(0.0);
        x[idx::P] = (a_plus.y - a_minus.y) / (g * span);
        x[idx::Q] = -(a_plus.x - a_minus.x) / (g * span);
        x
    }
}

/// The 12-state reference at time `t` (s) in the world frame, for a quadrotor heading
/// ψ ≈ 0: [`ControlFrame::reference`] of [`ControlFrame::world`]. The controllers use the
/// reference in their heading frame instead.
pub fn reference_state(params: &QuadParams, reference: &dyn Scenario, t: f64) -> State {
    ControlFrame::world().reference(params, reference, t)
}

/// The Euler-angle components of the state: φ, θ, ψ.
const EULER: [usize; 3] = [idx::PHI, idx::THETA, idx::PSI];

/// `a` wrapped to (−π, π] rad; an angle already in (−π, π] (or a non-finite one) is
/// returned unchanged, bit for bit.
pub fn wrap_angle(a: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    if !a.is_finite() || (a > -PI && a <= PI) {
        return a;
    }
    let w = (a + PI).rem_euclid(TAU) - PI;
    if w <= -PI {
        w + TAU
    } else {
        w
    }
}

/// The angle error `a − b` (rad) wrapped to (−π, π]: the shortest rotation from `b` to `a`.
pub fn angle_error(a: f64, b: f64) -> f64 {
    wrap_angle(a - b)
}

/// `x − x_ref` with the Euler-angle errors (φ, θ, ψ) wrapped by [`angle_error`], so that
/// no controller sees a 2π jump when an angle crosses ±π. Equal to `x − x_ref` whenever
/// every angle error is already in (−π, π].
pub fn state_error(x: &State, x_ref: &State) -> State {
    let mut e = x - x_ref;
    for i in EULER {
        e[i] = angle_error(x[i], x_ref[i]);
    }
    e
}

/// `x` with each Euler angle moved by whole turns to within π of the same angle of
/// `x_ref`, so that `x' − x_ref` = [`state_error`]`(x, x_ref)`; for the controllers that
/// take the absolute state (the MPC QPs). `x` itself whenever no angle error wraps.
pub fn unwrap_angles(x: &State, x_ref: &State) -> State {
    let mut out = *x;
    for i in EULER {
        let raw = x[i] - x_ref[i];
        let turns = raw - angle_error(x[i], x_ref[i]);
        if turns != 0.0 {
            out[i] = x[i] - turns;
        }
    }
    out
}

/// `x` with its Euler angles wrapped to (−π, π] (the observer's estimate).
pub fn wrap_angles(x: &State) -> State {
    let mut out = *x;
    for i in EULER {
        out[i] = wrap_angle(x[i]);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::test_support::Circle;
    use crate::model::{idx, QuadParams, State};
    use crate::scenario::Scenario;

    fn circle() -> Circle {
        Circle::standard()
    }

    /// The state's components that a turn of the frame about the vertical leaves alone:
    /// roll, pitch, body velocity and body rates.
    const BODY_PARTS: [usize; 8] = [
        idx::PHI,
        idx::THETA,
        idx::U,
        idx::V,
        idx::W,
        idx::P,
        idx::Q,
        idx::R,
    ];

    #[test]
    fn angle_errors_wrap_to_half_open_interval() {
        use std::f64::consts::{PI, TAU};
        for a in [0.0, 0.3, -0.3, 3.0, -3.0, PI, -PI + 1e-9] {
            assert_eq!(wrap_angle(a).to_bits(), a.to_bits(), "{a}");
        }
        assert_eq!(wrap_angle(-PI), PI);
        assert!((wrap_angle(PI + 0.1) - (-PI + 0.1)).abs() < 1e-12);
        assert!((wrap_angle(-PI - 0.1) - (PI - 0.1)).abs() < 1e-12);
        assert!((wrap_angle(5.0 * TAU + 0.2) - 0.2).abs() < 1e-9);
        assert!((angle_error(3.1, -3.1) - (6.2 - TAU)).abs() < 1e-12);
        assert!((angle_error(-3.1, 3.1) - (TAU - 6.2)).abs() < 1e-12);
        assert!(wrap_angle(f64::NAN).is_nan());

        let mut x = State::from_fn(|i, _| 0.1 * i as f64);
        let mut r = State::from_fn(|i, _| -0.05 * i as f64);
        assert_eq!(state_error(&x, &r), x - r);
        assert_eq!(unwrap_angles(&x, &r), x);
        x[idx::PSI] = 3.1;
        r[idx::PSI] = -3.1;
        let e = state_error(&x, &r);
        assert!((e[idx::PSI] - (6.2 - TAU)).abs() < 1e-12);
        let xu = unwrap_angles(&x, &r);
        assert!((xu[idx::PSI] - (3.1 - TAU)).abs() < 1e-12);
        assert!(((xu - r)[idx::PSI] - e[idx::PSI]).abs() < 1e-12);
        assert_eq!(xu[idx::X], x[idx::X]);
        assert!((wrap_angles(&xu)[idx::PSI] - 3.1).abs() < 1e-12);
    }

    #[test]
    fn control_frame_turns_positions_and_bounds_the_yaw_error() {
        use std::f64::consts::FRAC_PI_2;
        let p = QuadParams::default();
        let c = circle();
        let mut x = State::from_fn(|i, _| 0.1 * (i as f64 + 1.0));
        // At heading 0 the frame is the identity, bit for bit, and the reference is the
        // world one.
        x[idx::PSI] = 0.0;
        let f0 = ControlFrame::new(&x, 0.0, 0.5);
        assert_eq!(f0, ControlFrame::world());
        assert_eq!(f0.state(&x), x);
        for t in [0.0, 0.37, 1.2] {
            assert_eq!(f0.reference(&p, &c, t), reference_state(&p, &c, t));
        }
        // At heading π/2 (facing east) north becomes −y' and east x'; body-frame parts stay.
        x[idx::PSI] = FRAC_PI_2;
        let f = ControlFrame::new(&x, 0.0, 0.5);
        let xf = f.state(&x);
        assert!((xf[idx::X] - x[idx::Y]).abs() < 1e-15);
        assert!((xf[idx::Y] + x[idx::X]).abs() < 1e-15);
        assert_eq!(xf[idx::Z], x[idx::Z]);
        assert_eq!(xf[idx::PSI], 0.0);
        for i in BODY_PARTS {
            assert_eq!(xf[i], x[i], "component {i}");
        }
        // The yaw error acted on is clamped to the bound: ψ' − ψ'_r = 0.5, and the
        // reference is flown at ψ_r = π/2 − 0.5: its velocity and tilt in that heading.
        assert_eq!(f.yaw_reference(), -0.5);
        let t = 1.2;
        let rw = reference_state(&p, &c, t);
        let rf = f.reference(&p, &c, t);
        assert_eq!(rf[idx::PSI], -0.5);
        let (s_r, c_r) = (FRAC_PI_2 - 0.5).sin_cos();
        let vw = c.reference(t).velocity;
        assert!((rf[idx::U] - (c_r * vw.x + s_r * vw.y)).abs() < 1e-12);
        assert!((rf[idx::V] - (-s_r * vw.x + c_r * vw.y)).abs() < 1e-12);
        assert!((rf[idx::PHI] - (s_r * rw[idx::THETA] + c_r * rw[idx::PHI])).abs() < 1e-12);
        assert!((rf[idx::THETA] - (c_r * rw[idx::THETA] - s_r * rw[idx::PHI])).abs() < 1e-12);
        let pw = c.reference(t).position;
        assert!((rf[idx::X] - pw.y).abs() < 1e-12 && (rf[idx::Y] + pw.x).abs() < 1e-12);
        // Within the bound the reference is flown at ψ_ref = 0: velocity, tilt and rates
        // are the world reference's bit for bit; only the position turns with the frame.
        x[idx::PSI] = 0.2;
        let f2 = ControlFrame::new(&x, 0.0, 0.5);
        let r2 = f2.reference(&p, &c, t);
        for i in BODY_PARTS {
            assert_eq!(r2[i], rw[i], "component {i}");
        }
        assert_eq!(r2[idx::PSI], -0.2);
        assert!((r2[idx::X] - (0.2f64.cos() * pw.x + 0.2f64.sin() * pw.y)).abs() < 1e-12);
        // Within the bound the yaw error is kept; across ±π it is the short way round.
        x[idx::PSI] = 0.2;
        assert_eq!(ControlFrame::new(&x, 0.0, 0.5).yaw_reference(), -0.2);
        x[idx::PSI] = 3.1;
        let near_pi = ControlFrame::new(&x, -3.1, 0.5);
        assert!((near_pi.yaw_reference() + (6.2 - std::f64::consts::TAU)).abs() < 1e-12);
        // A non-finite yaw gives the world frame and a non-finite state stays non-finite.
        x[idx::PSI] = f64::NAN;
        let fnan = ControlFrame::new(&x, 0.0, 0.5);
        assert_eq!(fnan.heading(), 0.0);
        assert!(fnan.state(&x)[idx::PSI].is_nan());
    }
}

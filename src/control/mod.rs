//! Expert controllers of the thesis: linear MPC (ch. 3), SDRE (ch. 4), SDC-based NMPC
//! (ch. 5) and the NMPC + SDRE blend (ch. 6), behind one small [`Controller`] trait.
//!
//! Frames and units: states are the public 12-vector `[x y z φ θ ψ u v w p q r]` (NED world
//! position in m, ZYX Euler angles in rad, FRD body velocity in m/s and rates in rad/s);
//! actions are the four rotor thrusts in N, always finite and within [0, f_max].
//!
//! Every controller tracks the full 12-state reference in its heading frame
//! ([`ControlFrame`]) and, for a state outside its domain ([`in_domain`]: non-finite, or
//! |θ| ≥ [`DEFAULT_PITCH_GUARD`]) or when its solver fails or returns a non-finite result,
//! falls back to the saturated hover-LQR law (counted in [`Diagnostics`]). Every state
//! thus gives a finite action in [0, f_max].

pub mod actuator;
pub mod blended;
pub mod closed_loop;
mod controller;
pub mod defaults;
pub mod dense_cholesky;
pub mod discretize;
pub mod expm;
mod factory;
mod fallback;
mod frame;
pub mod kalman;
pub mod mpc;
mod mpc_core;
pub mod name;
pub mod nmpc;
pub mod observed;
pub mod qp;
pub mod qp_sparse;
pub mod riccati;
pub mod riccati_fixed;
pub mod sdre;
pub(crate) mod small;
#[cfg(test)]
pub(crate) mod test_support;

use nalgebra::{DMatrix, SMatrix};

pub use actuator::{Actuated, Actuators, MotorModel};
pub use blended::Blended;
pub use closed_loop::{simulate, ClosedLoopResult};
pub use controller::{Controller, Diagnostics, SolveStatus, SolveTimes, SOLVE_TIME_CAPACITY};
pub use defaults::{default_weights, ControllerOptions, QpSolver, Weights, CONTROLLER_KEYWORDS};
pub use discretize::{zoh, zoh_quadrotor};
pub use expm::expm;
pub use factory::{make_controller, make_controller_for, CONTROLLER_NAMES};
pub use fallback::{
    in_domain, input_weight_scale, saturate, saturate_with_priority, LqrFallback,
    DEFAULT_PITCH_GUARD,
};
pub use frame::{
    angle_error, reference_state, state_error, unwrap_angles, wrap_angle, wrap_angles,
    ControlFrame, DEFAULT_MAX_YAW_ERROR,
};
pub use kalman::KalmanFilter;
pub use mpc::LinearMpc;
pub use mpc_core::build_qp;
pub use name::ControllerName;
pub use nmpc::SdcNmpc;
pub use observed::Observed;
pub use riccati::{dare, dare_residual, lqr};
pub use sdre::Sdre;

pub(crate) fn to_dmatrix<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> DMatrix<f64> {
    DMatrix::from_fn(R, C, |i, j| m[(i, j)])
}

#[cfg(test)]
pub(crate) fn diag(values: &[f64]) -> DMatrix<f64> {
    DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(values))
}

#[cfg(test)]
mod tests {
    use super::test_support::Circle;
    use super::*;
    use crate::model::{idx, QuadParams, State};
    use crate::scenario::Scenario;

    fn circle() -> Circle {
        Circle::standard()
    }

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
        for i in [
            idx::PHI,
            idx::THETA,
            idx::U,
            idx::V,
            idx::W,
            idx::P,
            idx::Q,
            idx::R,
        ] {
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
        for i in [
            idx::PHI,
            idx::THETA,
            idx::U,
            idx::V,
            idx::W,
            idx::P,
            idx::Q,
            idx::R,
        ] {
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

    #[test]
    fn solve_time_record_is_bounded_and_keeps_the_latest() {
        let mut r = SolveTimes::with_capacity(4);
        assert!(r.is_empty());
        for k in 0..3 {
            r.push(k as f64);
        }
        assert_eq!(r.to_vec(), vec![0.0, 1.0, 2.0]);
        for k in 3..10 {
            r.push(k as f64);
        }
        assert_eq!(r.len(), 4);
        assert_eq!(r.total(), 10);
        assert_eq!(r.to_vec(), vec![6.0, 7.0, 8.0, 9.0]);
        // A controller's record holds at most SOLVE_TIME_CAPACITY times.
        let mut d = Diagnostics::default();
        for k in 0..SOLVE_TIME_CAPACITY + 10 {
            d.record(k as f64, 0, SolveStatus::Solved, false);
        }
        assert_eq!(d.solve_times.len(), SOLVE_TIME_CAPACITY);
        assert_eq!(d.solve_times.to_vec()[0], 10.0);
        assert_eq!(
            *d.solve_times.iter().last().unwrap(),
            (SOLVE_TIME_CAPACITY + 9) as f64
        );
        d.clear();
        assert!(d.solve_times.is_empty());
    }

    #[test]
    fn unknown_controller_lists_valid_names() {
        let p = QuadParams::default();
        match make_controller("pid", "smooth", &p, &ControllerOptions::default()) {
            Err(crate::error::Error::InvalidParameter(msg)) => {
                for n in CONTROLLER_NAMES {
                    assert!(msg.contains(n), "{msg}");
                }
            }
            Err(e) => panic!("wrong error {e}"),
            Ok(_) => panic!("accepted an unknown controller"),
        }
        let bad = ControllerOptions {
            alpha: Some(-0.1),
            ..Default::default()
        };
        assert!(make_controller("blended", "smooth", &p, &bad).is_err());
    }

    #[test]
    fn every_controller_tracks_a_circle() {
        let p = QuadParams::default();
        for name in CONTROLLER_NAMES {
            let mut c = make_controller(name, "smooth", &p, &ControllerOptions::default()).unwrap();
            let r = simulate(c.as_mut(), &circle(), &p);
            assert!(r.completed, "{name} did not finish");
            assert!(
                r.min_thrust >= 0.0 && r.max_thrust <= p.f_max,
                "{name} thrust range"
            );
            assert!(r.avg_rms < 0.2, "{name}: avg RMS {}", r.avg_rms);
            assert_eq!(r.fallback_count, 0, "{name} fell back");
        }
    }

    #[test]
    fn solver_failure_falls_back_to_lqr() {
        let p = QuadParams::default();
        let opts = ControllerOptions {
            max_iter: Some(0),
            clarabel_every_step: Some(true),
            ..Default::default()
        };
        for name in ["mpc", "nmpc", "blended"] {
            let mut c = make_controller(name, "smooth", &p, &opts).unwrap();
            let r = simulate(c.as_mut(), &circle(), &p);
            assert!(r.completed, "{name}: the LQR fallback should still fly");
            assert_eq!(
                r.fallback_count, r.steps,
                "{name}: every step should fall back"
            );
            assert!(c.diagnostics().last_was_fallback);
            assert_eq!(c.diagnostics().status, SolveStatus::MaxIterations);
        }
    }

    #[test]
    fn non_finite_state_gives_finite_thrust() {
        let p = QuadParams::default();
        for name in CONTROLLER_NAMES {
            let mut c = make_controller(name, "smooth", &p, &ControllerOptions::default()).unwrap();
            let mut x = State::zeros();
            x[idx::Z] = -1.0;
            x[idx::U] = f64::NAN;
            let f = c.act(&x, 0.0, &circle());
            assert!(
                f.iter()
                    .all(|v| v.is_finite() && *v >= 0.0 && *v <= p.f_max),
                "{name}: {f:?}"
            );
            assert!(c.diagnostics().last_was_fallback, "{name}");
            assert_eq!(c.diagnostics().fallback_count, 1);
            x[idx::U] = 0.0;
            x[idx::THETA] = 2.0; // beyond the Euler singularity
            let f = c.act(&x, 0.01, &circle());
            assert!(
                f.iter()
                    .all(|v| v.is_finite() && *v >= 0.0 && *v <= p.f_max),
                "{name}: {f:?}"
            );
            c.reset();
            assert_eq!(c.diagnostics().fallback_count, 0);
        }
    }
}

//! Every controller through the [`super::Controller`] trait: tracking, solver failure and
//! states outside the domain fall back to a finite thrust.

use super::test_support::Circle;
use super::*;
use crate::model::{idx, QuadParams, State};

fn circle() -> Circle {
    Circle::standard()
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

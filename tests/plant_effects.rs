//! Motor lag, drag and wind against their analytic responses.

use nalgebra::Vector3;
use rotorgym::model::state::{hover_state, idx};
use rotorgym::model::{QuadParams, Thrust};
use rotorgym::physics::{PhysicsConfig, PlantEffects, QuadWorld};

fn world(effects: PlantEffects) -> (QuadParams, QuadWorld) {
    let params = QuadParams::default();
    let config = PhysicsConfig {
        effects,
        ..Default::default()
    };
    let mut w = QuadWorld::new(&params, &config, 1).unwrap();
    w.set_state(0, &hover_state(Vector3::new(0.0, 0.0, -3.0)));
    (params, w)
}

#[test]
fn without_effects_the_applied_thrust_is_the_command() {
    let (_, mut w) = world(PlantEffects::default());
    let f = Thrust::new(1.0, 1.1, 1.2, 1.3);
    w.step(&[f]);
    assert_eq!(w.applied_thrust(0), f);
}

#[test]
fn motor_lag_follows_a_first_order_response() {
    let tau = 0.05;
    let (params, mut w) = world(PlantEffects {
        motor_time_constant: tau,
        ..Default::default()
    });
    let h = params.hover_thrust();
    let cmd = Thrust::repeat(2.0);
    // After k control periods from hover, the thrust is cmd + (h − cmd) e^(−t/τ); the mean
    // over the period lags it. Check the end-of-period value through the mean of the next
    // period bounds and the limit.
    let mut last = Thrust::repeat(h);
    for k in 1..=40 {
        w.step(&[cmd]);
        let mean = w.applied_thrust(0)[0];
        let t_end = k as f64 * params.dt;
        let at_end = 2.0 + (h - 2.0) * (-t_end / tau).exp();
        let at_start = 2.0 + (h - 2.0) * (-(t_end - params.dt) / tau).exp();
        assert!(
            mean > at_start - 1e-12 && mean < at_end + 1e-12,
            "k={k}: {mean} not in [{at_start}, {at_end}]"
        );
        assert!(mean >= last[0]);
        last = w.applied_thrust(0);
    }
    assert!((last[0] - 2.0).abs() < 0.01);
}

#[test]
fn drag_slows_a_coasting_body_exponentially() {
    let c = 0.2;
    let (params, mut w) = world(PlantEffects {
        drag: c,
        ..Default::default()
    });
    let mut s = hover_state(Vector3::new(0.0, 0.0, -3.0));
    s[idx::U] = 2.0;
    w.set_state(0, &s);
    let f = Thrust::repeat(params.hover_thrust());
    for _ in 0..100 {
        w.step(&[f]);
    }
    let v = w.state(0)[idx::U];
    let expected = 2.0 * (-c / params.mass * 1.0).exp();
    assert!((v - expected).abs() < 0.01 * expected, "{v} vs {expected}");
}

#[test]
fn wind_pushes_a_hovering_body_downwind_toward_the_wind_speed() {
    let (params, mut w) = world(PlantEffects {
        drag: 0.3,
        wind: [0.0, 1.5, 0.0],
        ..Default::default()
    });
    let f = Thrust::repeat(params.hover_thrust());
    for _ in 0..500 {
        w.step(&[f]);
    }
    let s = w.state(0);
    assert!(s[idx::Y] > 0.5, "drifted east {} m", s[idx::Y]);
    let east_speed = s[idx::V];
    let expected = 1.5 * (1.0 - (-0.3 / params.mass * 5.0).exp());
    assert!(
        (east_speed - expected).abs() < 0.02,
        "{east_speed} vs {expected}"
    );
}

#[test]
fn bad_effects_are_refused() {
    let params = QuadParams::default();
    for effects in [
        PlantEffects {
            motor_time_constant: -0.1,
            ..Default::default()
        },
        PlantEffects {
            drag: f64::NAN,
            ..Default::default()
        },
        PlantEffects {
            wind: [f64::INFINITY, 0.0, 0.0],
            ..Default::default()
        },
    ] {
        let config = PhysicsConfig {
            effects,
            ..Default::default()
        };
        assert!(QuadWorld::new(&params, &config, 1).is_err());
    }
}

//! The Rust environment core: reset/step contract, errors, termination, truncation.

use rotorgym::env::{thrust_to_action, Env, EnvConfig, Task};
use rotorgym::model::state::idx;
use rotorgym::model::{QuadParams, State, Thrust};
use rotorgym::scenario::ScenarioName;
use rotorgym::Error;

fn hover_action() -> [f32; 4] {
    let p = QuadParams::default();
    thrust_to_action(&Thrust::repeat(p.hover_thrust()), p.f_max)
}

fn track(name: ScenarioName) -> Env {
    Env::new(EnvConfig::new(Task::Track(name)), 0).unwrap()
}

#[test]
fn step_before_reset_is_refused() {
    let mut env = track(ScenarioName::Smooth);
    assert_eq!(env.step(&[0.0; 4]).unwrap_err(), Error::NotReset);
}

#[test]
fn bad_actions_are_refused_and_change_nothing() {
    let mut env = track(ScenarioName::Helix);
    env.reset(Some(3), None);
    env.step(&hover_action()).unwrap();
    let before = env.episode().time();
    for bad in [
        vec![f32::NAN, 0.0, 0.0, 0.0],
        vec![0.0, f32::INFINITY, 0.0, 0.0],
        vec![0.0; 3],
        vec![0.0; 5],
    ] {
        assert!(
            matches!(env.step(&bad), Err(Error::InvalidAction(_))),
            "{bad:?}"
        );
    }
    assert_eq!(env.episode().time(), before);
    assert_eq!(env.episode().steps(), 1);
}

#[test]
fn hover_thrust_holds_position_until_truncation_at_the_scenario_end() {
    // With the exact hover thrust the quadrotor stays at p0; the smooth scenario moves away
    // but stays within 5 m, so the episode runs to its 10 s end: 1000 steps.
    let mut env = track(ScenarioName::Smooth);
    let start = env.reset(None, None);
    assert_eq!(start.t, 0.0);
    let a = hover_action();
    let mut steps = 0;
    loop {
        let (snap, report) = env.step(&a).unwrap();
        steps += 1;
        assert!(
            !report.terminated,
            "terminated at step {steps}: {:?}",
            report.cause
        );
        assert!((snap.state[idx::Z] + 1.0).abs() < 1e-3);
        if report.truncated {
            assert!((snap.t - 10.0).abs() < 1e-9);
            break;
        }
    }
    assert_eq!(steps, 1000);
    assert!(
        env.step(&a).is_err(),
        "stepping an ended episode must be refused"
    );
}

#[test]
fn zero_thrust_crashes_into_the_ground_and_terminates() {
    let mut env = track(ScenarioName::Lines);
    env.reset(None, None);
    let mut total = 0.0;
    for k in 0..200 {
        let (_, report) = env.step(&[-1.0; 4]).unwrap();
        total += report.reward;
        if report.terminated {
            assert_eq!(report.cause.unwrap().as_str(), "ground_contact");
            assert!(report.terms.crash < 0.0);
            assert!(k < 60, "fell for {k} steps");
            // Crashing early earns less than one second of flying.
            assert!(total < 0.15 * 100.0);
            return;
        }
    }
    panic!("no termination after 2 s of free fall");
}

#[test]
fn initial_state_is_honoured_exactly() {
    let mut env = Env::new(EnvConfig::new(Task::Hover), 1).unwrap();
    let s = State::from_column_slice(&[
        0.3, -0.2, -1.5, 0.1, -0.2, 0.4, 0.2, 0.1, -0.3, 0.5, 0.2, -0.1,
    ]);
    let snap = env.reset(Some(5), Some(s));
    assert!((snap.state - s).norm() < 1e-12);
    assert_eq!(snap.t, 0.0);
}

#[test]
fn same_seed_same_floats_different_seed_differs() {
    let run = |seed: u64| {
        let mut env = Env::new(EnvConfig::new(Task::Track(ScenarioName::Random)), 0).unwrap();
        let first = env.reset(Some(seed), None);
        let mut obs = vec![first.observation];
        for k in 0..50 {
            let a = [0.1 * (k % 3) as f32, 0.0, 0.05, -0.02];
            obs.push(env.step(&a).unwrap().0.observation);
        }
        obs
    };
    assert_eq!(run(11), run(11));
    assert_ne!(run(11), run(12));
}

#[test]
fn hover_resets_draw_new_set_points_and_starts() {
    let mut env = Env::new(EnvConfig::new(Task::Hover), 0).unwrap();
    let a = env.reset(Some(1), None);
    let b = env.reset(None, None);
    assert_ne!(a.state, b.state);
    assert_ne!(a.reference, b.reference);
    let again = env.reset(Some(1), None);
    assert_eq!(a.state, again.state);
    assert_eq!(a.reference, again.reference);
}

#[test]
fn observation_delay_returns_the_observation_of_d_steps_ago_and_keeps_info_true() {
    let delay = 3;
    let mut config = EnvConfig::new(Task::Track(ScenarioName::Helix));
    config.observation_delay = delay;
    let mut late = Env::new(config, 0).unwrap();
    let mut now = track(ScenarioName::Helix);
    let first = late.reset(Some(5), None);
    let reset = now.reset(Some(5), None);
    assert_eq!(first.observation, reset.observation);
    let mut history = vec![reset.observation];
    let base = hover_action();
    for k in 1..=40usize {
        let wobble = 0.02 * (k as f32 * 0.7).sin();
        let action = base.map(|a| a + wobble);
        let (l, _) = late.step(&action).unwrap();
        let (n, _) = now.step(&action).unwrap();
        history.push(n.observation);
        // The truth is the same; the observation is that of step k − d (the reset's before).
        assert_eq!(l.state, n.state);
        assert_eq!(l.observation, history[k.saturating_sub(delay)], "step {k}");
    }
    late.reset(Some(6), None);
    let (after, _) = late.step(&base).unwrap();
    let fresh = now.reset(Some(6), None);
    assert_eq!(
        after.observation, fresh.observation,
        "a reset refills the delay with its own observation"
    );
}

#[test]
fn observation_delay_beyond_its_maximum_is_refused() {
    let mut config = EnvConfig::new(Task::Hover);
    config.observation_delay = rotorgym::env::MAX_OBSERVATION_DELAY + 1;
    let msg = match Env::new(config, 0) {
        Err(e) => e.to_string(),
        Ok(_) => panic!("a delay of MAX_OBSERVATION_DELAY + 1 was accepted"),
    };
    assert!(msg.contains("observation_delay"), "{msg}");
}

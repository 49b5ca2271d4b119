//! The experts fly the helix to its end from a start near yaw ±π: from rest at
//! ψ = 3.1 rad spinning at r = 1 rad/s (the yaw crosses ±π within 0.05 s), and from rest
//! at ψ = 3.0 rad, with and without sensor noise (then behind the Kalman observer). The
//! Euler-angle errors of the controllers, of their LQR fallback and of the observer's
//! innovation are wrapped to (−π, π], so no expert sees a 2π jump when ψ crosses ±π.

use rotorgym::control::ControllerOptions;
use rotorgym::env::{thrust_to_action, Env, EnvConfig, ParamValue, Task};
use rotorgym::model::idx;
use rotorgym::rollout::make_expert;
use rotorgym::scenario::ScenarioName;

/// Outcome of one episode: steps flown of the episode's length, the termination cause if
/// it ended early, the average RMS position error (m) and whether every thrust was in
/// [0, f_max].
struct Flight {
    steps: usize,
    max_steps: usize,
    terminated: Option<String>,
    avg_rms: f64,
    thrust_ok: bool,
}

fn fly(expert: &str, psi0: f64, r0: f64, noise: bool) -> Flight {
    let overrides = if noise {
        vec![("sensor_noise".to_string(), ParamValue::Number(1.0))]
    } else {
        Vec::new()
    };
    let config = EnvConfig::from_overrides(Task::Track(ScenarioName::Helix), &overrides).unwrap();
    let mut env = Env::new(config.clone(), 0).unwrap();
    let mut start = env.reset(Some(0), None).state;
    start[idx::PSI] = psi0;
    start[idx::R] = r0;
    let mut snap = env.reset(Some(0), Some(start));
    let mut controller = make_expert(expert, &config, &ControllerOptions::default()).unwrap();
    controller.reset();
    let max_steps = env.episode().max_steps() as usize;
    let f_max = config.params.f_max;
    let mut sq = [0.0; 3];
    let mut flight = Flight {
        steps: 0,
        max_steps,
        terminated: None,
        avg_rms: f64::INFINITY,
        thrust_ok: true,
    };
    for _ in 0..max_steps {
        for (i, s) in sq.iter_mut().enumerate() {
            let e = snap.state[idx::X + i] - snap.reference[i];
            *s += e * e;
        }
        let thrust = controller.act(&snap.measurement, snap.t, env.episode().reference());
        flight.thrust_ok &= thrust
            .iter()
            .all(|f| f.is_finite() && (0.0..=f_max).contains(f));
        let (next, report) = env.step(&thrust_to_action(&thrust, f_max)).unwrap();
        flight.steps += 1;
        snap = next;
        if report.terminated {
            flight.terminated = Some(format!("{:?} at t = {:.2} s", report.cause, snap.t));
            break;
        }
    }
    let n = flight.steps.max(1) as f64;
    flight.avg_rms = sq.iter().map(|s| (s / n).sqrt()).sum::<f64>() / 3.0;
    flight
}

/// Flies `experts` through both starts, with and without noise; the problems found.
fn fly_all(experts: &[&str]) -> Vec<String> {
    let cases = [(3.1, 1.0), (3.0, 0.0)];
    let mut problems = Vec::new();
    for expert in experts {
        for (psi0, r0) in cases {
            for noise in [false, true] {
                let f = fly(expert, psi0, r0, noise);
                let label = format!("{expert} psi0={psi0} r0={r0} noise={noise}");
                println!(
                    "{label}: steps {}/{} avg RMS {:.4} m{}",
                    f.steps,
                    f.max_steps,
                    f.avg_rms,
                    f.terminated
                        .as_ref()
                        .map(|c| format!(" terminated {c}"))
                        .unwrap_or_default()
                );
                if let Some(cause) = &f.terminated {
                    problems.push(format!("{label}: terminated {cause}"));
                }
                if f.steps != f.max_steps {
                    problems.push(format!("{label}: {} of {} steps", f.steps, f.max_steps));
                }
                if !f.thrust_ok {
                    problems.push(format!("{label}: thrust outside [0, f_max]"));
                }
            }
        }
    }
    problems
}

#[test]
fn nmpc_and_blend_fly_the_helix_from_yaw_near_pi() {
    let problems = fly_all(&["nmpc", "blended"]);
    assert!(problems.is_empty(), "{problems:#?}");
}

/// Open: with the wrapped errors the linear MPC and SDRE still hit the ground (MPC at
/// 0.72–0.75 s, SDRE at 1.23–1.34 s), so the 2π jump is not what brings them down. A probe
/// on SDRE (not committed) flew all four cases at 0.020–0.027 m average RMS only when both
/// (a) its velocity, tilt and rate references were rotated by the state's ψ (the reference
/// of `reference_state` is written for ψ ≈ 0) and (b) the yaw error was limited (to 0.3
/// or 1 rad); either alone still crashed. Both change behaviour away from ψ = 0 and are
/// left to a decision; the linear MPC's hover model would also need its position rows in
/// the heading frame.
#[test]
#[ignore = "open: linear MPC and SDRE crash from yaw near pi even with wrapped errors"]
fn mpc_and_sdre_fly_the_helix_from_yaw_near_pi() {
    let problems = fly_all(&["mpc", "sdre"]);
    assert!(problems.is_empty(), "{problems:#?}");
}

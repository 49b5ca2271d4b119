//! Every expert recovers from any initial yaw and flies the helix to its end: from rest at
//! ψ = 3.0 rad, from ψ = 3.1 rad spinning at r = 1 rad/s (the yaw crosses ±π within
//! 0.05 s) and from rest at ψ = −3.1 rad, with and without sensor noise (then behind the
//! Kalman observer), on the rapier physics.
//!
//! What makes it work (see `rotorgym::control::ControlFrame`): the controllers plan in the
//! heading frame, where the state's own yaw is 0 (the hover model's linearization point,
//! and the heading the tilt and velocity references are written for), and act on a yaw
//! error bounded by `max_yaw_error` (0.3 rad by default). Before, the linear MPC and SDRE
//! hit the ground from these starts (MPC at 0.72–0.75 s, SDRE at 1.23–1.34 s) even with
//! the Euler-angle errors wrapped to (−π, π].

use rotorgym::control::{wrap_angle, ControllerOptions};
use rotorgym::env::{thrust_to_action, Env, EnvConfig, ParamValue, Task};
use rotorgym::model::idx;
use rotorgym::rollout::make_expert;
use rotorgym::scenario::ScenarioName;

/// Outcome of one episode: steps flown of the episode's length, the termination cause if
/// it ended early, the average RMS position error (m), whether every thrust was in
/// [0, f_max] and the final yaw (rad, wrapped).
struct Flight {
    steps: usize,
    max_steps: usize,
    terminated: Option<String>,
    avg_rms: f64,
    thrust_ok: bool,
    final_yaw: f64,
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
        final_yaw: f64::NAN,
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
    flight.final_yaw = wrap_angle(snap.state[idx::PSI]);
    flight
}

/// The starts (ψ0 in rad, r0 in rad/s).
const STARTS: [(f64, f64); 3] = [(3.0, 0.0), (3.1, 1.0), (-3.1, 0.0)];

/// Measured average RMS position error (m) of each expert from each start of [`STARTS`],
/// without and with sensor noise: `[[start0 off, start0 on], …]` (seed 0).
fn measured(expert: &str) -> [[f64; 2]; 3] {
    match expert {
        "mpc" => [[0.0281, 0.0289], [0.0195, 0.0199], [0.0195, 0.0200]],
        "sdre" => [[0.1015, 0.1018], [0.0666, 0.0664], [0.0679, 0.0678]],
        "nmpc" => [[0.0246, 0.0238], [0.0227, 0.0229], [0.0226, 0.0228]],
        "blended" => [[0.0143, 0.0142], [0.0144, 0.0147], [0.0146, 0.0150]],
        _ => unreachable!(),
    }
}

/// Flies `expert` from every start, with and without noise; the problems found.
fn fly_all(expert: &str) -> Vec<String> {
    let mut problems = Vec::new();
    for (k, (psi0, r0)) in STARTS.into_iter().enumerate() {
        for (j, noise) in [false, true].into_iter().enumerate() {
            let f = fly(expert, psi0, r0, noise);
            let label = format!("{expert} psi0={psi0} r0={r0} noise={noise}");
            println!(
                "{label}: steps {}/{} avg RMS {:.4} m final yaw {:.4} rad{}",
                f.steps,
                f.max_steps,
                f.avg_rms,
                f.final_yaw,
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
            let bound = 1.25 * measured(expert)[k][j];
            if f.avg_rms.is_nan() || f.avg_rms > bound {
                problems.push(format!(
                    "{label}: average RMS {:.4} m > {bound:.4} m (1.25 × measured)",
                    f.avg_rms
                ));
            }
            // The yaw reference is 0: the bounded yaw error still brings the heading back
            // (to within the 0.07–0.1 rad the linear MPC and SDRE also hold on the helix
            // from ψ = 0).
            if f.final_yaw.is_nan() || f.final_yaw.abs() >= 0.1 {
                problems.push(format!("{label}: final yaw {:.4} rad", f.final_yaw));
            }
        }
    }
    problems
}

#[test]
fn mpc_flies_the_helix_from_any_initial_yaw() {
    let problems = fly_all("mpc");
    assert!(problems.is_empty(), "{problems:#?}");
}

#[test]
fn sdre_flies_the_helix_from_any_initial_yaw() {
    let problems = fly_all("sdre");
    assert!(problems.is_empty(), "{problems:#?}");
}

#[test]
fn nmpc_flies_the_helix_from_any_initial_yaw() {
    let problems = fly_all("nmpc");
    assert!(problems.is_empty(), "{problems:#?}");
}

#[test]
fn blended_flies_the_helix_from_any_initial_yaw() {
    let problems = fly_all("blended");
    assert!(problems.is_empty(), "{problems:#?}");
}

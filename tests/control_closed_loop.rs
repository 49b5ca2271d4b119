//! Every controller on every thesis scenario, closed loop on the analytic model.
//! Run in release mode: `cargo test --release --test control_closed_loop`.

use rand::SeedableRng;
use rotorgym::control::{make_controller, simulate, ControllerOptions};
use rotorgym::model::QuadParams;

/// Thesis average RMS figures (Tables 4.2, 5.2, 6.2); MPC is held to the NMPC figures.
fn thesis_avg_rms(controller: &str, scenario: &str) -> f64 {
    let s = scenario_index(scenario);
    match controller {
        "sdre" => [1.7473, 2.4066, 0.5944, 1.3458][s],
        "nmpc" | "mpc" => [0.8285, 0.3831, 0.4273, 0.9883][s],
        "blended" => [0.6855, 0.3986, 0.4083, 1.2281][s],
        _ => unreachable!(),
    }
}

fn scenario_index(scenario: &str) -> usize {
    ["smooth", "helix", "lines", "spiral"]
        .iter()
        .position(|x| *x == scenario)
        .unwrap()
}

/// Measured average RMS (m) on the analytic model (`cargo run --release --example
/// control_table`), held to 1.25×.
fn measured_avg_rms(controller: &str, scenario: &str) -> f64 {
    let s = scenario_index(scenario);
    match controller {
        "mpc" => [0.0355, 0.0216, 0.0098, 0.0129][s],
        "sdre" => [0.0358, 0.0369, 0.0335, 0.0248][s],
        "nmpc" => [0.0127, 0.0109, 0.0082, 0.0062][s],
        "blended" => [0.0130, 0.0105, 0.0084, 0.0061][s],
        _ => unreachable!(),
    }
}

#[test]
fn every_controller_flies_every_scenario() {
    let params = QuadParams::default();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
    let mut table = String::new();
    for scenario_name in ["smooth", "helix", "lines", "spiral"] {
        let scenario = rotorgym::scenario::from_name(scenario_name, &mut rng).unwrap();
        let mut best = f64::INFINITY;
        for name in ["mpc", "sdre", "nmpc", "blended"] {
            let mut c =
                make_controller(name, scenario_name, &params, &ControllerOptions::default())
                    .unwrap();
            let r = simulate(c.as_mut(), scenario.as_ref(), &params);
            let (med, p99) = r.solve_time_stats();
            table += &format!(
                "{name:8} {scenario_name:7} rms {:.4} {:.4} {:.4} avg {:.4}  median {:.3} ms p99 {:.3} ms\n",
                r.rms[0], r.rms[1], r.rms[2], r.avg_rms, med * 1e3, p99 * 1e3
            );
            assert!(
                r.completed,
                "{name} on {scenario_name} did not reach the end"
            );
            assert!(r.min_thrust >= 0.0 && r.max_thrust <= params.f_max);
            assert!(r.max_abs_theta < std::f64::consts::FRAC_PI_2);
            assert_eq!(r.fallback_count, 0, "{name} on {scenario_name} fell back");
            assert!(
                r.avg_rms <= thesis_avg_rms(name, scenario_name),
                "{name} on {scenario_name}: avg RMS {} above the thesis figure",
                r.avg_rms
            );
            let bound = 1.25 * measured_avg_rms(name, scenario_name);
            assert!(
                r.avg_rms <= bound,
                "{name} on {scenario_name}: avg RMS {} above 1.25 × measured ({bound})",
                r.avg_rms
            );
            best = best.min(r.avg_rms);
        }
        assert!(best <= 0.05, "best controller on {scenario_name}: {best} m");
    }
    println!("{table}");
}

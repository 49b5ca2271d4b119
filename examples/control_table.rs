//! Runs every controller on every scenario with the analytic model and prints the RMS
//! table with solve times. Usage: `cargo run --release --example control_table [ctrl] [scenario]`.

use rotorgym::control::{make_controller, simulate, ControllerOptions};
use rotorgym::model::QuadParams;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let ctrls: Vec<&str> = match args.get(1) {
        Some(c) if c != "all" => vec![c.as_str()],
        _ => vec!["mpc", "sdre", "nmpc", "blended"],
    };
    let scens: Vec<&str> = match args.get(2) {
        Some(s) => vec![s.as_str()],
        None => vec!["smooth", "helix", "lines", "spiral"],
    };
    let params = QuadParams::default();
    let mut rng = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(0);
    println!("controller scenario  x_rms   y_rms   z_rms   avg     max|θ|  Fmin   Fmax  done fb  med_ms  p99_ms  max_ms");
    for c in &ctrls {
        for s in &scens {
            let scenario = rotorgym::scenario::from_name(s, &mut rng).unwrap();
            let mut opts = ControllerOptions::default();
            // Tuning knobs: ROTORGYM_Q="qpos,qang,qvel,qrate" and ROTORGYM_R="r".
            if let Ok(q) = std::env::var("ROTORGYM_Q") {
                let v: Vec<f64> = q.split(',').map(|x| x.parse().unwrap()).collect();
                let mut d = [0.0; 12];
                for (i, di) in d.iter_mut().enumerate() {
                    *di = v[i / 3];
                }
                opts.q_diag = Some(d);
            }
            if let Ok(r) = std::env::var("ROTORGYM_R") {
                opts.r = Some(r.parse().unwrap());
            }
            let mut ctrl = make_controller(c, s, &params, &opts).unwrap();
            let r = simulate(ctrl.as_mut(), scenario.as_ref(), &params);
            let (med, p99) = r.solve_time_stats();
            let max = r.solve_times.iter().cloned().fold(0.0, f64::max);
            println!(
                "{c:10} {s:8} {:7.4} {:7.4} {:7.4} {:7.4} {:6.3} {:6.3} {:6.3} {:5} {:3} {:7.3} {:7.3} {:7.3}",
                r.rms[0], r.rms[1], r.rms[2], r.avg_rms, r.max_abs_theta, r.min_thrust, r.max_thrust,
                r.completed, r.fallback_count, med * 1e3, p99 * 1e3, max * 1e3
            );
        }
    }
}

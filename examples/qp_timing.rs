//! Solve time of the condensed MPC QP (`rotorgym::control::qp::CondensedMpcQp`) on the
//! reference fixture's two cases (`step1`, `step3` of `tests/fixtures/mpc_qp_reference.json`)
//! at three solver tolerances: the mean solve and `set_model` times over 200 calls, the
//! iterations and the first input u0.
//!
//!     cargo run --release --example qp_timing

use nalgebra::{DMatrix, Vector4};
use rotorgym::control::qp::{CondensedMpcQp, MpcQpSpec};
use rotorgym::model::sdc::{Mat12, Mat12x4};
use rotorgym::model::State;
use serde_json::Value;

/// A JSON number, vector or nested list as a matrix (vectors become columns).
fn matrix(v: &Value) -> DMatrix<f64> {
    match v {
        Value::Number(x) => DMatrix::from_element(1, 1, x.as_f64().unwrap()),
        Value::Array(rows) if rows.first().is_some_and(|r| r.is_array()) => {
            let c = rows[0].as_array().unwrap().len();
            DMatrix::from_fn(rows.len(), c, |i, j| rows[i][j].as_f64().unwrap())
        }
        Value::Array(vals) => DMatrix::from_fn(vals.len(), 1, |i, _| vals[i].as_f64().unwrap()),
        _ => panic!("not a matrix: {v}"),
    }
}

/// The fixture's QP: its horizons, diagonal weights, thrust bounds 0 ≤ F ≤ 2.5 N around
/// its hover thrust, and the thesis's angle limits.
fn spec(fx: &Value) -> MpcQpSpec {
    let (q, r) = (matrix(&fx["Q"]), matrix(&fx["R"]));
    let hover = fx["F_hover"].as_f64().unwrap();
    MpcQpSpec {
        n: fx["N"].as_f64().unwrap() as usize,
        m: fx["M"].as_f64().unwrap() as usize,
        q: std::array::from_fn(|i| q[(i, i)]),
        r: std::array::from_fn(|i| r[(i, i)]),
        lb: -hover,
        ub: 2.5 - hover,
        phi_max: std::f64::consts::PI,
        theta_max: std::f64::consts::FRAC_PI_2,
        max_iter: 200,
    }
}

fn main() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/fixtures/mpc_qp_reference.json"
    );
    let fx: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let (a, b) = (matrix(&fx["Ad"]), matrix(&fx["Bd"]));
    let ad = Mat12::from_fn(|i, j| a[(i, j)]);
    let bd = Mat12x4::from_fn(|i, j| b[(i, j)]);
    let n = spec(&fx).n;
    for tol in [1e-8, 1e-6, 1e-5] {
        for case in ["step1", "step3"] {
            let mut qp = CondensedMpcQp::new(spec(&fx)).unwrap();
            qp.set_tolerance(tol);
            qp.set_model(&ad, &bd);
            let rr = matrix(&fx[format!("{case}_Rref").as_str()]);
            let refs: Vec<State> = (0..n).map(|k| State::from_fn(|i, _| rr[(k, i)])).collect();
            let t0 = std::time::Instant::now();
            let (mut it, mut u) = (0, Vector4::zeros());
            for _ in 0..200 {
                let sol = qp.solve(&State::zeros(), &Vector4::zeros(), &refs).unwrap();
                it = sol.iterations;
                u = sol.inputs[0];
            }
            let t_solve = t0.elapsed().as_secs_f64() / 200.0;
            let t1 = std::time::Instant::now();
            for _ in 0..200 {
                qp.set_model(&ad, &bd);
            }
            let t_model = t1.elapsed().as_secs_f64() / 200.0;
            println!(
                "tol {tol:e} {case}: solve {:.3} ms ({it} it), set_model {:.3} ms, u0 {:?}",
                t_solve * 1e3,
                t_model * 1e3,
                u.as_slice()
            );
        }
    }
}

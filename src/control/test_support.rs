//! Fixture loading and a simple circle reference for the controller tests.
use nalgebra::{DMatrix, Vector3};
use serde_json::Value;

use crate::scenario::{RefPoint, Scenario};

fn load(name: &str) -> Value {
    let path = format!("{}/tests/fixtures/{name}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    serde_json::from_str(&text).unwrap()
}

pub fn lqr_fixture() -> Value {
    load("lqr_hover_reference.json")
}

pub fn mpc_fixture() -> Value {
    load("mpc_qp_reference.json")
}

/// The moving-start QP reference: x0 moving, u_prev not hover, per-state weights; cases
/// `moving` (80 of 100 thrust bounds active) and `moving_free` (none active).
pub fn mpc_moving_fixture() -> Value {
    load("mpc_qp_reference_moving.json")
}

/// One case of an MPC QP fixture: its start, previous input, references, first input,
/// optimal cost and optimal moves Δu (clarabel's).
pub struct QpCase {
    pub x0: crate::model::State,
    pub u_prev: nalgebra::Vector4<f64>,
    pub refs: Vec<crate::model::State>,
    pub u0: nalgebra::Vector4<f64>,
    pub j: f64,
    pub moves: Vec<f64>,
}

/// The case `case` (a key prefix such as `step1` or `moving_free`) of fixture `fx`.
pub fn qp_case(fx: &Value, case: &str) -> QpCase {
    let get = |key: &str| fixture_matrix(&fx[format!("{case}_{key}").as_str()]);
    let n = fx["N"].as_f64().unwrap() as usize;
    let x0 = get("x0");
    let up = get("u_prev");
    let rr = get("Rref");
    let u0 = get("u0");
    QpCase {
        x0: crate::model::State::from_column_slice(&x0.as_slice()[..12]),
        u_prev: nalgebra::Vector4::new(up[0], up[1], up[2], up[3]),
        refs: (0..n)
            .map(|k| crate::model::State::from_fn(|i, _| rr[(k, i)]))
            .collect(),
        u0: nalgebra::Vector4::new(u0[0], u0[1], u0[2], u0[3]),
        j: fx[format!("{case}_J").as_str()].as_f64().unwrap(),
        moves: get("z_clarabel").as_slice().to_vec(),
    }
}

/// The fixture's cost J = Σ_k ‖x_k − r_k‖²_Q + Σ_j ‖u_j − u_{j−1}‖²_R of `inputs`
/// (u_0 … u_{M−1}, held after M), computed by simulating the fixture's own A_d, B_d
/// with its full (diagonal) Q and R — independent of the QP's condensing.
pub fn fixture_cost(fx: &Value, case: &QpCase, inputs: &[nalgebra::Vector4<f64>]) -> f64 {
    let ad = fixture_matrix(&fx["Ad"]);
    let bd = fixture_matrix(&fx["Bd"]);
    let q = fixture_matrix(&fx["Q"]);
    let r = fixture_matrix(&fx["R"]);
    let mut x = DMatrix::from_column_slice(12, 1, case.x0.as_slice());
    let mut j = 0.0;
    let mut prev = DMatrix::from_column_slice(4, 1, case.u_prev.as_slice());
    for (k, reference) in case.refs.iter().enumerate() {
        let u = DMatrix::from_column_slice(4, 1, inputs[k.min(inputs.len() - 1)].as_slice());
        if k < inputs.len() {
            let du = &u - &prev;
            j += (du.transpose() * &r * &du)[(0, 0)];
            prev = u.clone();
        }
        x = &ad * &x + &bd * &u;
        let e = &x - DMatrix::from_column_slice(12, 1, reference.as_slice());
        j += (e.transpose() * &q * &e)[(0, 0)];
    }
    j
}

/// The QP of the MPC fixture: its horizons, diagonal weights, thrust bounds
/// 0 ≤ F ≤ 2.5 N around its hover thrust, and the thesis's angle limits.
pub fn mpc_fixture_spec(fx: &Value) -> crate::control::qp::MpcQpSpec {
    let qm = fixture_matrix(&fx["Q"]);
    let rm = fixture_matrix(&fx["R"]);
    let fh = fx["F_hover"].as_f64().unwrap();
    crate::control::qp::MpcQpSpec {
        n: fx["N"].as_f64().unwrap() as usize,
        m: fx["M"].as_f64().unwrap() as usize,
        q: std::array::from_fn(|i| qm[(i, i)]),
        r: std::array::from_fn(|i| rm[(i, i)]),
        lb: -fh,
        ub: 2.5 - fh,
        phi_max: std::f64::consts::PI,
        theta_max: std::f64::consts::FRAC_PI_2,
        max_iter: 200,
    }
}

/// A JSON number, vector or nested list as a matrix (vectors become columns).
pub fn fixture_matrix(v: &Value) -> DMatrix<f64> {
    match v {
        Value::Number(x) => DMatrix::from_element(1, 1, x.as_f64().unwrap()),
        Value::Array(rows) if rows.first().is_some_and(|r| r.is_array()) => {
            let r = rows.len();
            let c = rows[0].as_array().unwrap().len();
            DMatrix::from_fn(r, c, |i, j| rows[i][j].as_f64().unwrap())
        }
        Value::Array(vals) => DMatrix::from_fn(vals.len(), 1, |i, _| vals[i].as_f64().unwrap()),
        _ => panic!("not a matrix: {v}"),
    }
}

/// Horizontal circle of radius `radius` m and period `period` s at 1 m altitude,
/// starting at rest through a warped time like the thesis scenarios.
pub struct Circle {
    pub radius: f64,
    pub period: f64,
    pub duration: f64,
}

impl Circle {
    /// The circle the controller tests fly: 1 m radius, 5 s period, 3 s long.
    pub fn standard() -> Self {
        Self {
            radius: 1.0,
            period: 5.0,
            duration: 3.0,
        }
    }
}

impl Scenario for Circle {
    fn name(&self) -> &str {
        "circle"
    }
    fn duration(&self) -> f64 {
        self.duration
    }
    fn reference(&self, t: f64) -> RefPoint {
        let tau = 0.5;
        let e = (-t / tau).exp();
        let s = t - tau * (1.0 - e);
        let ds = 1.0 - e;
        let dds = e / tau;
        let w = 2.0 * std::f64::consts::PI / self.period;
        let (sn, cs) = (w * s).sin_cos();
        let rad = self.radius;
        let position = Vector3::new(rad * sn, rad * (1.0 - cs), -1.0);
        let dp = Vector3::new(rad * w * cs, rad * w * sn, 0.0);
        let ddp = Vector3::new(-rad * w * w * sn, rad * w * w * cs, 0.0);
        RefPoint {
            position,
            velocity: dp * ds,
            acceleration: ddp * ds * ds + dp * dds,
        }
    }
}

/// The diagonal matrix of `values`.
pub fn diag(values: &[f64]) -> DMatrix<f64> {
    DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(values))
}

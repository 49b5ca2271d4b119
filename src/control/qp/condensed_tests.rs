//! Tests of the condensed QP against the reference fixtures and clarabel.

use super::*;
use crate::control::test_support::{
    fixture_cost, fixture_matrix, mpc_fixture, mpc_fixture_spec, mpc_moving_fixture, qp_case,
};
use crate::model::sdc::{Mat12, Mat12x4};

fn to_mat12(d: &DMatrix<f64>) -> Mat12 {
    Mat12::from_fn(|i, j| d[(i, j)])
}
fn to_mat12x4(d: &DMatrix<f64>) -> Mat12x4 {
    Mat12x4::from_fn(|i, j| d[(i, j)])
}

/// The condensed QP of fixture `fx` on its own model.
fn fixture_qp(fx: &serde_json::Value) -> CondensedMpcQp {
    let mut qp = CondensedMpcQp::new(mpc_fixture_spec(fx)).unwrap();
    qp.set_model(
        &to_mat12(&fixture_matrix(&fx["Ad"])),
        &to_mat12x4(&fixture_matrix(&fx["Bd"])),
    );
    qp
}

/// Solves `case` of `fx` and checks it against the fixture: u0 to `u0_tol` (N), J to
/// 1e-7 relative (the QP's own cost and the fixture's cost of our inputs, summed by
/// simulation), and every move Δu_i to 1e-5 N or, where the fixture's two solvers
/// (OSQP and clarabel) differ by more, to twice their difference: late moves of a
/// constrained case barely change J and are only determined that well. Returns the
/// solution.
fn check_case(
    fx: &serde_json::Value,
    qp: &mut CondensedMpcQp,
    case: &str,
    u0_tol: f64,
) -> QpSolution {
    let c = qp_case(fx, case);
    let sol = qp.solve(&c.x0, &c.u_prev, &c.refs).unwrap();
    assert_eq!(sol.status, SolverStatus::Solved, "{case}");
    for i in 0..4 {
        assert!(
            (sol.inputs[0][i] - c.u0[i]).abs() < u0_tol,
            "{case} u0[{i}]: {} vs {}",
            sol.inputs[0][i],
            c.u0[i]
        );
    }
    let j = fixture_cost(fx, &c, &sol.inputs);
    assert!((j - c.j).abs() < 1e-7 * c.j, "{case} J {j} vs {}", c.j);
    assert!(
        (sol.cost - c.j).abs() < 1e-7 * c.j,
        "{case} QP J {} vs {}",
        sol.cost,
        c.j
    );
    let osqp = fx
        .get(format!("{case}_z_osqp").as_str())
        .map(|v| fixture_matrix(v).as_slice().to_vec());
    let mut prev = c.u_prev;
    for (i, u) in sol.inputs.iter().enumerate() {
        for k in 0..4 {
            let spread = osqp
                .as_ref()
                .map_or(0.0, |z| (z[4 * i + k] - c.moves[4 * i + k]).abs());
            assert!(
                (u[k] - prev[k] - c.moves[4 * i + k]).abs() < 1e-5_f64.max(2.0 * spread),
                "{case} Δu[{i}][{k}]: {} vs {}",
                u[k] - prev[k],
                c.moves[4 * i + k]
            );
        }
        prev = *u;
    }
    sol
}

/// The solve paths (shortcut, active set): the default, clarabel for every
/// constrained QP, clarabel for every QP.
const PATHS: [(bool, bool); 3] = [(true, true), (true, false), (false, false)];

#[test]
fn reproduces_the_reference_qp() {
    let fx = mpc_fixture();
    let mut qp = fixture_qp(&fx);
    for (shortcut, active_set) in PATHS {
        qp.set_shortcut(shortcut);
        qp.set_active_set(active_set);
        for case in ["step1", "step3"] {
            check_case(&fx, &mut qp, case, 1e-6);
        }
    }
}

/// Which inputs (of u_0 … u_{M−1}, per rotor) are on a thrust bound, to 1e-6 N.
fn on_bounds(spec: &MpcQpSpec, inputs: &[Vector4<f64>]) -> Vec<bool> {
    inputs
        .iter()
        .flat_map(|u| u.iter().copied().collect::<Vec<_>>())
        .map(|v| (v - spec.lb).abs() < 1e-6 || (v - spec.ub).abs() < 1e-6)
        .collect()
}

/// The fixture's inputs u_j = u_prev + Σ_{i ≤ j} Δu_i of `case`.
fn fixture_inputs(c: &crate::control::test_support::QpCase) -> Vec<Vector4<f64>> {
    let mut u = c.u_prev;
    c.moves
        .chunks(4)
        .map(|d| {
            u += Vector4::new(d[0], d[1], d[2], d[3]);
            u
        })
        .collect()
}

/// The moving reference: the free response A^k x0, the u_prev term of the first move
/// and per-state weights. With 80 of 100 bounds active a constrained solve must run
/// (the active-set one when on, else clarabel); without active bounds the shortcut
/// −H⁻¹f is the optimum.
#[test]
fn reproduces_the_moving_reference_qp() {
    let fx = mpc_moving_fixture();
    let spec = mpc_fixture_spec(&fx);
    assert_eq!(spec.q[0], 1000.0);
    assert_eq!(spec.q[11], 1.0);
    let active = on_bounds(&spec, &fixture_inputs(&qp_case(&fx, "moving")));
    assert_eq!(active.iter().filter(|a| **a).count(), 80);
    let mut qp = fixture_qp(&fx);
    for (shortcut, active_set) in PATHS {
        qp.set_shortcut(shortcut);
        qp.set_active_set(active_set);
        let sol = check_case(&fx, &mut qp, "moving", 1e-6);
        if active_set {
            assert!(sol.active_set_iterations > 0 && sol.iterations == 0);
        } else {
            assert!(sol.iterations > 0, "bounds active: clarabel must run");
        }
        // Every bound active in the reference is active here (two more inputs end
        // within 1e-6 N of a bound, as in the reference's OSQP solution).
        let ours = on_bounds(&spec, &sol.inputs);
        for (i, (a, o)) in active.iter().zip(&ours).enumerate() {
            assert!(!a || *o, "input {i} should be on its bound");
        }
        let sol = check_case(&fx, &mut qp, "moving_free", 1e-7);
        assert!(on_bounds(&spec, &sol.inputs).iter().all(|a| !a));
        assert_eq!(sol.iterations == 0, shortcut, "shortcut {shortcut}");
    }
    // The shortcut's minimizer by hand: z = −H⁻¹ f from the Hessian and linear term.
    let c = qp_case(&fx, "moving_free");
    let (f, _) = qp.linear_term(&c.x0, &c.u_prev, &c.refs);
    let z = -qp.hessian().clone().cholesky().unwrap().solve(&f);
    for i in 0..4 {
        assert!(
            (z[i] - c.u0[i]).abs() < 1e-8,
            "−H⁻¹f u0[{i}]: {} vs {}",
            z[i],
            c.u0[i]
        );
    }
}

/// The QPs of NMPC steps on `random` references whose unconstrained minimizer breaks a
/// thrust bound (two episodes, flown by the NMPC in the environment): the active-set
/// solve certifies each without clarabel, its point meets the KKT conditions (checked
/// here from H and f directly), its cost is no higher than that of clarabel's solution
/// of the same QP at tolerance 1e-12 and lower by at most 1e-10 of it, and its inputs
/// equal clarabel's to 1e-4 N. (clarabel converges onto the active-set point as its
/// tolerance tightens: its inputs differ by up to 5.9e-3, 5.8e-4 and 5.9e-6 N and its
/// cost is higher by up to 2.8e-8, 1.6e-10 and 2.0e-12 of it at tolerances 1e-8 (the
/// controllers'), 1e-10 and 1e-12.)
#[test]
fn active_set_matches_clarabel_on_constrained_nmpc_qps() {
    use crate::control::experts::mpc_core::{build_qp, fill_refs};
    use crate::control::{in_domain, unwrap_angles, zoh_quadrotor, ControlFrame, Controller};
    use crate::control::{ControllerOptions, SdcNmpc};
    use crate::env::{thrust_to_action, Env, EnvConfig, Task};
    use crate::model::sdc::sdc_matrices;
    use crate::scenario::ScenarioName;

    let config = EnvConfig::new(Task::Track(ScenarioName::Random));
    let params = config.params.clone();
    let cfg = ControllerOptions::default()
        .resolve("nmpc", "random")
        .unwrap();
    let hover = Vector4::repeat(params.hover_thrust());
    let (mut checked, mut worst_dz, mut worst_dj) = (0, 0.0_f64, 0.0_f64);
    for seed in 0..2 {
        let mut env = Env::new(config.clone(), seed).unwrap();
        let mut snap = env.reset(Some(seed), None);
        let mut nmpc = SdcNmpc::new(&params, &cfg).unwrap();
        let mut qp = build_qp(&params, &cfg).unwrap();
        qp.set_active_set(true);
        let mut clarabel = build_qp(&params, &cfg).unwrap();
        clarabel.set_active_set(false);
        clarabel.set_tolerance(1e-12);
        let mut refs = Vec::new();
        let mut u_prev = Vector4::zeros();
        for _ in 0..env.episode().max_steps() {
            let scenario = env.episode().reference();
            let frame = ControlFrame::new(&snap.measurement, 0.0, cfg.max_yaw_error);
            let x = frame.state(&snap.measurement);
            if in_domain(&x, cfg.pitch_guard) {
                let (a, b) = sdc_matrices(&params, &x);
                let (ad, bd) = zoh_quadrotor(&a, &b, params.dt).unwrap();
                qp.set_model(&ad, &bd);
                fill_refs(&params, scenario, snap.t, &frame, &mut refs, cfg.horizon);
                let x0 = unwrap_angles(&x, &frame.reference(&params, scenario, snap.t));
                let sol = qp.solve(&x0, &u_prev, &refs).unwrap();
                if sol.active_set_iterations > 0 {
                    assert_eq!(sol.iterations, 0, "certified without clarabel");
                    assert_eq!(sol.status, SolverStatus::Solved);
                    clarabel.set_model(&ad, &bd);
                    let cl = clarabel.solve(&x0, &u_prev, &refs).unwrap();
                    assert_eq!(cl.status, SolverStatus::Solved);
                    let z = DVector::from_iterator(
                        4 * cfg.control_horizon,
                        sol.inputs.iter().flat_map(|u| u.iter().copied()),
                    );
                    let zc = DVector::from_iterator(
                        4 * cfg.control_horizon,
                        cl.inputs.iter().flat_map(|u| u.iter().copied()),
                    );
                    // KKT of min z'Hz + 2f'z over the box: g = Hz + f.
                    let (f, _) = qp.linear_term(&x0, &u_prev, &refs);
                    let h = qp.hessian();
                    let g = h * &z + &f;
                    let (lb, ub) = (-params.hover_thrust(), params.f_max - params.hover_thrust());
                    let tol = 1e-9 * f.amax().max(h.amax() * lb.abs().max(ub));
                    for i in 0..z.len() {
                        assert!(z[i] >= lb && z[i] <= ub, "bound {i}: {}", z[i]);
                        let ok = if z[i] == lb {
                            g[i] >= -tol
                        } else if z[i] == ub {
                            g[i] <= tol
                        } else {
                            g[i].abs() <= tol
                        };
                        assert!(ok, "KKT {i}: z {} g {} tol {tol}", z[i], g[i]);
                    }
                    let dj = (cl.cost - sol.cost) / cl.cost.abs();
                    assert!(
                        dj > -1e-12 && dj < 1e-10,
                        "cost {} vs {}",
                        sol.cost,
                        cl.cost
                    );
                    let dz = (&z - &zc).amax();
                    assert!(dz < 1e-4, "inputs differ by {dz} N");
                    worst_dz = worst_dz.max(dz);
                    worst_dj = worst_dj.max(dj);
                    checked += 1;
                }
            }
            let thrust = nmpc.act(&snap.measurement, snap.t, scenario);
            let (next, report) = env.step(&thrust_to_action(&thrust, params.f_max)).unwrap();
            nmpc.observe(&next.thrust);
            u_prev = next.thrust - hover;
            snap = next;
            if report.terminated {
                break;
            }
        }
    }
    println!(
        "{checked} constrained QPs, max |z − z_clarabel| {worst_dz:e} N, max ΔJ/J {worst_dj:e}"
    );
    assert!(checked >= 50, "only {checked} constrained QPs");
}

#[test]
fn toeplitz_hessian_matches_dense_condensing() {
    let params = crate::model::QuadParams::default();
    let mut x = State::zeros();
    x[idx::PHI] = 0.3;
    x[idx::THETA] = -0.2;
    x[idx::U] = 1.0;
    x[idx::Q] = 0.5;
    let (ac, bc) = crate::model::sdc::sdc_matrices(&params, &x);
    let (ad, bd) = crate::control::linalg::discretize::zoh(
        &DMatrix::from_fn(12, 12, |i, j| ac[(i, j)]),
        &DMatrix::from_fn(12, 4, |i, j| bc[(i, j)]),
        0.01,
    )
    .unwrap();
    let (n, m) = (12, 5);
    let q: [f64; 12] = std::array::from_fn(|i| 1.0 + i as f64);
    let r = [0.1, 0.2, 0.3, 0.4];
    let mut qp = CondensedMpcQp::new(MpcQpSpec {
        n,
        m,
        q,
        r,
        lb: -1.0,
        ub: 1.0,
        phi_max: 3.0,
        theta_max: 1.5,
        max_iter: 100,
    })
    .unwrap();
    qp.set_model(&to_mat12(&ad), &to_mat12x4(&bd));
    // Dense Γ built column by column from unit inputs through the prediction.
    let nz = 4 * m;
    let mut gamma = DMatrix::<f64>::zeros(12 * n, nz);
    for col in 0..nz {
        let mut z = vec![0.0; nz];
        z[col] = 1.0;
        let xs = qp.predict(&State::zeros(), &z);
        for (k, xk) in xs.iter().enumerate() {
            for s in 0..12 {
                gamma[(12 * k + s, col)] = xk[s];
            }
        }
    }
    let qbar = DMatrix::from_diagonal(&DVector::from_fn(12 * n, |i, _| q[i % 12]));
    let mut h = gamma.transpose() * qbar * &gamma;
    for j in 0..m {
        for c in 0..4 {
            h[(4 * j + c, 4 * j + c)] += if j + 1 < m { 2.0 } else { 1.0 } * r[c];
            if j + 1 < m {
                h[(4 * j + c, 4 * j + 4 + c)] -= r[c];
                h[(4 * j + 4 + c, 4 * j + c)] -= r[c];
            }
        }
    }
    let err = (&h - qp.hessian()).amax();
    assert!(err < 1e-9 * h.amax(), "Hessian mismatch {err}");
}

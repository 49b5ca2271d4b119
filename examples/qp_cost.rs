//! Per-step cost of the MPC QP on Track `random` references, with the active-set solve of
//! the box-constrained QP (see `rotorgym::control::qp`) off and on.
//!
//! For each controller (`nmpc`, `mpc`) and seed, the expert flies one `random` episode in
//! the environment; at every step the QP of that step (the controller's frame, horizon
//! references, model and previous input) is built and solved twice, back to back and in
//! alternating order: by a QP with the active-set solve off ("old": clarabel solves every
//! QP whose unconstrained minimizer breaks a bound, the controllers' default
//! `qp_solver="clarabel"`; the code is otherwise the same) and by one with it on ("new",
//! `qp_solver="active_set"`). Printed per
//! controller: the mean / median / p99 per-step cost in ms (model update and solve) of
//! both, their ratio, the fraction of steps on each path (unconstrained minimizer, active
//! set, clarabel), and the largest difference of the first inputs u_0 (N) and of the
//! costs between the two. The expert's own `act` time with `qp_solver="active_set"`
//! (`nmpc`, `mpc` and `blended`) is printed too.
//!
//! Usage: `cargo run --release --example qp_cost [seeds]` (default 4 seeds, 0..seeds).

use std::time::Instant;

use nalgebra::Vector4;
use rotorgym::control::qp::{CondensedMpcQp, QpSolution};
use rotorgym::control::{
    build_qp, in_domain, make_controller, unwrap_angles, zoh_quadrotor, ControlFrame,
    ControllerOptions, QpSolver,
};
use rotorgym::env::{thrust_to_action, Env, EnvConfig, Task};
use rotorgym::model::sdc::{hover_linearization, sdc_matrices};
use rotorgym::model::{QuadParams, State, Thrust};
use rotorgym::scenario::{Scenario, ScenarioName};

/// One QP as the MPC core builds it.
struct Replica {
    qp: CondensedMpcQp,
    nmpc: bool,
    max_yaw_error: f64,
    pitch_guard: f64,
    refs: Vec<State>,
}

impl Replica {
    fn new(name: &str, params: &QuadParams, active_set: bool) -> Self {
        let options = ControllerOptions {
            qp_solver: Some(if active_set {
                QpSolver::ActiveSet
            } else {
                QpSolver::Clarabel
            }),
            ..ControllerOptions::default()
        };
        let cfg = options.resolve(name, "random").unwrap();
        let mut qp = build_qp(params, &cfg).unwrap();
        let nmpc = name == "nmpc";
        if !nmpc {
            let (a, b) = hover_linearization(params);
            let (ad, bd) = zoh_quadrotor(&a, &b, params.dt).unwrap();
            qp.set_model(&ad, &bd);
        }
        Self {
            qp,
            nmpc,
            max_yaw_error: cfg.max_yaw_error,
            pitch_guard: cfg.pitch_guard,
            refs: Vec::new(),
        }
    }

    /// The step's model update and solve; `None` outside the controller's domain.
    fn step(
        &mut self,
        params: &QuadParams,
        state: &State,
        t: f64,
        reference: &dyn Scenario,
        u_prev: &Vector4<f64>,
    ) -> Option<QpSolution> {
        let frame = ControlFrame::new(state, 0.0, self.max_yaw_error);
        let x_ref = frame.reference(params, reference, t);
        let x = frame.state(state);
        if !in_domain(&x, self.pitch_guard) {
            return None;
        }
        if self.nmpc {
            let (a, b) = sdc_matrices(params, &x);
            let (ad, bd) = zoh_quadrotor(&a, &b, params.dt).unwrap();
            self.qp.set_model(&ad, &bd);
        }
        self.refs.clear();
        for k in 1..=self.qp.horizon() {
            self.refs
                .push(frame.reference(params, reference, t + k as f64 * params.dt));
        }
        let x0 = unwrap_angles(&x, &x_ref);
        self.qp.solve(&x0, u_prev, &self.refs).ok()
    }
}

/// Mean, median and 99th percentile of `v`, in ms.
fn stats(v: &mut [f64]) -> (f64, f64, f64) {
    v.sort_by(f64::total_cmp);
    let mean = v.iter().sum::<f64>() / v.len() as f64;
    let at = |q: f64| v[((v.len() - 1) as f64 * q).round() as usize];
    (mean * 1e3, at(0.5) * 1e3, at(0.99) * 1e3)
}

/// Path counts of a set of solutions: unconstrained, active set, clarabel.
#[derive(Default)]
struct Paths {
    unconstrained: usize,
    active_set: usize,
    clarabel: usize,
    active_set_iterations: u64,
}

impl Paths {
    fn add(&mut self, sol: &QpSolution) {
        if sol.iterations > 0 {
            self.clarabel += 1;
        } else if sol.active_set_iterations > 0 {
            self.active_set += 1;
        } else {
            self.unconstrained += 1;
        }
        self.active_set_iterations += u64::from(sol.active_set_iterations);
    }

    fn describe(&self) -> String {
        let n = (self.unconstrained + self.active_set + self.clarabel).max(1) as f64;
        format!(
            "unconstrained {:.1} %, active set {:.1} % ({:.1} it. mean), clarabel {:.1} %",
            100.0 * self.unconstrained as f64 / n,
            100.0 * self.active_set as f64 / n,
            self.active_set_iterations as f64 / self.active_set.max(1) as f64,
            100.0 * self.clarabel as f64 / n
        )
    }
}

fn main() {
    let seeds: u64 = std::env::args()
        .nth(1)
        .map_or(4, |s| s.parse().expect("seeds: a whole number"));
    let config = EnvConfig::new(Task::Track(ScenarioName::Random));
    let params = config.params.clone();
    let fh = Thrust::repeat(params.hover_thrust());
    println!("Track `random`, seeds 0..{seeds}, per-step cost in ms (mean / median / p99)");
    for name in ["nmpc", "mpc", "blended"] {
        let mut act_times = Vec::new();
        let (mut old_t, mut new_t) = (Vec::new(), Vec::new());
        let (mut old_p, mut new_p) = (Paths::default(), Paths::default());
        let (mut du0, mut dcost) = (0.0_f64, 0.0_f64);
        for seed in 0..seeds {
            let mut env = Env::new(config.clone(), seed).unwrap();
            let mut snap = env.reset(Some(seed), None);
            // The expert as users make it with `qp_solver="active_set"`.
            let options = ControllerOptions {
                qp_solver: Some(QpSolver::ActiveSet),
                ..ControllerOptions::default()
            };
            let mut ctrl = make_controller(name, "random", &params, &options).unwrap();
            ctrl.reset();
            let mut replicas = (name != "blended").then(|| {
                (
                    Replica::new(name, &params, false),
                    Replica::new(name, &params, true),
                )
            });
            let mut u_prev = Vector4::zeros();
            for step in 0..env.episode().max_steps() {
                let reference = env.episode().reference();
                if let Some((old, new)) = replicas.as_mut() {
                    let run = |r: &mut Replica, times: &mut Vec<f64>| {
                        let t0 = Instant::now();
                        let sol = r.step(&params, &snap.measurement, snap.t, reference, &u_prev);
                        times.push(t0.elapsed().as_secs_f64());
                        sol
                    };
                    let (so, sn) = if step % 2 == 0 {
                        let so = run(old, &mut old_t);
                        (so, run(new, &mut new_t))
                    } else {
                        let sn = run(new, &mut new_t);
                        (run(old, &mut old_t), sn)
                    };
                    if let (Some(so), Some(sn)) = (so, sn) {
                        old_p.add(&so);
                        new_p.add(&sn);
                        du0 = du0.max((so.inputs[0] - sn.inputs[0]).amax());
                        dcost = dcost.max((so.cost - sn.cost) / so.cost.abs().max(1e-12));
                    }
                }
                let t0 = Instant::now();
                let thrust = ctrl.act(&snap.measurement, snap.t, reference);
                act_times.push(t0.elapsed().as_secs_f64());
                let (next, report) = env.step(&thrust_to_action(&thrust, params.f_max)).unwrap();
                ctrl.observe(&next.thrust);
                u_prev = next.thrust - fh;
                snap = next;
                if report.terminated {
                    break;
                }
            }
        }
        let (am, amed, a99) = stats(&mut act_times);
        println!(
            "{name}: act {am:.3} / {amed:.3} / {a99:.3} ({} steps)",
            act_times.len()
        );
        if !old_t.is_empty() {
            let (om, omed, o99) = stats(&mut old_t);
            let (nm, nmed, n99) = stats(&mut new_t);
            println!(
                "  QP step, old: {om:.3} / {omed:.3} / {o99:.3}; {}",
                old_p.describe()
            );
            println!(
                "  QP step, new: {nm:.3} / {nmed:.3} / {n99:.3}; {}",
                new_p.describe()
            );
            println!(
                "  old/new: mean {:.2}x, p99 {:.2}x; max |u0 old − new| {du0:.2e} N, max (J old − J new)/J {dcost:.2e}",
                om / nm,
                o99 / n99
            );
        }
    }
}

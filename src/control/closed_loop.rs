//! Closed-loop simulation of a controller on the analytic model.
//!
//! The plant is [`crate::model::rk4_integrate`] with 4 RK4 substeps per control period;
//! the controller runs every Ts = `params.dt` with zero-order hold. The run starts in hover
//! at the scenario's initial reference position and ends at the scenario's duration, or
//! early if the state becomes non-finite or |θ| reaches π/2. Position errors are sampled at
//! the control instants t_k = k Ts, k = 0 … round(duration / Ts) − 1.

use super::controller::Controller;
use crate::model::state::hover_state;
use crate::model::{idx, rk4_integrate, QuadParams, Thrust};
use crate::scenario::Scenario;

/// Summary of one closed-loop run.
#[derive(Clone, Debug, Default)]
pub struct ClosedLoopResult {
    /// RMS position error per world axis (x, y, z), m.
    pub rms: [f64; 3],
    /// Mean of the three RMS values, m (the score of DESIGN §3).
    pub avg_rms: f64,
    /// Largest |θ| seen, rad.
    pub max_abs_theta: f64,
    /// Smallest and largest commanded rotor thrust, N.
    pub min_thrust: f64,
    /// Largest commanded rotor thrust, N.
    pub max_thrust: f64,
    /// Whether the run reached the scenario's end.
    pub completed: bool,
    /// Control steps run.
    pub steps: usize,
    /// Fallback actions during the run.
    pub fallback_count: usize,
    /// Per-step controller wall time, s.
    pub solve_times: Vec<f64>,
}

impl ClosedLoopResult {
    /// Median and 99th percentile of the solve times, s.
    pub fn solve_time_stats(&self) -> (f64, f64) {
        let mut t = self.solve_times.clone();
        if t.is_empty() {
            return (0.0, 0.0);
        }
        t.sort_by(|a, b| a.total_cmp(b));
        let pick = |p: f64| t[((t.len() - 1) as f64 * p).round() as usize];
        (pick(0.5), pick(0.99))
    }
}

/// Runs `controller` on `scenario` with the analytic model.
pub fn simulate(
    controller: &mut dyn Controller,
    scenario: &dyn Scenario,
    params: &QuadParams,
) -> ClosedLoopResult {
    controller.reset();
    let steps = (scenario.duration() / params.dt).round() as usize;
    let mut x = hover_state(scenario.reference(0.0).position);
    let mut sq = [0.0; 3];
    let mut res = ClosedLoopResult {
        min_thrust: f64::INFINITY,
        max_thrust: f64::NEG_INFINITY,
        ..Default::default()
    };
    let mut completed = true;
    for k in 0..steps {
        let t = k as f64 * params.dt;
        let r = scenario.reference(t).position;
        for (i, s) in sq.iter_mut().enumerate() {
            let e = x[idx::X + i] - r[i];
            *s += e * e;
        }
        res.max_abs_theta = res.max_abs_theta.max(x[idx::THETA].abs());
        let f: Thrust = controller.act(&x, t, scenario);
        res.min_thrust = res.min_thrust.min(f.min());
        res.max_thrust = res.max_thrust.max(f.max());
        res.steps = k + 1;
        x = rk4_integrate(params, &x, &f, params.dt, 4);
        if x.iter().any(|v| !v.is_finite()) || x[idx::THETA].abs() >= std::f64::consts::FRAC_PI_2 {
            completed = false;
            break;
        }
    }
    let n = res.steps.max(1) as f64;
    res.rms = sq.map(|s| (s / n).sqrt());
    res.avg_rms = res.rms.iter().sum::<f64>() / 3.0;
    res.completed = completed && res.steps == steps;
    res.fallback_count = controller.diagnostics().fallback_count;
    res.solve_times = controller.diagnostics().solve_times.to_vec();
    res
}

//! Experts in environments: whole expert episodes flown inside Rust, one (`rollout`) or
//! many in parallel (`rollout_batch`), returned as numpy arrays; an expert acting in a
//! single environment ([`policy`]) or in a batch ([`batch`]).

use std::collections::HashMap;
use std::sync::Arc;

use numpy::ndarray::{Array1, Array2, Array3};
use numpy::{IntoPyArray, ToPyArray};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::control::options;
use super::env::config_for;
use super::to_py_err;
use crate::rollout::{RolloutData, RolloutJob, StackedRollouts};

mod batch;
mod policy;

/// The recorder for an optional `.rrd` path (see [`crate::log::recorder`]).
fn recorder_for(
    path: Option<&std::path::Path>,
) -> crate::Result<Box<dyn crate::log::Recorder + Send + Sync>> {
    crate::log::recorder(path, None, true)
}

/// The per-step arrays of `runs` stacked over the jobs ([`StackedRollouts`]) as numpy
/// arrays (jobs, steps[, width]), NaN after an episode's end.
fn stacked<'py>(py: Python<'py>, runs: &[RolloutData], out: &Bound<'py, PyDict>) -> PyResult<()> {
    let s = StackedRollouts::new(runs);
    let (jobs, steps) = (s.episodes, s.steps);
    let wide = [
        ("state", s.state, StackedRollouts::STATE_WIDTH),
        ("reference", s.reference, StackedRollouts::REFERENCE_WIDTH),
        ("thrust", s.thrust, StackedRollouts::THRUST_WIDTH),
    ];
    for (name, values, width) in wide {
        let array = Array3::from_shape_vec((jobs, steps, width), values).expect("stacked shape");
        out.set_item(name, array.into_pyarray(py))?;
    }
    for (name, values) in [
        ("t", s.t),
        ("reward", s.reward),
        ("solve_time", s.solve_time),
    ] {
        let array = Array2::from_shape_vec((jobs, steps), values).expect("stacked shape");
        out.set_item(name, array.into_pyarray(py))?;
    }
    Ok(())
}

/// The outcome of each rollout: length, final state, termination and fallbacks.
fn outcomes<'py>(py: Python<'py>, runs: &[RolloutData], out: &Bound<'py, PyDict>) -> PyResult<()> {
    let final_state = Array2::from_shape_fn((runs.len(), 12), |(j, i)| runs[j].final_state[i]);
    out.set_item("final_state", final_state.into_pyarray(py))?;
    let length: Array1<i64> = runs.iter().map(|r| r.t.len() as i64).collect();
    out.set_item("length", length.into_pyarray(py))?;
    let terminated: Vec<bool> = runs.iter().map(|r| r.terminated).collect();
    out.set_item("terminated", terminated.to_pyarray(py))?;
    let termination: Vec<Option<&str>> = runs.iter().map(|r| r.termination).collect();
    out.set_item("termination", termination)?;
    let fallbacks: Array1<i64> = runs.iter().map(|r| r.fallbacks as i64).collect();
    out.set_item("fallbacks", fallbacks.into_pyarray(py))?;
    Ok(())
}

/// Flies a whole episode of `scenario` with expert `controller` inside Rust. Returns a
/// dict of numpy arrays (t, state, reference, thrust, reward, solve_time) and the
/// outcome (terminated, termination, fallbacks, final_state).
#[pyfunction]
#[pyo3(signature = (scenario, controller, seed=0, rrd=None, env_kwargs=None, controller_kwargs=None))]
pub fn rollout<'py>(
    py: Python<'py>,
    scenario: &str,
    controller: &str,
    seed: u64,
    rrd: Option<std::path::PathBuf>,
    env_kwargs: Option<&Bound<'py, PyDict>>,
    controller_kwargs: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    let config = config_for(scenario, env_kwargs)?;
    let options = options(controller_kwargs)?;
    let data = py
        .detach(|| -> crate::Result<_> {
            let mut expert = crate::rollout::make_expert(controller, &config, &options)?;
            let mut recorder = recorder_for(rrd.as_deref())?;
            crate::rollout::rollout(&config, expert.as_mut(), seed, recorder.as_mut())
        })
        .map_err(to_py_err)?;
    let out = PyDict::new(py);
    let runs = std::slice::from_ref(&data);
    stacked(py, runs, &out)?;
    outcomes(py, runs, &out)?;
    // One episode: drop the leading job axis.
    for name in ["state", "reference", "thrust", "t", "reward", "solve_time"] {
        let item = out.get_item(name)?.expect("set above");
        out.set_item(name, item.get_item(0)?)?;
    }
    out.set_item("final_state", data.final_state.as_slice().to_pyarray(py))?;
    out.set_item("terminated", data.terminated)?;
    out.set_item("termination", data.termination)?;
    out.set_item("fallbacks", data.fallbacks)?;
    out.del_item("length")?;
    Ok(out)
}

/// Flies episode k of `scenarios[k]` seeded `seeds[k]` with a fresh expert `controller`,
/// all in parallel inside Rust with the GIL released. Returns the arrays of `rollout`
/// stacked over the episodes as (episodes, steps, ...) with NaN after each episode's end,
/// `length` (episodes,) and the outcomes as arrays (episodes,) or a list (termination).
#[pyfunction]
#[pyo3(signature = (scenarios, seeds, controller, env_kwargs=None, controller_kwargs=None))]
pub fn rollout_batch<'py>(
    py: Python<'py>,
    scenarios: Vec<String>,
    seeds: Vec<u64>,
    controller: &str,
    env_kwargs: Option<&Bound<'py, PyDict>>,
    controller_kwargs: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    if scenarios.len() != seeds.len() {
        return Err(PyValueError::new_err(format!(
            "one scenario per seed: {} scenarios, {} seeds",
            scenarios.len(),
            seeds.len()
        )));
    }
    let options = options(controller_kwargs)?;
    let mut configs = HashMap::new();
    let mut jobs = Vec::with_capacity(seeds.len());
    for (scenario, &seed) in scenarios.iter().zip(&seeds) {
        let config = match configs.get(scenario) {
            Some(c) => Arc::clone(c),
            None => {
                let c = Arc::new(config_for(scenario, env_kwargs)?);
                configs.insert(scenario.clone(), Arc::clone(&c));
                c
            }
        };
        jobs.push(RolloutJob { config, seed });
    }
    let runs = py
        .detach(|| crate::rollout::rollout_many(&jobs, controller, &options))
        .map_err(to_py_err)?;
    let out = PyDict::new(py);
    stacked(py, &runs, &out)?;
    outcomes(py, &runs, &out)?;
    Ok(out)
}

/// Adds the rollouts and the experts to the module.
pub(super) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(rollout, m)?)?;
    m.add_function(wrap_pyfunction!(rollout_batch, m)?)?;
    m.add_class::<policy::NativeExpert>()?;
    m.add_class::<batch::NativeBatchExpert>()?;
    Ok(())
}

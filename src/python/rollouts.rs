//! Whole expert episodes flown inside Rust: one (`rollout`) or many in parallel
//! (`rollout_batch`), returned as numpy arrays.

use std::collections::HashMap;
use std::sync::Arc;

use numpy::ndarray::{Array1, Array2, Array3};
use numpy::{IntoPyArray, ToPyArray};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::control::options;
use super::{config_for, to_py_err};
use crate::rollout::{RolloutData, RolloutJob};

/// Row k of a rollout's vector-valued per-step arrays: state, reference, thrust.
fn step_rows(data: &RolloutData, k: usize) -> [&[f64]; 3] {
    [
        data.state[k].as_slice(),
        data.reference[k].as_slice(),
        data.thrust[k].as_slice(),
    ]
}

/// The per-step arrays of `runs` stacked over the jobs into (jobs, steps, width) arrays,
/// NaN after an episode's end; `steps` is the longest episode's length.
fn stacked<'py>(py: Python<'py>, runs: &[RolloutData], out: &Bound<'py, PyDict>) -> PyResult<()> {
    let jobs = runs.len();
    let steps = runs.iter().map(|r| r.t.len()).max().unwrap_or(0);
    let mut wide: Vec<Array3<f64>> = [12, 3, 4]
        .iter()
        .map(|&w| Array3::from_elem((jobs, steps, w), f64::NAN))
        .collect();
    let mut t = Array2::from_elem((jobs, steps), f64::NAN);
    let mut reward = t.clone();
    let mut solve_time = t.clone();
    for (j, run) in runs.iter().enumerate() {
        for k in 0..run.t.len() {
            for (array, values) in wide.iter_mut().zip(step_rows(run, k)) {
                for (w, v) in values.iter().enumerate() {
                    array[(j, k, w)] = *v;
                }
            }
            t[(j, k)] = run.t[k];
            reward[(j, k)] = run.reward[k];
            solve_time[(j, k)] = run.solve_time[k];
        }
    }
    let mut wide = wide.into_iter();
    for name in ["state", "reference", "thrust"] {
        out.set_item(name, wide.next().expect("three").into_pyarray(py))?;
    }
    out.set_item("t", t.into_pyarray(py))?;
    out.set_item("reward", reward.into_pyarray(py))?;
    out.set_item("solve_time", solve_time.into_pyarray(py))?;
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
            let mut recorder = super::recorder_for(rrd.as_deref())?;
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

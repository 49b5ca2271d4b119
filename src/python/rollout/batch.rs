//! `NativeBatchExpert`: one expert per environment of a `NativeBatchEnv`, all labelled in
//! one call on every core with the GIL released.

use std::sync::{Mutex, MutexGuard};

use numpy::{
    PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods,
    ToPyArray,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::python::control::options;
use crate::python::env::NativeBatchEnv;
use crate::python::{contiguous, to_py_err};
use crate::rollout::{BatchActions, BatchExpert, BatchStates};

type ActionsAndPlans<'py> = (Bound<'py, PyArray2<f32>>, Bound<'py, PyArray2<f64>>);

/// A C-contiguous copy of `a` (rows × `width`), or its own memory when it already is one.
fn rows<'a>(
    a: &'a PyReadonlyArray2<'_, f64>,
    width: usize,
    n: usize,
    what: &str,
) -> PyResult<std::borrow::Cow<'a, [f64]>> {
    if a.shape() != [n, width] {
        return Err(PyValueError::new_err(format!(
            "{what} must have shape ({n}, {width}), got {:?}",
            a.shape()
        )));
    }
    Ok(contiguous(a))
}

/// One expert per environment of a batch.
#[pyclass(module = "rotorgym._native")]
pub struct NativeBatchExpert {
    // A Mutex makes the (Send) experts shareable as Python requires; it is never contended.
    inner: Mutex<BatchExpert>,
}

impl NativeBatchExpert {
    fn experts(&self) -> MutexGuard<'_, BatchExpert> {
        // A panic inside a controller poisons the lock; the experts themselves stay usable.
        self.inner.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// One diagnostic of every environment's expert, in batch order.
    fn per_env<T>(&self, f: impl Fn(&crate::control::Diagnostics) -> T) -> Vec<T> {
        self.experts()
            .controllers()
            .map(|c| f(c.diagnostics()))
            .collect()
    }
}

#[pymethods]
impl NativeBatchExpert {
    #[new]
    #[pyo3(signature = (name, env, known_plant=false, **kwargs))]
    fn new(
        py: Python<'_>,
        name: &str,
        env: PyRef<'_, NativeBatchEnv>,
        known_plant: bool,
        kwargs: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let options = options(kwargs)?;
        let config = env.inner.config();
        let n = env.inner.num_envs();
        let inner = py
            .detach(|| BatchExpert::new(name, config, &options, known_plant, n))
            .map_err(to_py_err)?;
        Ok(Self {
            inner: Mutex::new(inner),
        })
    }

    /// (actions (N, 4) float32 in [−1, 1], planned thrusts (N, 4) in N) for the (measured)
    /// states (N, 12) at times t (N,) of `env`'s current episodes; `applied` (N, 4) holds
    /// the rotor thrusts applied over the last step (`info["thrust"]`) and `rotor_speed`
    /// (N, 4) the rotor speeds now (`info["rotor_speed"]`, rad/s: on lagging motors the
    /// experts plan from them). Any state values give finite actions; only wrong shapes
    /// raise `ValueError`.
    #[pyo3(signature = (env, state, t, applied=None, rotor_speed=None))]
    fn act<'py>(
        &mut self,
        py: Python<'py>,
        env: PyRef<'py, NativeBatchEnv>,
        state: PyReadonlyArray2<'py, f64>,
        t: PyReadonlyArray1<'py, f64>,
        applied: Option<PyReadonlyArray2<'py, f64>>,
        rotor_speed: Option<PyReadonlyArray2<'py, f64>>,
    ) -> PyResult<ActionsAndPlans<'py>> {
        let n = self.experts().num_envs();
        let state = rows(&state, 12, n, "state")?;
        let t = t.to_vec()?;
        let applied = applied
            .as_ref()
            .map(|a| rows(a, 4, n, "applied"))
            .transpose()?;
        let rotor_speed = rotor_speed
            .as_ref()
            .map(|a| rows(a, 4, n, "rotor_speed"))
            .transpose()?;
        let mut action = vec![0.0f32; n * 4];
        let mut plan = vec![0.0f64; n * 4];
        let batch = &env.inner;
        let mut guard = self.experts();
        let expert = &mut *guard;
        py.detach(|| {
            let states = BatchStates {
                state: &state,
                t: &t,
                applied: applied.as_deref(),
                rotor_speed: rotor_speed.as_deref(),
            };
            let mut out = BatchActions {
                action: &mut action,
                plan: &mut plan,
            };
            expert.act(batch, &states, &mut out)
        })
        .map_err(to_py_err)?;
        Ok((
            PyArray1::from_vec(py, action).reshape([n, 4])?,
            PyArray1::from_vec(py, plan).reshape([n, 4])?,
        ))
    }

    /// Reports the rotor thrusts (N, 4) applied since the last action.
    fn observe(&mut self, applied: PyReadonlyArray2<'_, f64>) -> PyResult<()> {
        let n = self.experts().num_envs();
        let applied = rows(&applied, 4, n, "applied")?;
        self.experts().observe(&applied).map_err(to_py_err)
    }

    /// Forgets every expert's previous input, estimate and diagnostics.
    fn reset(&mut self) {
        self.experts().reset();
    }

    /// Number of environments.
    #[getter]
    fn num_envs(&self) -> usize {
        self.experts().num_envs()
    }

    /// Controller name.
    #[getter]
    fn name(&self) -> &'static str {
        self.experts()
            .controllers()
            .next()
            .expect("num_envs ≥ 1")
            .name()
    }

    /// Wall time of each environment's last solve, s (N,).
    #[getter]
    fn last_solve_time<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.per_env(|d| d.last_solve_time).to_pyarray(py)
    }

    /// Solver iterations of each environment's last solve (N,).
    #[getter]
    fn iterations<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u32>> {
        self.per_env(|d| d.iterations).to_pyarray(py)
    }

    /// Whether each environment's last action came from the fallback law (N,).
    #[getter]
    fn last_was_fallback<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        self.per_env(|d| d.last_was_fallback).to_pyarray(py)
    }

    /// Fallback actions of each environment since its expert's reset (N,).
    #[getter]
    fn fallback_count<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u64>> {
        self.per_env(|d| d.fallback_count as u64).to_pyarray(py)
    }
}

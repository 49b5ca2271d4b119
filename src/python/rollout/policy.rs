//! `NativeExpert`: an expert controller acting in a single environment.

use numpy::{PyArray1, PyReadonlyArray1, ToPyArray};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::model::{State, Thrust};
use crate::python::control::options;
use crate::python::env::NativeEnv;
use crate::python::to_py_err;

type ActionAndThrust<'py> = (Bound<'py, PyArray1<f32>>, Bound<'py, PyArray1<f64>>);

/// A 12-vector of any values (NaN, inf, |θ| ≥ π/2 included): the controllers fall back on
/// what they cannot act on. Only a wrong length is refused.
fn any_state(values: &PyReadonlyArray1<'_, f64>) -> PyResult<State> {
    let v = values.as_array();
    if v.len() != 12 {
        return Err(pyo3::exceptions::PyValueError::new_err(format!(
            "expected 12 values [x y z phi theta psi u v w p q r], got {}",
            v.len()
        )));
    }
    Ok(State::from_iterator(v.iter().copied()))
}

/// Four values of `what`.
fn four(what: &str, values: &PyReadonlyArray1<'_, f64>) -> PyResult<[f64; 4]> {
    let v = values.as_array();
    if v.len() != 4 {
        return Err(pyo3::exceptions::PyValueError::new_err(format!(
            "expected 4 {what}, got {}",
            v.len()
        )));
    }
    Ok([v[0], v[1], v[2], v[3]])
}

/// Four rotor thrusts, N.
fn thrust_from(values: &PyReadonlyArray1<'_, f64>) -> PyResult<Thrust> {
    four("rotor thrusts (N)", values).map(Thrust::from)
}

/// An expert controller bound to an environment's configuration.
#[pyclass(module = "rotorgym._native")]
pub struct NativeExpert {
    // A Mutex makes the (Send) controller shareable as Python requires; it is never contended.
    inner: std::sync::Mutex<crate::rollout::ExpertPolicy>,
}

/// The policy's controller, through the lock.
struct ControllerGuard<'a>(std::sync::MutexGuard<'a, crate::rollout::ExpertPolicy>);

impl ControllerGuard<'_> {
    fn diagnostics(&self) -> &crate::control::Diagnostics {
        self.0.controller().diagnostics()
    }
    fn name(&self) -> &'static str {
        self.0.controller().name()
    }
    fn reset(&mut self) {
        self.0.reset()
    }
}

impl NativeExpert {
    fn policy(&self) -> std::sync::MutexGuard<'_, crate::rollout::ExpertPolicy> {
        // A panic inside a controller poisons the lock; the controller itself stays usable.
        self.inner.lock().unwrap_or_else(|e| e.into_inner())
    }

    fn controller(&self) -> ControllerGuard<'_> {
        ControllerGuard(self.policy())
    }
}

#[pymethods]
impl NativeExpert {
    #[new]
    #[pyo3(signature = (name, env, known_plant=false, **kwargs))]
    fn new(
        name: &str,
        env: PyRef<'_, NativeEnv>,
        known_plant: bool,
        kwargs: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let config = env.inner.episode().config();
        let inner = crate::rollout::ExpertPolicy::new(name, config, &options(kwargs)?, known_plant)
            .map_err(to_py_err)?;
        Ok(Self {
            inner: std::sync::Mutex::new(inner),
        })
    }

    /// (action in [−1, 1]⁴ as float32, thrust in N) for the (measured) `state` at `t`,
    /// tracking the reference of `env`'s current episode; `applied` is the rotor thrust
    /// (N) applied over the last step (`info["thrust"]`) and `rotor_speed` the rotor speeds
    /// now (rad/s, `info["rotor_speed"]`: on lagging motors the expert plans from them).
    /// Any 12 floats give a finite action (a state the controller cannot act on takes the
    /// fallback law); only a state or speeds of the wrong length raise `ValueError`.
    #[pyo3(signature = (env, state, t, applied=None, rotor_speed=None))]
    fn act<'py>(
        &mut self,
        py: Python<'py>,
        env: PyRef<'py, NativeEnv>,
        state: PyReadonlyArray1<'py, f64>,
        t: f64,
        applied: Option<PyReadonlyArray1<'py, f64>>,
        rotor_speed: Option<PyReadonlyArray1<'py, f64>>,
    ) -> PyResult<ActionAndThrust<'py>> {
        let state = any_state(&state)?;
        let applied = applied.map(|a| thrust_from(&a)).transpose()?;
        let rotor_speed = rotor_speed
            .map(|w| four("rotor speeds (rad/s)", &w))
            .transpose()?;
        let mut policy = self.policy();
        if let Some(w) = rotor_speed {
            policy.measure_rotor_speed(&w);
        }
        let (action, thrust) = policy
            .act_applied(env.inner.episode(), &state, t, applied)
            .map_err(to_py_err)?;
        Ok((
            PyArray1::from_slice(py, &action),
            PyArray1::from_slice(py, thrust.as_slice()),
        ))
    }

    /// Reports the rotor thrusts (N) applied since the last action; the next action in the
    /// episode takes them as the previous input.
    fn observe(&mut self, applied: PyReadonlyArray1<'_, f64>) -> PyResult<()> {
        let f = thrust_from(&applied)?;
        self.policy().observe(&f);
        Ok(())
    }

    /// Forgets the previous input, the estimate and the diagnostics.
    fn reset(&mut self) {
        self.controller().reset();
    }

    /// Controller name.
    #[getter]
    fn name(&self) -> &'static str {
        self.controller().name()
    }

    /// The rotor thrusts (N, on the plant the expert plans on) its last action was planned
    /// from, for an expert planning with lagging motors (measured, or its own estimate);
    /// None otherwise or before the first action.
    #[getter]
    fn planned_rotor_thrust<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        let guard = self.controller();
        guard
            .0
            .controller()
            .planned_for()
            .map(|(_, rotor)| PyArray1::from_slice(py, rotor.as_slice()))
    }

    /// Wall time of the last solve, s.
    #[getter]
    fn last_solve_time(&self) -> f64 {
        self.controller().diagnostics().last_solve_time
    }

    /// Wall time of the solves since reset (the last 65,536 at most), s.
    #[getter]
    fn solve_times<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.controller()
            .diagnostics()
            .solve_times
            .to_vec()
            .to_pyarray(py)
    }

    /// Solver iterations of the last solve.
    #[getter]
    fn iterations(&self) -> u32 {
        self.controller().diagnostics().iterations
    }

    /// Status of the last solve.
    #[getter]
    fn status(&self) -> String {
        format!("{:?}", self.controller().diagnostics().status)
    }

    /// Whether the last action came from the safe fallback law.
    #[getter]
    fn last_was_fallback(&self) -> bool {
        self.controller().diagnostics().last_was_fallback
    }

    /// Number of fallback actions since reset.
    #[getter]
    fn fallback_count(&self) -> usize {
        self.controller().diagnostics().fallback_count
    }
}

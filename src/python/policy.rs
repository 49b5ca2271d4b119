//! `NativeMlpPolicy`: a dense MLP policy evaluated in Rust (`crate::policy`).

use std::sync::Mutex;

use numpy::{
    PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use super::{contiguous, to_py_err};
use crate::policy::{Activation, DenseLayer, MlpPolicy, MlpScratch};

type LayerArrays<'py> = (PyReadonlyArray2<'py, f32>, PyReadonlyArray1<'py, f32>);

fn bounds(
    what: &str,
    low: Option<Vec<f32>>,
    high: Option<Vec<f32>>,
) -> PyResult<Option<(Vec<f32>, Vec<f32>)>> {
    match (low, high) {
        (None, None) => Ok(None),
        (Some(lo), Some(hi)) => Ok(Some((lo, hi))),
        _ => Err(PyValueError::new_err(format!(
            "give both {what}_low and {what}_high, or neither"
        ))),
    }
}

/// A dense MLP policy: weights (inputs, outputs) and biases (outputs,) per layer.
/// `rotorgym.policies.MlpPolicy` subclasses it: calling a policy on a float32 array runs
/// here with no Python frame in between; other inputs go to the subclass's
/// `_convert_and_call`.
#[pyclass(module = "rotorgym._native", frozen, subclass)]
pub struct NativeMlpPolicy {
    pub(super) inner: MlpPolicy,
    /// Working memory of single calls (a call that finds it taken allocates its own).
    scratch: Mutex<MlpScratch>,
}

#[pymethods]
impl NativeMlpPolicy {
    #[new]
    #[pyo3(signature = (layers, activation="tanh", input_low=None, input_high=None, output_low=None, output_high=None))]
    fn new(
        layers: Vec<LayerArrays<'_>>,
        activation: &str,
        input_low: Option<Vec<f32>>,
        input_high: Option<Vec<f32>>,
        output_low: Option<Vec<f32>>,
        output_high: Option<Vec<f32>>,
    ) -> PyResult<Self> {
        let dense = layers
            .iter()
            .enumerate()
            .map(|(k, (w, b))| {
                let shape = w.shape();
                let weights: Vec<f32> = w.as_array().iter().copied().collect();
                DenseLayer::new(shape[0], shape[1], weights, b.to_vec()?)
                    .map_err(|e| PyValueError::new_err(format!("layer {k}: {e}")))
            })
            .collect::<PyResult<Vec<_>>>()?;
        let inner = MlpPolicy::new(
            dense,
            Activation::parse(activation).map_err(to_py_err)?,
            bounds("input", input_low, input_high)?,
            bounds("output", output_low, output_high)?,
        )
        .map_err(to_py_err)?;
        let scratch = Mutex::new(inner.scratch());
        Ok(Self { inner, scratch })
    }

    /// `act` for a 1-D float32 array, `act_batch` for a 2-D one; anything else is handed
    /// to the subclass's `_convert_and_call` (which converts it with numpy).
    fn __call__<'py>(
        slf: &Bound<'py, Self>,
        obs: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let py = slf.py();
        let busy = |_| PyValueError::new_err("the observation array is being written elsewhere");
        if let Ok(one) = obs.cast::<PyArray1<f32>>() {
            let one = one.try_readonly().map_err(busy)?;
            return Ok(slf.get().act(py, one)?.into_any());
        }
        if let Ok(many) = obs.cast::<PyArray2<f32>>() {
            let many = many.try_readonly().map_err(busy)?;
            return Ok(slf.get().act_batch(py, many)?.into_any());
        }
        if slf.hasattr("_convert_and_call")? {
            return slf.call_method1("_convert_and_call", (obs,));
        }
        Err(PyValueError::new_err(
            "observations must be a float32 numpy array of shape (input_dim,) or (n, input_dim)",
        ))
    }

    /// The action (output_dim,) for one observation (input_dim,).
    fn act<'py>(
        &self,
        py: Python<'py>,
        obs: PyReadonlyArray1<'py, f32>,
    ) -> PyResult<Bound<'py, PyArray1<f32>>> {
        let obs = contiguous(&obs);
        let mut action = vec![0.0f32; self.inner.output_dim()];
        match self.scratch.try_lock() {
            Ok(mut scratch) => self.inner.act_into(&obs, &mut scratch, &mut action),
            Err(_) => self
                .inner
                .act_into(&obs, &mut self.inner.scratch(), &mut action),
        }
        .map_err(to_py_err)?;
        Ok(PyArray1::from_slice(py, &action))
    }

    /// Actions (n, output_dim) for observations (n, input_dim), rows in parallel with the
    /// GIL released.
    fn act_batch<'py>(
        &self,
        py: Python<'py>,
        obs: PyReadonlyArray2<'py, f32>,
    ) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let shape = obs.shape();
        if shape[1] != self.inner.input_dim() {
            return Err(PyValueError::new_err(format!(
                "observations must have shape (n, {}), got {shape:?}",
                self.inner.input_dim()
            )));
        }
        let rows = shape[0];
        let obs = contiguous(&obs);
        let mut actions = vec![0.0f32; rows * self.inner.output_dim()];
        py.detach(|| self.inner.act_batch(&obs, &mut actions))
            .map_err(to_py_err)?;
        PyArray1::from_vec(py, actions).reshape([rows, self.inner.output_dim()])
    }

    /// Length of an observation.
    #[getter]
    fn input_dim(&self) -> usize {
        self.inner.input_dim()
    }

    /// Length of an action.
    #[getter]
    fn output_dim(&self) -> usize {
        self.inner.output_dim()
    }

    /// Number of layers.
    #[getter]
    fn depth(&self) -> usize {
        self.inner.depth()
    }
}

/// Adds `NativeMlpPolicy` to the module.
pub(super) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<NativeMlpPolicy>()
}

//! `NativeMlpPolicy`: a dense MLP policy evaluated in Rust (`crate::policy`).

use std::borrow::Cow;

use numpy::{
    PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use super::to_py_err;
use crate::policy::{Activation, DenseLayer, MlpPolicy};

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

/// The array's own memory when it is contiguous, else a row-major copy.
fn contiguous<'a, E>(
    slice: Result<&'a [f32], E>,
    copy: impl FnOnce() -> Vec<f32>,
) -> Cow<'a, [f32]> {
    match slice {
        Ok(s) => Cow::Borrowed(s),
        Err(_) => Cow::Owned(copy()),
    }
}

/// A dense MLP policy: weights (inputs, outputs) and biases (outputs,) per layer.
#[pyclass(module = "rotorgym._native", frozen)]
pub struct NativeMlpPolicy {
    inner: MlpPolicy,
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
        Ok(Self { inner })
    }

    /// The action (output_dim,) for one observation (input_dim,).
    fn act<'py>(
        &self,
        py: Python<'py>,
        obs: PyReadonlyArray1<'py, f32>,
    ) -> PyResult<Bound<'py, PyArray1<f32>>> {
        let mut action = vec![0.0f32; self.inner.output_dim()];
        let mut scratch = self.inner.scratch();
        let obs = contiguous(obs.as_slice(), || obs.as_array().iter().copied().collect());
        self.inner
            .act_into(&obs, &mut scratch, &mut action)
            .map_err(to_py_err)?;
        Ok(PyArray1::from_vec(py, action))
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
        let obs = contiguous(obs.as_slice(), || obs.as_array().iter().copied().collect());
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

//! `export_c`, `export_onnx`: a `NativeMlpPolicy` written for use outside rotorgym
//! (`crate::export`).

use pyo3::prelude::*;
use pyo3::types::PyBytes;

use super::policy::NativeMlpPolicy;
use crate::export::{c_sources, onnx_model};

/// The policy as C99 with the observation builder: (header, source, bytes of constant
/// parameters, bytes of stack buffers during a call).
#[pyfunction]
fn export_c(policy: &NativeMlpPolicy) -> (String, String, usize, usize) {
    let c = c_sources(&policy.inner);
    (c.header, c.source, c.parameter_bytes, c.stack_bytes)
}

/// The policy as a serialized ONNX model.
#[pyfunction]
fn export_onnx<'py>(py: Python<'py>, policy: &NativeMlpPolicy) -> Bound<'py, PyBytes> {
    PyBytes::new(py, &onnx_model(&policy.inner))
}

/// Adds `export_c` and `export_onnx` to the module.
pub(super) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(export_c, m)?)?;
    m.add_function(wrap_pyfunction!(export_onnx, m)?)
}

//! pyo3 bindings: type conversion only. Every behaviour lives in the Rust core; errors map
//! to `ValueError` (bad input) or `RuntimeError` (call order, numerical failure).

use numpy::{PyArray1, PyReadonlyArray1};
use pyo3::exceptions::{PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::env::{EnvConfig, ParamValue, Snapshot, Task};
use crate::error::Error;
use crate::model::state::state_from_slice;

mod batch;
mod control;
mod env;
mod render;

/// Converts a core error into the Python exception a user expects.
pub(crate) fn to_py_err(err: Error) -> PyErr {
    match err {
        Error::NotReset | Error::EpisodeEnded | Error::Numerical(_) => {
            PyRuntimeError::new_err(err.to_string())
        }
        Error::Recording(_) => PyOSError::new_err(err.to_string()),
        _ => PyValueError::new_err(err.to_string()),
    }
}

/// Reads keyword overrides from a dict of numbers or lists of numbers.
pub(crate) fn overrides_from_dict(
    kwargs: Option<&Bound<'_, PyDict>>,
) -> PyResult<Vec<(String, ParamValue)>> {
    let mut out = Vec::new();
    if let Some(kwargs) = kwargs {
        for (key, value) in kwargs.iter() {
            let key: String = key.extract()?;
            let value = if let Ok(v) = value.extract::<f64>() {
                ParamValue::Number(v)
            } else if let Ok(v) = value.extract::<Vec<f64>>() {
                ParamValue::List(v)
            } else {
                return Err(PyValueError::new_err(format!(
                    "parameter {key:?} must be a number or a list of numbers, got {}",
                    value.get_type().name()?
                )));
            };
            out.push((key, value));
        }
    }
    Ok(out)
}

pub(crate) fn parse_state(
    values: Option<PyReadonlyArray1<'_, f64>>,
) -> PyResult<Option<crate::model::State>> {
    values
        .map(|v| state_from_slice(v.as_slice()?).map_err(to_py_err))
        .transpose()
}

pub(crate) fn config_for(task: &str, kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<EnvConfig> {
    let task = Task::parse(task).map_err(to_py_err)?;
    EnvConfig::from_overrides(task, &overrides_from_dict(kwargs)?).map_err(to_py_err)
}

/// (observation, state, measurement, t, reference, thrust) as Python objects.
pub(crate) fn snapshot_items<'py>(
    py: Python<'py>,
    s: &Snapshot,
) -> PyResult<Vec<Bound<'py, PyAny>>> {
    Ok(vec![
        PyArray1::from_slice(py, &s.observation).into_any(),
        PyArray1::from_slice(py, s.state.as_slice()).into_any(),
        PyArray1::from_slice(py, s.measurement.as_slice()).into_any(),
        s.t.into_pyobject(py)?.into_any(),
        PyArray1::from_slice(py, s.reference.as_slice()).into_any(),
        PyArray1::from_slice(py, s.thrust.as_slice()).into_any(),
    ])
}

/// The recorder for an optional `.rrd` path (see [`crate::log::recorder`]).
pub(crate) fn recorder_for(
    path: Option<&std::path::Path>,
) -> crate::Result<Box<dyn crate::log::Recorder + Send + Sync>> {
    crate::log::recorder(path, None)
}

/// The compiled module `rotorgym._native`.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<env::NativeEnv>()?;
    m.add_class::<batch::NativeBatchEnv>()?;
    m.add_class::<control::NativeExpert>()?;
    m.add_class::<render::NativeRenderer>()?;
    m.add_function(wrap_pyfunction!(control::dare, m)?)?;
    m.add_function(wrap_pyfunction!(control::lqr, m)?)?;
    m.add_function(wrap_pyfunction!(control::rollout, m)?)?;
    m.add("CONTROLLERS", crate::control::CONTROLLER_NAMES.to_vec())?;
    m.add(
        "CONTROLLER_OPTIONS",
        crate::control::CONTROLLER_KEYWORDS.to_vec(),
    )?;
    m.add("OBS_DIM", crate::env::OBS_DIM)?;
    m.add("RERUN", crate::log::RERUN_ENABLED)?;
    m.add("OBS_HIGH", crate::env::observation::OBS_HIGH.to_vec())?;
    m.add(
        "REWARD_TERMS",
        crate::env::reward::RewardTerms::NAMES.to_vec(),
    )?;
    m.add(
        "PARAMETERS",
        crate::env::overrides::OVERRIDES
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect::<Vec<_>>(),
    )?;
    Ok(())
}

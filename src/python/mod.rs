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
mod batch_expert;
mod control;
mod env;
mod policy;
mod render;
mod rollouts;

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

/// One keyword value: a number (or bool), a list of numbers, a name, or a dict of these.
fn param_value(key: &str, value: &Bound<'_, PyAny>) -> PyResult<ParamValue> {
    if let Ok(v) = value.extract::<f64>() {
        Ok(ParamValue::Number(v))
    } else if let Ok(v) = value.extract::<String>() {
        Ok(ParamValue::Text(v))
    } else if let Ok(d) = value.cast::<PyDict>() {
        Ok(ParamValue::Table(overrides_from_dict(Some(d))?))
    } else if let Ok(v) = value.extract::<Vec<f64>>() {
        Ok(ParamValue::List(v))
    } else {
        Err(PyValueError::new_err(format!(
            "parameter {key:?} must be a number, a list of numbers, a name or a dict, got {}",
            value.get_type().name()?
        )))
    }
}

/// Reads keyword overrides from a dict of numbers, lists of numbers, names or dicts.
pub(crate) fn overrides_from_dict(
    kwargs: Option<&Bound<'_, PyDict>>,
) -> PyResult<Vec<(String, ParamValue)>> {
    let mut out = Vec::new();
    if let Some(kwargs) = kwargs {
        for (key, value) in kwargs.iter() {
            let key: String = key.extract()?;
            let value = param_value(&key, &value)?;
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

/// (observation, state, measurement, t, reference, thrust, quaternion, rotor_speed) as
/// Python objects; the measurement is None where `env` has no sensor noise and the rotor
/// speed None where its thrust coefficient is unknown (arrays are the cost of a step).
pub(crate) fn snapshot_items<'py>(
    py: Python<'py>,
    s: &Snapshot,
    env: &crate::env::Env,
) -> PyResult<Vec<Bound<'py, PyAny>>> {
    let optional = |present: bool, values: &[f64]| -> PyResult<Bound<'py, PyAny>> {
        Ok(if present {
            PyArray1::from_slice(py, values).into_any()
        } else {
            py.None().into_bound(py)
        })
    };
    Ok(vec![
        PyArray1::from_slice(py, &s.observation).into_any(),
        PyArray1::from_slice(py, s.state.as_slice()).into_any(),
        optional(env.has_measurement(), s.measurement.as_slice())?,
        s.t.into_pyobject(py)?.into_any(),
        PyArray1::from_slice(py, s.reference.as_slice()).into_any(),
        PyArray1::from_slice(py, s.thrust.as_slice()).into_any(),
        PyArray1::from_slice(py, &s.quaternion).into_any(),
        optional(env.has_rotor_speed(), &s.rotor_speed)?,
    ])
}

/// One airframe value as the Python object it is: float, int, list of floats or str.
fn airframe_field<'py>(
    py: Python<'py>,
    value: &crate::airframe::AirframeField,
) -> PyResult<Bound<'py, PyAny>> {
    use crate::airframe::AirframeField::{Count, Name, Number, Numbers};
    Ok(match value {
        Number(v) => v.into_pyobject(py)?.into_any(),
        Count(v) => v.into_pyobject(py)?.into_any(),
        Numbers(v) => v.into_pyobject(py)?.into_any(),
        Name(v) => v.into_pyobject(py)?.into_any(),
    })
}

/// The airframe presets as a dict: name → {description, parameters, sources}.
fn airframes(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let out = PyDict::new(py);
    for name in crate::airframe::AIRFRAME_NAMES {
        let a = crate::airframe::airframe(name).map_err(to_py_err)?;
        let fields = PyDict::new(py);
        for (key, value) in a.fields() {
            fields.set_item(key, airframe_field(py, &value)?)?;
        }
        let entry = PyDict::new(py);
        entry.set_item("description", a.description)?;
        entry.set_item("parameters", fields)?;
        entry.set_item(
            "sources",
            a.sources
                .iter()
                .map(|(k, v)| (k.to_string(), v.to_string()))
                .collect::<Vec<_>>(),
        )?;
        out.set_item(name, entry)?;
    }
    Ok(out)
}

/// The thesis's RMS figures as a dict: controller → scenario → (x, y, z, average).
fn thesis_rms(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let out = PyDict::new(py);
    for (controller, rows) in crate::thesis::THESIS_RMS {
        let by_scenario = PyDict::new(py);
        for (scenario, row) in crate::scenario::ScenarioName::ALL_THESIS.iter().zip(rows) {
            let [x, y, z] = row.axes;
            by_scenario.set_item(scenario.as_str(), (x, y, z, row.average))?;
        }
        out.set_item(controller.as_str(), by_scenario)?;
    }
    Ok(out)
}

/// The recorder for an optional `.rrd` path (see [`crate::log::recorder`]).
pub(crate) fn recorder_for(
    path: Option<&std::path::Path>,
) -> crate::Result<Box<dyn crate::log::Recorder + Send + Sync>> {
    crate::log::recorder(path, None, true)
}

/// The compiled module `rotorgym._native`.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<env::NativeEnv>()?;
    m.add_class::<batch::NativeBatchEnv>()?;
    m.add_class::<control::NativeExpert>()?;
    m.add_class::<batch_expert::NativeBatchExpert>()?;
    m.add_class::<render::NativeRenderer>()?;
    m.add_class::<policy::NativeMlpPolicy>()?;
    m.add_function(wrap_pyfunction!(control::dare, m)?)?;
    m.add_function(wrap_pyfunction!(control::lqr, m)?)?;
    m.add_function(wrap_pyfunction!(rollouts::rollout, m)?)?;
    m.add_function(wrap_pyfunction!(rollouts::rollout_batch, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("CONTROLLERS", crate::control::CONTROLLER_NAMES.to_vec())?;
    m.add("SCENARIOS", crate::scenario::SCENARIO_NAMES.to_vec())?;
    m.add(
        "THESIS_SCENARIOS",
        crate::scenario::THESIS_SCENARIO_NAMES.to_vec(),
    )?;
    m.add("TASKS", crate::env::task::TASK_NAMES.to_vec())?;
    m.add("THESIS_RMS", thesis_rms(m.py())?)?;
    m.add(
        "CONTROLLER_OPTIONS",
        crate::control::CONTROLLER_KEYWORDS.to_vec(),
    )?;
    m.add("OBS_DIM", crate::env::OBS_DIM)?;
    m.add("BATCH_FIELDS", batch::batch_fields())?;
    let [step, reset] = batch::record_classes(m.py())?;
    m.add("BatchStep", step.bind(m.py()))?;
    m.add("BatchReset", reset.bind(m.py()))?;
    m.add("AIRFRAMES", airframes(m.py())?)?;
    m.add("ACTION_MODES", crate::flight::ActionMode::NAMES.to_vec())?;
    m.add("ROTOR_LAYOUTS", crate::model::RotorLayout::NAMES.to_vec())?;
    m.add(
        "PLANT_PARAMETERS",
        crate::env::plant::PLANT_VECTOR_NAMES.to_vec(),
    )?;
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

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

/// The airframe presets as a dict: name → {description, parameters, sources}.
fn airframes(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let out = PyDict::new(py);
    for name in crate::airframe::AIRFRAME_NAMES {
        let a = crate::airframe::airframe(name).map_err(to_py_err)?;
        let p = &a.params;
        let fields = PyDict::new(py);
        fields.set_item("mass", p.mass)?;
        fields.set_item("inertia", p.inertia.to_vec())?;
        fields.set_item("arm", p.arm)?;
        fields.set_item("yaw_coeff", p.yaw_coeff)?;
        fields.set_item("f_max", p.f_max)?;
        fields.set_item("frame", p.frame.to_vec())?;
        fields.set_item("rotor_layout", p.layout.as_str())?;
        fields.set_item("thrust_coefficient", p.thrust_coefficient)?;
        fields.set_item("rotor_radius", p.rotor_radius)?;
        fields.set_item("motor_time_constant", a.motor_time_constant)?;
        fields.set_item("substeps", a.substeps)?;
        fields.set_item("inner_loop_substeps", a.inner_loop_substeps)?;
        fields.set_item("solver_iterations", a.solver_iterations)?;
        fields.set_item("rate_gain", a.gains.rate.to_vec())?;
        fields.set_item("rate_damping", a.gains.rate_damping.to_vec())?;
        fields.set_item("attitude_gain", a.gains.attitude)?;
        fields.set_item("rate_limits", a.limits.rates.to_vec())?;
        fields.set_item("max_tilt", a.limits.tilt)?;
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
    m.add("CONTROLLERS", crate::control::CONTROLLER_NAMES.to_vec())?;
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

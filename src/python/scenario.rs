//! The scenario names, and the thesis scenarios' reference trajectories.

use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1};
use pyo3::prelude::*;

use super::to_py_err;
use crate::scenario::{thesis_reference, SCENARIO_NAMES, THESIS_SCENARIO_NAMES};

type Rows<'py> = Bound<'py, PyArray2<f64>>;

/// Positions (m), velocities (m/s) and accelerations (m/s²), each (N, 3) NED, of the thesis
/// scenario `name` at the N `times` (s), and its duration (s); see
/// [`crate::scenario::thesis_reference`].
#[pyfunction]
fn scenario_reference<'py>(
    py: Python<'py>,
    name: &str,
    times: PyReadonlyArray1<'py, f64>,
) -> PyResult<(Rows<'py>, Rows<'py>, Rows<'py>, f64)> {
    let times = times.as_slice()?;
    let (points, duration) = thesis_reference(name, times).map_err(to_py_err)?;
    let rows = |f: fn(&crate::scenario::RefPoint) -> [f64; 3]| {
        let flat: Vec<f64> = points.iter().flat_map(f).collect();
        PyArray1::from_vec(py, flat).reshape([points.len(), 3])
    };
    Ok((
        rows(|p| p.position.into())?,
        rows(|p| p.velocity.into())?,
        rows(|p| p.acceleration.into())?,
        duration,
    ))
}

/// Adds `SCENARIOS` (every tracking scenario), `THESIS_SCENARIOS` and `scenario_reference`
/// to the module.
pub(super) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("SCENARIOS", SCENARIO_NAMES.to_vec())?;
    m.add("THESIS_SCENARIOS", THESIS_SCENARIO_NAMES.to_vec())?;
    m.add_function(wrap_pyfunction!(scenario_reference, m)?)?;
    Ok(())
}

//! The thesis's RMS table ([`crate::thesis`]) as `THESIS_RMS`.

use pyo3::prelude::*;
use pyo3::types::PyDict;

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

/// Adds `THESIS_RMS` to the module.
pub(super) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("THESIS_RMS", thesis_rms(m.py())?)
}

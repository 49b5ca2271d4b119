//! The scenario names.

use pyo3::prelude::*;

use crate::scenario::{SCENARIO_NAMES, THESIS_SCENARIO_NAMES};

/// Adds `SCENARIOS` (every tracking scenario) and `THESIS_SCENARIOS` to the module.
pub(super) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("SCENARIOS", SCENARIO_NAMES.to_vec())?;
    m.add("THESIS_SCENARIOS", THESIS_SCENARIO_NAMES.to_vec())?;
    Ok(())
}

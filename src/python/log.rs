//! Whether the extension was built with the rerun recorder (`RERUN`).

use pyo3::prelude::*;

/// Adds the module's names.
pub(super) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("RERUN", crate::log::RERUN_ENABLED)
}

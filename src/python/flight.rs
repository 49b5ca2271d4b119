//! The action modes (`ACTION_MODES`).

use pyo3::prelude::*;

/// Adds the module's names.
pub(super) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("ACTION_MODES", crate::flight::ActionMode::NAMES.to_vec())
}

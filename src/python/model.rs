//! The rotor layouts (`ROTOR_LAYOUTS`).

use pyo3::prelude::*;

/// Adds the module's names.
pub(super) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("ROTOR_LAYOUTS", crate::model::RotorLayout::NAMES.to_vec())
}

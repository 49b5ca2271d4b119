//! Controllers by name: [`make_controller`].

use super::{Blended, Controller, ControllerName, ControllerOptions, LinearMpc, SdcNmpc, Sdre};
use crate::error::Result;
use crate::model::QuadParams;

/// Names accepted by [`make_controller`], in the order of [`ControllerName::ALL`].
pub const CONTROLLER_NAMES: [&str; 4] = ["mpc", "sdre", "nmpc", "blended"];

/// Builds a controller by name with the per-scenario defaults of [`defaults`] and the
/// given overrides.
pub fn make_controller(
    name: &str,
    scenario: &str,
    params: &QuadParams,
    overrides: &ControllerOptions,
) -> Result<Box<dyn Controller>> {
    let name: ControllerName = name.parse()?;
    params.validate()?;
    overrides.validate()?;
    let options = overrides.resolve(name.as_str(), scenario)?;
    Ok(match name {
        ControllerName::Mpc => Box::new(LinearMpc::new(params, &options)?),
        ControllerName::Sdre => Box::new(Sdre::new(params, &options)?),
        ControllerName::Nmpc => Box::new(SdcNmpc::new(params, &options)?),
        ControllerName::Blended => Box::new(Blended::new(params, &options)?),
    })
}

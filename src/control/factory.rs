//! Controllers by name: [`make_controller`], and [`make_controller_for`] for a plant whose
//! actuators lag or delay.

use super::actuator::{Actuated, Actuators};
use super::controller::Controller;
use super::defaults::ControllerOptions;
use super::experts::{Blended, LinearMpc, SdcNmpc, Sdre};
use super::name::ControllerName;
use crate::error::Result;
use crate::model::QuadParams;

/// Names accepted by [`make_controller`]: [`ControllerName::ALL`]'s, in its order.
pub const CONTROLLER_NAMES: [&str; ControllerName::ALL.len()] = {
    let mut names = [""; ControllerName::ALL.len()];
    let mut i = 0;
    while i < names.len() {
        names[i] = ControllerName::ALL[i].as_str();
        i += 1;
    }
    names
};

/// Builds a controller by name with the per-scenario defaults of [`defaults`] and the
/// given overrides, for instantaneous thrust without delay (the thesis plant).
pub fn make_controller(
    name: &str,
    scenario: &str,
    params: &QuadParams,
    overrides: &ControllerOptions,
) -> Result<Box<dyn Controller>> {
    make_controller_for(name, scenario, params, &Actuators::ideal(), overrides)
}

/// [`make_controller`] for a plant with `actuators`: with a motor time constant the
/// controller plans on the lag-augmented model (16 states, `control::actuator`); with lag
/// or delay it runs inside [`Actuated`], which estimates the rotor thrusts and predicts
/// through the queued commands. For ideal actuators this is [`make_controller`]'s
/// controller itself.
pub fn make_controller_for(
    name: &str,
    scenario: &str,
    params: &QuadParams,
    actuators: &Actuators,
    overrides: &ControllerOptions,
) -> Result<Box<dyn Controller>> {
    let name: ControllerName = name.parse()?;
    params.validate()?;
    overrides.validate()?;
    actuators.validate()?;
    let mut options = overrides.resolve(name.as_str(), scenario)?;
    if name == ControllerName::Sdre
        && actuators.lags()
        && overrides.r.is_none()
        && overrides.r_diag.is_none()
    {
        options.weights.r = options
            .weights
            .r
            .map(|r| r * super::defaults::LAGGED_SDRE_INPUT_WEIGHT_FACTOR);
    }
    let tau = actuators.motor_time_constant;
    let controller: Box<dyn Controller> = match (name, actuators.lags()) {
        (ControllerName::Mpc, false) => Box::new(LinearMpc::new(params, &options)?),
        (ControllerName::Sdre, false) => Box::new(Sdre::new(params, &options)?),
        (ControllerName::Nmpc, false) => Box::new(SdcNmpc::new(params, &options)?),
        (ControllerName::Blended, false) => Box::new(Blended::new(params, &options)?),
        (ControllerName::Mpc, true) => Box::new(LinearMpc::lagged(params, &options, tau)?),
        (ControllerName::Sdre, true) => Box::new(Sdre::lagged(params, &options, tau)?),
        (ControllerName::Nmpc, true) => Box::new(SdcNmpc::lagged(params, &options, tau)?),
        (ControllerName::Blended, true) => Box::new(Blended::lagged(params, &options, tau)?),
    };
    Ok(if actuators.is_ideal() {
        controller
    } else {
        Box::new(Actuated::new(controller, params, actuators))
    })
}

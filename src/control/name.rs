//! The experts by name, as the scenarios are ([`crate::scenario::ScenarioName`]).

use std::fmt;
use std::str::FromStr;

use crate::error::{Error, Result};

/// One of the four thesis controllers.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ControllerName {
    /// Linear MPC on the hover model (thesis ch. 3).
    Mpc,
    /// State-dependent Riccati equation control (ch. 4).
    Sdre,
    /// SDC-based nonlinear MPC (ch. 5).
    Nmpc,
    /// The NMPC+SDRE blend (ch. 6).
    Blended,
}

impl ControllerName {
    /// Every controller, in the thesis's order.
    pub const ALL: [ControllerName; 4] = [
        ControllerName::Mpc,
        ControllerName::Sdre,
        ControllerName::Nmpc,
        ControllerName::Blended,
    ];

    /// The lowercase name, e.g. `"nmpc"`; what [`FromStr`] accepts.
    pub const fn as_str(self) -> &'static str {
        match self {
            ControllerName::Mpc => "mpc",
            ControllerName::Sdre => "sdre",
            ControllerName::Nmpc => "nmpc",
            ControllerName::Blended => "blended",
        }
    }
}

impl fmt::Display for ControllerName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl FromStr for ControllerName {
    type Err = Error;

    /// Parses an exact lowercase name; anything else is an [`Error::InvalidParameter`]
    /// that lists the valid names.
    fn from_str(s: &str) -> Result<Self> {
        ControllerName::ALL
            .into_iter()
            .find(|n| n.as_str() == s)
            .ok_or_else(|| {
                Error::InvalidParameter(format!(
                    "unknown controller {s:?}: expected one of {}",
                    ControllerName::ALL.map(ControllerName::as_str).join(", ")
                ))
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_match_the_exported_list() {
        for name in ControllerName::ALL {
            assert_eq!(name.as_str().parse::<ControllerName>().unwrap(), name);
            assert_eq!(name.to_string(), name.as_str());
        }
        assert_eq!(
            ControllerName::ALL.map(ControllerName::as_str),
            super::super::CONTROLLER_NAMES
        );
        assert!("NMPC".parse::<ControllerName>().is_err());
    }
}

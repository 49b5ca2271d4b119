//! Optional plant effects beyond the ideal thesis plant, all off by default.

use crate::error::{Error, Result};

/// Motor lag, aerodynamic drag and a steady wind.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlantEffects {
    /// Time constant τ of the first-order rotor-thrust response, s (0 = instantaneous).
    /// Each rotor's thrust follows its command as dF/dt = (F_cmd − F) / τ.
    pub motor_time_constant: f64,
    /// Linear drag coefficient c, N·s/m (0 = none): a force −c (v − wind) at the centre
    /// of gravity, world frame.
    pub drag: f64,
    /// Steady wind velocity, NED world frame, m/s.
    pub wind: [f64; 3],
}

impl Default for PlantEffects {
    fn default() -> Self {
        Self {
            motor_time_constant: 0.0,
            drag: 0.0,
            wind: [0.0; 3],
        }
    }
}

impl PlantEffects {
    /// Refuses negative or non-finite values.
    pub fn validate(&self) -> Result<()> {
        for (name, v) in [
            ("motor_time_constant", self.motor_time_constant),
            ("drag", self.drag),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::InvalidParameter(format!(
                    "{name} must be finite and ≥ 0, got {v}"
                )));
            }
        }
        if self.wind.iter().any(|w| !w.is_finite()) {
            return Err(Error::InvalidParameter(format!(
                "wind must be finite, got {:?}",
                self.wind
            )));
        }
        Ok(())
    }

    /// Fraction of the way a rotor's thrust moves toward its command over `h` seconds.
    pub fn lag_fraction(&self, h: f64) -> f64 {
        if self.motor_time_constant == 0.0 {
            1.0
        } else {
            1.0 - (-h / self.motor_time_constant).exp()
        }
    }
}

//! Physical parameters of the quadrotor (thesis Table 7.1 plus the stated assumptions of
//! DESIGN §2), with validation.

use crate::error::{Error, Result};

/// Physical parameters of the quadrotor and the control period.
///
/// All values are SI. The defaults are the ideal thesis plant.
#[derive(Clone, Debug, PartialEq)]
pub struct QuadParams {
    /// Mass m, kg.
    pub mass: f64,
    /// Principal moments of inertia (Ix, Iy, Iz) about the body FRD axes, kg m².
    pub inertia: [f64; 3],
    /// Arm length d: distance from the centre of gravity to each rotor, m.
    pub arm: f64,
    /// Yaw-moment coefficient k: reaction torque per newton of thrust, N·m/N (= m).
    pub yaw_coeff: f64,
    /// Upper thrust bound of each rotor F_max, N. The lower bound is 0.
    pub f_max: f64,
    /// Gravitational acceleration g, m/s², acting along +z of the NED world.
    pub gravity: f64,
    /// Frame size (length along x_body, width along y_body, height along z_body), m.
    /// Only used for the collider.
    pub frame: [f64; 3],
    /// Control period Ts, s. Actions are held constant (zero-order hold) over one period.
    pub dt: f64,
}

impl Default for QuadParams {
    fn default() -> Self {
        Self {
            mass: 0.482,
            inertia: [0.0066, 0.0066, 0.0131],
            arm: 0.265,
            yaw_coeff: 0.01,
            f_max: 2.5,
            gravity: 9.81,
            frame: [0.53, 0.53, 0.15],
            dt: 0.01,
        }
    }
}

fn positive_finite(name: &str, value: f64) -> Result<()> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(Error::InvalidParameter(format!(
            "{name} must be a positive finite number, got {value}"
        )))
    }
}

impl QuadParams {
    /// Checks that every parameter is physically meaningful.
    ///
    /// Refuses non-positive or non-finite masses, inertias, arm, yaw coefficient, frame
    /// sizes and control period; inertias that violate the triangle inequality of a rigid
    /// body; and a thrust bound too low to hover (4 F_max must exceed m g).
    pub fn validate(&self) -> Result<()> {
        positive_finite("mass", self.mass)?;
        for (name, value) in ["Ix", "Iy", "Iz"].iter().zip(self.inertia) {
            positive_finite(name, value)?;
        }
        let [ix, iy, iz] = self.inertia;
        if ix + iy < iz * (1.0 - 1e-9) || iy + iz < ix * (1.0 - 1e-9) || iz + ix < iy * (1.0 - 1e-9)
        {
            return Err(Error::InvalidParameter(format!(
                "inertia ({ix}, {iy}, {iz}) kg m² violates the triangle inequality: no rigid body has it"
            )));
        }
        positive_finite("arm", self.arm)?;
        positive_finite("yaw_coeff", self.yaw_coeff)?;
        positive_finite("gravity", self.gravity)?;
        positive_finite("dt", self.dt)?;
        for (name, value) in ["frame length", "frame width", "frame height"]
            .iter()
            .zip(self.frame)
        {
            positive_finite(name, value)?;
        }
        positive_finite("f_max", self.f_max)?;
        if 4.0 * self.f_max <= self.mass * self.gravity {
            return Err(Error::InvalidParameter(format!(
                "f_max = {} N is too low to hover: 4 f_max must exceed m g = {:.4} N",
                self.f_max,
                self.mass * self.gravity
            )));
        }
        Ok(())
    }

    /// Thrust of each rotor in hover, m g / 4, N.
    pub fn hover_thrust(&self) -> f64 {
        self.mass * self.gravity / 4.0
    }

    /// Body-frame rotor positions (FRD, m) in the plus configuration of DESIGN §1.
    pub fn rotor_positions(&self) -> [[f64; 3]; 4] {
        let d = self.arm;
        [[d, 0.0, 0.0], [0.0, d, 0.0], [-d, 0.0, 0.0], [0.0, -d, 0.0]]
    }

    /// Spin sign of each rotor's reaction torque about z_body: rotors 1 and 3 give +k F,
    /// rotors 2 and 4 give −k F, so that N = k (F1 − F2 + F3 − F4).
    pub const YAW_SIGNS: [f64; 4] = [1.0, -1.0, 1.0, -1.0];
}

//! Physical parameters of the quadrotor (thesis Table 7.1 plus the stated assumptions of
//! DESIGN §2), with validation.

use nalgebra::Matrix4;

use crate::error::{Error, Result};

/// Arrangement of the four rotors in the body frame (DESIGN §1 and §8).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum RotorLayout {
    /// Plus: rotor 1 at (+d, 0, 0), 2 at (0, +d, 0), 3 at (−d, 0, 0), 4 at (0, −d, 0).
    #[default]
    Plus,
    /// X: the plus layout turned +45° about z_body: rotor 1 front right, 2 rear right,
    /// 3 rear left, 4 front left, each at distance d from the centre.
    X,
}

impl RotorLayout {
    /// Names accepted by [`RotorLayout::parse`].
    pub const NAMES: [&'static str; 2] = ["plus", "x"];

    /// Parses `"plus"` or `"x"`.
    pub fn parse(name: &str) -> Result<Self> {
        match name {
            "plus" => Ok(Self::Plus),
            "x" => Ok(Self::X),
            other => Err(crate::keywords::unknown(
                "rotor_layout",
                other,
                &Self::NAMES,
            )),
        }
    }

    /// The layout's name.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Plus => "plus",
            Self::X => "x",
        }
    }
}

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
    /// Rotor arrangement in the body frame.
    pub layout: RotorLayout,
    /// Thrust coefficient k_f of F = k_f ω², N/(rad/s)²; 0 where unknown (then no rotor
    /// speed is reported; the motor dynamics do not depend on it).
    pub thrust_coefficient: f64,
    /// Rotor (propeller) radius, m; only used by the ground effect.
    pub rotor_radius: f64,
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
            layout: RotorLayout::Plus,
            thrust_coefficient: 0.0,
            rotor_radius: 0.1,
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
        positive_finite("rotor_radius", self.rotor_radius)?;
        if !(self.thrust_coefficient.is_finite() && self.thrust_coefficient >= 0.0) {
            return Err(Error::InvalidParameter(format!(
                "thrust_coefficient must be finite and ≥ 0 (0 = unknown), got {}",
                self.thrust_coefficient
            )));
        }
        if !(Self::DT_RANGE.0..=Self::DT_RANGE.1).contains(&self.dt) {
            return Err(Error::InvalidParameter(format!(
                "dt = {} s is outside the supported control periods [{}, {}] s",
                self.dt,
                Self::DT_RANGE.0,
                Self::DT_RANGE.1
            )));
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

    /// Supported control periods Ts, s (inclusive): from 1 kHz to 10 Hz.
    pub const DT_RANGE: (f64, f64) = (1.0e-3, 0.1);

    /// Body-frame rotor positions (FRD, m) of the layout (DESIGN §1 and §8).
    pub fn rotor_positions(&self) -> [[f64; 3]; 4] {
        let d = self.arm;
        match self.layout {
            RotorLayout::Plus => [[d, 0.0, 0.0], [0.0, d, 0.0], [-d, 0.0, 0.0], [0.0, -d, 0.0]],
            RotorLayout::X => {
                let c = d * std::f64::consts::FRAC_1_SQRT_2;
                [[c, c, 0.0], [-c, c, 0.0], [-c, -c, 0.0], [c, -c, 0.0]]
            }
        }
    }

    /// The allocation matrix: rotor thrusts (F1..F4, N) → (collective thrust T = ΣF in N,
    /// roll moment L, pitch moment M, yaw moment N in N·m, about the FRD body axes).
    ///
    /// With thrust along −z_body at rotor position (x_i, y_i): L = −Σ y_i F_i,
    /// M = Σ x_i F_i, N = k Σ s_i F_i with the spin signs [`Self::YAW_SIGNS`]. For the plus
    /// layout this is L = d (F4 − F2), M = d (F1 − F3), N = k (F1 − F2 + F3 − F4).
    /// The physics, the analytic model, the SDC input matrix and the inner loops all use it.
    pub fn allocation(&self) -> Matrix4<f64> {
        let r = self.rotor_positions();
        Matrix4::from_fn(|row, j| match row {
            0 => 1.0,
            1 => -r[j][1],
            2 => r[j][0],
            _ => Self::YAW_SIGNS[j] * self.yaw_coeff,
        })
    }

    /// Spin sign of each rotor's reaction torque about z_body: rotors 1 and 3 give +k F,
    /// rotors 2 and 4 give −k F, so that N = k (F1 − F2 + F3 − F4).
    pub const YAW_SIGNS: [f64; 4] = [1.0, -1.0, 1.0, -1.0];
}

//! Action modes, their limits and the commands they map to.

use nalgebra::Vector3;

use crate::error::{Error, Result};
use crate::model::Thrust;

/// How a normalized action `a ∈ [−1, 1]⁴` is interpreted (DESIGN §8).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum ActionMode {
    /// Per-rotor thrust: F_i = (a_i + 1)/2 · f_max.
    #[default]
    Motor,
    /// Collective thrust and body rates: T = (a_0 + 1)/2 · 4 f_max (N);
    /// (p, q, r) = (a_1, a_2, a_3) ⊙ rate limits (rad/s).
    Ctbr,
    /// Collective thrust, roll, pitch and yaw rate: T as in `Ctbr`;
    /// φ = a_1 · max tilt, θ = a_2 · max tilt (rad); r = a_3 · yaw-rate limit (rad/s).
    Attitude,
}

impl ActionMode {
    /// Names accepted by [`ActionMode::parse`].
    pub const NAMES: [&'static str; 3] = ["motor", "ctbr", "attitude"];

    /// Parses `"motor"`, `"ctbr"` or `"attitude"`.
    pub fn parse(name: &str) -> Result<Self> {
        match name {
            "motor" => Ok(Self::Motor),
            "ctbr" => Ok(Self::Ctbr),
            "attitude" => Ok(Self::Attitude),
            other => Err(crate::keywords::unknown("action_mode", other, &Self::NAMES)),
        }
    }

    /// The mode's name.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Motor => "motor",
            Self::Ctbr => "ctbr",
            Self::Attitude => "attitude",
        }
    }
}

/// Which inner loops track the `ctbr` and `attitude` commands (`inner_loop=`, DESIGN §9).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum InnerLoop {
    /// rotorgym's own loops: a feedback-linearizing rate loop with [`InnerLoopGains`] at
    /// every physics substep, and the attitude loop on it.
    #[default]
    Rotorgym,
    /// The Crazyflie firmware's PID controller, mixer and thrust mapping
    /// ([`super::crazyflie`]).
    Crazyflie,
}

impl InnerLoop {
    /// Names accepted by [`InnerLoop::parse`].
    pub const NAMES: [&'static str; 2] = ["rotorgym", "crazyflie"];

    /// Parses `"rotorgym"` or `"crazyflie"`.
    pub fn parse(name: &str) -> Result<Self> {
        match name {
            "rotorgym" => Ok(Self::Rotorgym),
            "crazyflie" => Ok(Self::Crazyflie),
            other => Err(crate::keywords::unknown("inner_loop", other, &Self::NAMES)),
        }
    }

    /// The loop's name.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Rotorgym => "rotorgym",
            Self::Crazyflie => "crazyflie",
        }
    }
}

/// How one body's inner loops differ from the nominal ones (domain randomization of the
/// flight controller): gain factors, the rate loop's damping and the loop rate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoopVariation {
    /// Factor on every rate-loop gain (dimensionless; 1 = nominal).
    pub rate_gain_scale: f64,
    /// Factor on every attitude-loop gain (dimensionless; 1 = nominal).
    pub attitude_gain_scale: f64,
    /// Factor on the rate loop's derivative gains, on top of `rate_gain_scale`
    /// (dimensionless, ≥ 0; 1 = nominal; 0 leaves no derivative action: a P rate loop for
    /// rotorgym's loops, a PI one for the Crazyflie firmware's).
    pub rate_damping_scale: f64,
    /// How the Crazyflie firmware's controller takes the yaw-rate command: 0 (the
    /// firmware's) integrates it into a yaw set point that its yaw-angle PID holds; 1 gives
    /// it to the yaw-rate PID directly, as a rate (acro) loop does. rotorgym's own loops
    /// are rate loops on yaw either way.
    pub yaw_rate_loop: f64,
    /// Rate the loops run at, Hz; a rate above the physics substep rate runs them at every
    /// substep.
    pub loop_rate: f64,
}

impl LoopVariation {
    /// The nominal loops at `loop_rate` Hz.
    pub fn nominal(loop_rate: f64) -> Self {
        Self {
            rate_gain_scale: 1.0,
            attitude_gain_scale: 1.0,
            rate_damping_scale: 1.0,
            yaw_rate_loop: 0.0,
            loop_rate,
        }
    }

    /// Whether every gain factor is 1.
    pub fn is_gain_nominal(&self) -> bool {
        self.rate_gain_scale == 1.0
            && self.attitude_gain_scale == 1.0
            && self.rate_damping_scale == 1.0
    }

    /// Refuses non-positive or non-finite factors and rates (the damping factor may be 0).
    pub fn validate(&self) -> Result<()> {
        let d = self.rate_damping_scale;
        if !(d.is_finite() && d >= 0.0) {
            return Err(Error::InvalidParameter(format!(
                "rate_damping_scale must be finite and ≥ 0, got {d}"
            )));
        }
        if self.yaw_rate_loop != 0.0 && self.yaw_rate_loop != 1.0 {
            return Err(Error::InvalidParameter(format!(
                "yaw_rate_loop is 0 (the firmware's yaw-angle hold) or 1 (a yaw-rate loop), \
                 got {}",
                self.yaw_rate_loop
            )));
        }
        for (name, v) in [
            ("rate_gain_scale", self.rate_gain_scale),
            ("attitude_gain_scale", self.attitude_gain_scale),
            ("loop_rate", self.loop_rate),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::InvalidParameter(format!(
                    "{name} must be positive and finite, got {v}"
                )));
            }
        }
        Ok(())
    }
}

/// Limits of the `ctbr` and `attitude` commands: the values an action of ±1 maps to.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CommandLimits {
    /// Body-rate command limits (p, q, r), rad/s (`ctbr`; r also in `attitude`).
    pub rates: [f64; 3],
    /// Largest roll and pitch command, rad (`attitude`), below π/2.
    pub tilt: f64,
}

impl CommandLimits {
    /// Refuses non-positive limits and tilts of π/2 or more.
    pub fn validate(&self) -> Result<()> {
        if self.rates.iter().any(|r| !(r.is_finite() && *r > 0.0)) {
            return Err(Error::InvalidParameter(format!(
                "rate_limits must be 3 positive finite rates (rad/s), got {:?}",
                self.rates
            )));
        }
        if !(self.tilt.is_finite() && self.tilt > 0.0 && self.tilt < std::f64::consts::FRAC_PI_2) {
            return Err(Error::InvalidParameter(format!(
                "max_tilt must be in (0, π/2) rad, got {}",
                self.tilt
            )));
        }
        Ok(())
    }
}

/// Gains of the inner loops (see [`super::FlightController`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InnerLoopGains {
    /// Rate-loop proportional gain per body axis (p, q, r), 1/s: the commanded angular
    /// acceleration is `rate ⊙ (ω_cmd − ω) − rate_damping ⊙ ω̇` (rad/s²).
    pub rate: [f64; 3],
    /// Rate-loop derivative gain per body axis (dimensionless, ≥ 0) on the measured
    /// angular acceleration ω̇ (backward difference of the gyro over one substep). It adds
    /// damping where the motors lag; 0 where they do not.
    pub rate_damping: [f64; 3],
    /// Attitude-loop bandwidth (roll/pitch), 1/s: the commanded roll and pitch rates are
    /// `attitude × (attitude error)`.
    pub attitude: f64,
}

impl InnerLoopGains {
    /// These gains with the rate loop's (`rate`, `rate_damping`) × `v.rate_gain_scale`,
    /// `rate_damping` also × `v.rate_damping_scale`, and the attitude loop's ×
    /// `v.attitude_gain_scale`.
    pub fn scaled(&self, v: &LoopVariation) -> Self {
        Self {
            rate: self.rate.map(|g| g * v.rate_gain_scale),
            rate_damping: self
                .rate_damping
                .map(|g| g * v.rate_gain_scale * v.rate_damping_scale),
            attitude: self.attitude * v.attitude_gain_scale,
        }
    }

    /// Refuses non-positive or non-finite gains.
    pub fn validate(&self) -> Result<()> {
        if self.rate.iter().any(|g| !(g.is_finite() && *g > 0.0)) {
            return Err(Error::InvalidParameter(format!(
                "rate_gain must be 3 positive finite gains (1/s), got {:?}",
                self.rate
            )));
        }
        if self
            .rate_damping
            .iter()
            .any(|g| !(g.is_finite() && *g >= 0.0))
        {
            return Err(Error::InvalidParameter(format!(
                "rate_damping must be 3 finite gains ≥ 0, got {:?}",
                self.rate_damping
            )));
        }
        if !(self.attitude.is_finite() && self.attitude > 0.0) {
            return Err(Error::InvalidParameter(format!(
                "attitude_gain must be a positive finite gain (1/s), got {}",
                self.attitude
            )));
        }
        Ok(())
    }
}

/// What the physics holds over one control period for one quadrotor.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum RotorCommand {
    /// Rotor thrust commands, N, each in [0, f_max].
    Thrust(Thrust),
    /// Collective thrust (N) and body rates (p, q, r) (rad/s), tracked by the rate loop.
    Rates {
        /// Collective thrust, N.
        collective: f64,
        /// Body-rate command, rad/s.
        rates: Vector3<f64>,
    },
    /// Collective thrust (N), roll and pitch (rad) and yaw rate (rad/s), tracked by the
    /// attitude loop on the rate loop.
    Attitude {
        /// Collective thrust, N.
        collective: f64,
        /// Roll command φ, rad.
        roll: f64,
        /// Pitch command θ, rad.
        pitch: f64,
        /// Yaw-rate command r, rad/s.
        yaw_rate: f64,
    },
}

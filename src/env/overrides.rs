//! Keyword overrides of an [`EnvConfig`], as given by a user by name (`mass=0.5`,
//! `inertia=[...]`, `substeps=4`, ...). Unknown names and bad values are refused with a
//! message that says which and why.

use crate::error::{Error, Result};

use super::config::{EnvConfig, SensorNoise};

/// A keyword value: a number or a list of numbers.
#[derive(Clone, Debug, PartialEq)]
pub enum ParamValue {
    /// A single number.
    Number(f64),
    /// A list of numbers.
    List(Vec<f64>),
}

/// Names accepted by [`EnvConfig::apply`], with their meaning and unit.
pub const OVERRIDES: [(&str, &str); 25] = [
    ("mass", "mass m, kg"),
    ("inertia", "principal inertia [Ix, Iy, Iz], kg m²"),
    ("ixx", "Ix, kg m²"),
    ("iyy", "Iy, kg m²"),
    ("izz", "Iz, kg m²"),
    ("arm", "arm length d, m"),
    ("yaw_coeff", "yaw coefficient k, N·m/N"),
    ("f_max", "rotor thrust bound, N"),
    ("gravity", "g, m/s²"),
    ("frame", "frame size [length, width, height], m"),
    ("dt", "control period Ts, s"),
    ("substeps", "rapier steps per control period"),
    ("solver_iterations", "rapier solver iterations per step"),
    (
        "sensor_noise",
        "sensor-noise scale (0 = off; 1 = 1 cm, 0.5°, 2 cm/s, 0.02 rad/s)",
    ),
    ("half_width", "flight volume |x|, |y| bound, m"),
    ("ceiling", "flight volume altitude bound, m"),
    (
        "max_tracking_error",
        "largest distance to the reference before termination, m",
    ),
    ("reward_alive", "reward per flying step"),
    ("reward_position", "weight of the position term"),
    (
        "reward_position_scale",
        "length scale of the position term, m",
    ),
    ("reward_velocity", "weight of the velocity penalty"),
    ("reward_attitude", "weight of the tilt penalty"),
    ("reward_rates", "weight of the body-rate penalty"),
    ("reward_action", "weight of the action-change penalty"),
    ("reward_crash", "penalty on termination"),
];

fn number(key: &str, value: &ParamValue) -> Result<f64> {
    match value {
        ParamValue::Number(v) => Ok(*v),
        ParamValue::List(_) => Err(Error::InvalidParameter(format!(
            "{key} takes a single number, got a list"
        ))),
    }
}

fn list3(key: &str, value: &ParamValue) -> Result<[f64; 3]> {
    match value {
        ParamValue::List(v) if v.len() == 3 => Ok([v[0], v[1], v[2]]),
        other => Err(Error::InvalidParameter(format!(
            "{key} takes a list of 3 numbers, got {other:?}"
        ))),
    }
}

fn count(key: &str, value: &ParamValue) -> Result<usize> {
    let v = number(key, value)?;
    if v.fract() != 0.0 || v < 1.0 || !v.is_finite() {
        return Err(Error::InvalidParameter(format!(
            "{key} takes a positive whole number, got {v}"
        )));
    }
    Ok(v as usize)
}

impl EnvConfig {
    /// Applies one keyword override. The configuration is validated as a whole by
    /// [`EnvConfig::validate`] once all overrides are applied.
    pub fn apply(&mut self, key: &str, value: &ParamValue) -> Result<()> {
        let p = &mut self.params;
        match key {
            "mass" => p.mass = number(key, value)?,
            "inertia" => p.inertia = list3(key, value)?,
            "ixx" => p.inertia[0] = number(key, value)?,
            "iyy" => p.inertia[1] = number(key, value)?,
            "izz" => p.inertia[2] = number(key, value)?,
            "arm" => p.arm = number(key, value)?,
            "yaw_coeff" => p.yaw_coeff = number(key, value)?,
            "f_max" => p.f_max = number(key, value)?,
            "gravity" => p.gravity = number(key, value)?,
            "frame" => p.frame = list3(key, value)?,
            "dt" => p.dt = number(key, value)?,
            "substeps" => self.physics.substeps = count(key, value)?,
            "solver_iterations" => self.physics.solver_iterations = count(key, value)?,
            "sensor_noise" => {
                let scale = number(key, value)?;
                if !(scale.is_finite() && scale >= 0.0) {
                    return Err(Error::InvalidParameter(format!(
                        "sensor_noise must be a finite scale ≥ 0, got {scale}"
                    )));
                }
                self.sensor_noise = (scale > 0.0).then(|| SensorNoise::scaled(scale));
            }
            "half_width" => self.volume.half_width = number(key, value)?,
            "ceiling" => self.volume.ceiling = number(key, value)?,
            "max_tracking_error" => self.volume.max_tracking_error = number(key, value)?,
            "reward_alive" => self.reward.alive = number(key, value)?,
            "reward_position" => self.reward.position = number(key, value)?,
            "reward_position_scale" => self.reward.position_scale = number(key, value)?,
            "reward_velocity" => self.reward.velocity = number(key, value)?,
            "reward_attitude" => self.reward.attitude = number(key, value)?,
            "reward_rates" => self.reward.rates = number(key, value)?,
            "reward_action" => self.reward.action = number(key, value)?,
            "reward_crash" => self.reward.crash = number(key, value)?,
            _ => {
                let names: Vec<&str> = OVERRIDES.iter().map(|(n, _)| *n).collect();
                return Err(Error::InvalidParameter(format!(
                    "unknown parameter {key:?}; valid parameters: {}",
                    names.join(", ")
                )));
            }
        }
        Ok(())
    }

    /// Builds a configuration for `task` from keyword overrides, validated.
    pub fn from_overrides(task: super::Task, overrides: &[(String, ParamValue)]) -> Result<Self> {
        let mut config = Self::new(task);
        for (key, value) in overrides {
            config.apply(key, value)?;
        }
        config.validate()?;
        Ok(config)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::env::Task;
    use crate::scenario::ScenarioName;

    #[test]
    fn overrides_apply_and_bad_ones_are_refused_with_reasons() {
        let task = Task::Track(ScenarioName::Smooth);
        let c = EnvConfig::from_overrides(
            task,
            &[
                ("mass".into(), ParamValue::Number(0.5)),
                ("inertia".into(), ParamValue::List(vec![0.01, 0.01, 0.02])),
                ("substeps".into(), ParamValue::Number(4.0)),
            ],
        )
        .unwrap();
        assert_eq!(c.params.mass, 0.5);
        assert_eq!(c.params.inertia, [0.01, 0.01, 0.02]);
        assert_eq!(c.physics.substeps, 4);
        let err = |k: &str, v: ParamValue| {
            EnvConfig::from_overrides(task, &[(k.into(), v)])
                .unwrap_err()
                .to_string()
        };
        assert!(err("mass", ParamValue::Number(-1.0)).contains("mass"));
        assert!(err("f_max", ParamValue::Number(1.0)).contains("too low to hover"));
        assert!(err("substeps", ParamValue::Number(2.5)).contains("whole number"));
        assert!(err("inertia", ParamValue::Number(1.0)).contains("3 numbers"));
        assert!(err("bogus", ParamValue::Number(1.0)).contains("unknown parameter \"bogus\""));
        assert!(err("inertia", ParamValue::List(vec![0.001, 0.001, 0.01])).contains("triangle"));
    }
}

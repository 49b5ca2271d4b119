//! Keyword overrides of an [`EnvConfig`], as given by a user by name (`mass=0.5`,
//! `inertia=[...]`, `substeps=4`, ...). Unknown names and bad values are refused with a
//! message that says which and why.

use crate::error::{Error, Result};
use crate::keywords::unknown;
pub use crate::keywords::ParamValue;

use crate::flight::{ActionMode, InnerLoop};
use crate::model::RotorLayout;

use super::config::EnvConfig;
use super::randomize::Randomization;

/// Names accepted by [`EnvConfig::apply`], with their meaning and unit.
pub const OVERRIDES: [(&str, &str); 55] = [
    (
        "airframe",
        "airframe preset: \"thesis\" (default) or \"cf2x\"; applied before the other keywords",
    ),
    ("rotor_layout", "rotor layout: \"plus\" or \"x\""),
    (
        "action_mode",
        "\"motor\" (per-rotor thrust), \"ctbr\" (collective thrust and body rates) or \"attitude\"",
    ),
    (
        "inner_loop",
        "inner loops of ctbr/attitude: \"rotorgym\" (default) or \"crazyflie\" (the Crazyflie \
         firmware's PID controller, mixer and thrust mapping)",
    ),
    (
        "rate_limits",
        "ctbr/attitude body-rate command limits [p, q, r], rad/s",
    ),
    (
        "max_tilt",
        "attitude-mode roll and pitch command limit, rad",
    ),
    ("rate_gain", "rate-loop proportional gains [p, q, r], 1/s"),
    (
        "rate_damping",
        "rate-loop derivative gains [p, q, r], dimensionless",
    ),
    ("attitude_gain", "attitude-loop gain, 1/s"),
    (
        "action_delay",
        "transport delay of the action, whole control steps",
    ),
    (
        "observation_delay",
        "latency of the observation, whole control steps (info stays the truth)",
    ),
    (
        "thrust_coefficient",
        "k_f of F = k_f ω², N/(rad/s)² (0 = unknown)",
    ),
    ("rotor_radius", "propeller radius for the ground effect, m"),
    (
        "body_drag",
        "quadratic body drag coefficient, N·s²/m² (0 = none)",
    ),
    (
        "rotor_drag",
        "rotor (induced) drag coefficient, s/m (0 = none)",
    ),
    (
        "ground_effect",
        "Cheeseman–Bennett ground effect on each rotor (bool)",
    ),
    (
        "turbulence",
        "Dryden turbulence intensity σ_w, m/s (0 = none)",
    ),
    (
        "randomize",
        "domain randomization: {name: relative half-width or [lo, hi]} drawn at each reset",
    ),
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
        "motor_time_constant",
        "rotor-speed time constant τ_m, s (0 = no lag); the rising one where \
         motor_fall_time_constant is set",
    ),
    (
        "motor_fall_time_constant",
        "rotor-speed time constant while the speed falls, s (0 = motor_time_constant)",
    ),
    (
        "motor_noise",
        "relative standard deviation of each rotor's thrust, dimensionless (0 = none)",
    ),
    (
        "motor_noise_time",
        "correlation time of the motor noise (first-order Gauss–Markov), s (default 0.01)",
    ),
    ("drag", "linear drag coefficient, N·s/m (0 = none)"),
    ("wind", "steady wind [north, east, down], m/s"),
    (
        "sensor_noise",
        "sensor-noise scale (0 = off; 1 = 1 cm, 0.5°, 2 cm/s, 0.02 rad/s)",
    ),
    (
        "imu",
        "IMU: None (default), a preset (\"bmi088\") or a dict of noise densities, bias random \
         walks and turn-on biases; the inner loops and the observation read its gyro",
    ),
    (
        "estimator",
        "state estimate: None (default), \"mocap\", \"flowdeck\" or a dict of position, \
         altitude, velocity, attitude noise and position drift; the observation reads it",
    ),
    (
        "battery",
        "battery: None (default), a preset (\"cf2x\") or a dict of capacity_mAh, \
         internal_resistance_ohm, initial_charge, idle_power_w, power_per_thrust_w_per_n, \
         thrust_curve; its voltage sags with the charge drawn and caps each rotor's thrust",
    ),
    ("half_width", "flight volume |x|, |y| bound, m"),
    ("ceiling", "flight volume altitude bound, m"),
    (
        "max_tracking_error",
        "largest distance to the reference before termination, m",
    ),
    (
        "random_max_speed",
        "Track random: reference speed bound per horizontal axis, m/s (default 2; vertical ≤ 2)",
    ),
    (
        "random_max_accel",
        "Track random: reference acceleration bound per horizontal axis, m/s² (default 3; vertical ≤ 3)",
    ),
    (
        "random_max_frequency",
        "Track random: highest sinusoid frequency of the reference, rad/s (default 1.6)",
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

impl EnvConfig {
    /// Applies one keyword override. The configuration is validated as a whole by
    /// [`EnvConfig::validate`] once all overrides are applied.
    pub fn apply(&mut self, key: &str, value: &ParamValue) -> Result<()> {
        if self.apply_params(key, value)?
            || self.apply_physics(key, value)?
            || self.apply_action(key, value)?
            || self.apply_episode(key, value)?
        {
            return Ok(());
        }
        let names: Vec<&str> = OVERRIDES.iter().map(|(n, _)| *n).collect();
        Err(unknown("parameter", key, &names))
    }

    /// Applies `key` if it names a plant parameter (SI units); whether it does.
    fn apply_params(&mut self, key: &str, value: &ParamValue) -> Result<bool> {
        let p = &mut self.params;
        match key {
            "mass" => p.mass = value.number(key)?,
            "inertia" => p.inertia = value.list::<3>(key)?,
            "ixx" => p.inertia[0] = value.number(key)?,
            "iyy" => p.inertia[1] = value.number(key)?,
            "izz" => p.inertia[2] = value.number(key)?,
            "arm" => p.arm = value.number(key)?,
            "yaw_coeff" => p.yaw_coeff = value.number(key)?,
            "f_max" => p.f_max = value.number(key)?,
            "gravity" => p.gravity = value.number(key)?,
            "frame" => p.frame = value.list::<3>(key)?,
            "dt" => p.dt = value.number(key)?,
            "rotor_layout" => self.params.layout = RotorLayout::parse(value.text(key)?)?,
            "thrust_coefficient" => self.params.thrust_coefficient = value.number(key)?,
            "rotor_radius" => self.params.rotor_radius = value.number(key)?,
            _ => return Ok(false),
        }
        Ok(true)
    }

    /// Applies `key` if it names a physics setting, plant effect or the randomization;
    /// whether it does.
    fn apply_physics(&mut self, key: &str, value: &ParamValue) -> Result<bool> {
        match key {
            "substeps" => self.physics.substeps = value.count(key)?,
            "solver_iterations" => self.physics.solver_iterations = value.count(key)?,
            "motor_time_constant" => {
                self.physics.effects.motor_time_constant = value.number(key)?
            }
            "motor_fall_time_constant" => {
                self.physics.effects.motor_fall_time_constant = value.number(key)?
            }
            "motor_noise" => self.physics.effects.motor_noise = value.number(key)?,
            "motor_noise_time" => self.physics.effects.motor_noise_time = value.number(key)?,
            "drag" => self.physics.effects.drag = value.number(key)?,
            "wind" => self.physics.effects.wind = value.list::<3>(key)?,
            "body_drag" => self.physics.effects.body_drag = value.number(key)?,
            "rotor_drag" => self.physics.effects.rotor_drag = value.number(key)?,
            "ground_effect" => self.physics.effects.ground_effect = value.boolean(key)?,
            "turbulence" => self.physics.effects.turbulence = value.number(key)?,
            "randomize" => self.randomization = Randomization::parse(value.table(key)?)?,
            _ => return Ok(false),
        }
        Ok(true)
    }

    /// Applies `key` if it names an action-path setting (mode, inner loops, delay), the
    /// sensor noise or the airframe (checked only); whether it does.
    fn apply_action(&mut self, key: &str, value: &ParamValue) -> Result<bool> {
        match key {
            "airframe" => {
                let name = value.text(key)?;
                if name != self.airframe {
                    return Err(Error::InvalidParameter(format!(
                        "airframe={name:?} must be given once, before other parameters"
                    )));
                }
            }
            "sensor_noise" => {
                let scale = value.number(key)?;
                if !(scale.is_finite() && scale >= 0.0) {
                    return Err(Error::InvalidParameter(format!(
                        "sensor_noise must be a finite scale ≥ 0, got {scale}"
                    )));
                }
                self.sensor_noise = scale;
            }
            "action_mode" => self.action.mode = ActionMode::parse(value.text(key)?)?,
            "inner_loop" => self.action.inner_loop = InnerLoop::parse(value.text(key)?)?,
            "rate_limits" => self.action.limits.rates = value.list::<3>(key)?,
            "max_tilt" => self.action.limits.tilt = value.number(key)?,
            "rate_gain" => self.action.gains.rate = value.list::<3>(key)?,
            "rate_damping" => self.action.gains.rate_damping = value.list::<3>(key)?,
            "attitude_gain" => self.action.gains.attitude = value.number(key)?,
            "action_delay" => self.action_delay = value.whole(key)?,
            "observation_delay" => self.observation_delay = value.whole(key)?,
            "imu" => self.imu = Some(crate::sensing::ImuSpec::parse(value)?),
            "estimator" => self.estimator = Some(crate::sensing::EstimatorSpec::parse(value)?),
            "battery" => self.battery = Some(crate::physics::battery::BatterySpec::parse(value)?),
            _ => return Ok(false),
        }
        Ok(true)
    }

    /// Applies `key` if it names a flight-volume, random-reference or reward setting;
    /// whether it does.
    fn apply_episode(&mut self, key: &str, value: &ParamValue) -> Result<bool> {
        match key {
            "half_width" => self.volume.half_width = value.number(key)?,
            "ceiling" => self.volume.ceiling = value.number(key)?,
            "max_tracking_error" => self.volume.max_tracking_error = value.number(key)?,
            "random_max_speed" => self.random_limits.max_speed = value.number(key)?,
            "random_max_accel" => self.random_limits.max_accel = value.number(key)?,
            "random_max_frequency" => self.random_limits.max_frequency = value.number(key)?,
            "reward_alive" => self.reward.alive = value.number(key)?,
            "reward_position" => self.reward.position = value.number(key)?,
            "reward_position_scale" => self.reward.position_scale = value.number(key)?,
            "reward_velocity" => self.reward.velocity = value.number(key)?,
            "reward_attitude" => self.reward.attitude = value.number(key)?,
            "reward_rates" => self.reward.rates = value.number(key)?,
            "reward_action" => self.reward.action = value.number(key)?,
            "reward_crash" => self.reward.crash = value.number(key)?,
            _ => return Ok(false),
        }
        Ok(true)
    }

    /// Builds a configuration for `task` from keyword overrides, validated. The airframe
    /// preset (`airframe=`) is applied first, whatever the order of the keywords.
    pub fn from_overrides(task: super::Task, overrides: &[(String, ParamValue)]) -> Result<Self> {
        let airframe = match overrides.iter().find(|(k, _)| k == "airframe") {
            Some((key, value)) => value.text(key)?,
            None => "thesis",
        };
        let mut config = Self::for_airframe(task, airframe)?;
        for (key, value) in overrides {
            config.apply(key, value)?;
        }
        // Unless substeps are given, they follow the plant as configured (preset or hand
        // built): the rotational response time in `motor` mode; in ctbr and attitude, whose
        // inner loops run at the substep rate, the rate loop through the motors as well (under
        // the firmware's loop, whole substeps per update as its rate loop's damping asks).
        if !overrides.iter().any(|(k, _)| k == "substeps") {
            config.physics.substeps = config.default_substeps();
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

    #[test]
    fn random_reference_limits_apply_and_bad_ones_are_refused() {
        let task = Task::Track(ScenarioName::Random);
        let c = EnvConfig::from_overrides(
            task,
            &[
                ("random_max_speed".into(), ParamValue::Number(3.0)),
                ("random_max_accel".into(), ParamValue::Number(6.0)),
                ("random_max_frequency".into(), ParamValue::Number(2.5)),
            ],
        )
        .unwrap();
        let want = crate::scenario::RandomLimits {
            max_speed: 3.0,
            max_accel: 6.0,
            max_frequency: 2.5,
        };
        assert_eq!(c.random_limits, want);
        for (key, bad) in [
            ("random_max_speed", 0.0),
            ("random_max_accel", f64::NAN),
            ("random_max_frequency", 0.1),
        ] {
            let err = EnvConfig::from_overrides(task, &[(key.into(), ParamValue::Number(bad))])
                .unwrap_err()
                .to_string();
            assert!(err.contains(key), "{err}");
        }
    }

    #[test]
    fn every_airframe_field_is_a_keyword_that_sets_it_back() {
        for name in crate::airframe::AIRFRAME_NAMES {
            let preset = crate::airframe::airframe(name).unwrap();
            let nominal = EnvConfig::from_overrides(
                Task::Hover,
                &[("airframe".into(), ParamValue::Text(name.into()))],
            )
            .unwrap();
            for (key, value) in preset.fields() {
                if key == "inner_loop_substeps" {
                    // `substeps` sets it in the inner-loop modes.
                    assert!(!OVERRIDES.iter().any(|(k, _)| *k == key));
                    continue;
                }
                assert!(OVERRIDES.iter().any(|(k, _)| *k == key), "{name}: {key}");
                let value = match value {
                    crate::airframe::AirframeField::Number(v) => ParamValue::Number(v),
                    crate::airframe::AirframeField::Count(v) => ParamValue::Number(v as f64),
                    crate::airframe::AirframeField::Numbers(v) => ParamValue::List(v),
                    crate::airframe::AirframeField::Name(v) => ParamValue::Text(v.into()),
                };
                let again = EnvConfig::from_overrides(
                    Task::Hover,
                    &[
                        ("airframe".into(), ParamValue::Text(name.into())),
                        (key.into(), value),
                    ],
                )
                .unwrap();
                assert_eq!(again.params, nominal.params, "{name}: {key}");
            }
        }
    }
}

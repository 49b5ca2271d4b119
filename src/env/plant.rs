//! The plant of one episode: everything domain randomization can change
//! (`randomize=`, `reset(options={"plant": ...})`), and its dict and vector forms.

use crate::error::{Error, Result};
use crate::flight::LoopVariation;
use crate::keywords::{unknown, ParamValue};
use crate::model::QuadParams;
use crate::physics::PlantEffects;

/// Largest supported transport delay of the action, control steps.
pub const MAX_ACTION_DELAY: usize = 100;

/// Names of the plant vector (`info["plant_vector"]`), in its order, with units:
/// mass kg; ixx, iyy, izz kg m²; arm m; yaw_coeff N·m/N (= m); f_max N;
/// motor_time_constant s; drag N·s/m; body_drag N·s²/m²; rotor_drag s/m;
/// wind_north, wind_east, wind_down m/s (NED); turbulence m/s; sensor_noise a scale
/// (dimensionless); action_delay whole control steps; rate_gain_scale and
/// attitude_gain_scale factors on the inner loops' gains (dimensionless, 1 = nominal);
/// loop_rate the inner loops' rate, Hz; motor_fall_time_constant s (0 = the same as
/// motor_time_constant); motor_noise the relative standard deviation of each rotor's
/// thrust (dimensionless); rate_damping_scale a factor on the rate loop's derivative gains
/// (dimensionless, 1 = nominal, 0 = none); yaw_rate_loop 0 or 1, how the Crazyflie
/// firmware's controller takes the yaw-rate command (0 = its yaw-angle hold, 1 = a rate loop).
pub const PLANT_VECTOR_NAMES: [&str; PLANT_DIM] = [
    "mass",
    "ixx",
    "iyy",
    "izz",
    "arm",
    "yaw_coeff",
    "f_max",
    "motor_time_constant",
    "drag",
    "body_drag",
    "rotor_drag",
    "wind_north",
    "wind_east",
    "wind_down",
    "turbulence",
    "sensor_noise",
    "action_delay",
    "rate_gain_scale",
    "attitude_gain_scale",
    "loop_rate",
    "motor_fall_time_constant",
    "motor_noise",
    "rate_damping_scale",
    "yaw_rate_loop",
];

/// Length of the plant vector.
pub const PLANT_DIM: usize = 24;

/// The keys of [`PLANT_KEYS`] that take a list of 3: each sets the three consecutive
/// entries of the plant vector from the given index of [`PLANT_VECTOR_NAMES`] on
/// (`inertia` = `[Ix, Iy, Iz]`, kg m²; `wind` = `[north, east, down]`, m/s).
pub(crate) const PLANT_LISTS: [(&str, usize); 2] = [("inertia", 1), ("wind", 11)];

/// The indices into the plant vector that the list key `key` sets, if it is one of
/// [`PLANT_LISTS`].
pub(crate) fn list_slots(key: &str) -> Option<std::ops::Range<usize>> {
    PLANT_LISTS
        .iter()
        .find(|(k, _)| *k == key)
        .map(|&(_, first)| first..first + 3)
}

/// Names accepted by [`Plant::with_fixed`]: the vector names plus the lists `inertia`
/// (`[Ix, Iy, Iz]`, kg m²) and `wind` (`[north, east, down]`, m/s), each just before
/// its components.
pub const PLANT_KEYS: [&str; PLANT_VECTOR_NAMES.len() + PLANT_LISTS.len()] = plant_keys();

/// [`PLANT_VECTOR_NAMES`] with each key of [`PLANT_LISTS`] inserted before its first
/// component.
const fn plant_keys() -> [&'static str; PLANT_VECTOR_NAMES.len() + PLANT_LISTS.len()] {
    let mut keys = [""; PLANT_VECTOR_NAMES.len() + PLANT_LISTS.len()];
    let (mut i, mut list) = (0, 0);
    while i < PLANT_VECTOR_NAMES.len() {
        if list < PLANT_LISTS.len() && PLANT_LISTS[list].1 == i {
            keys[i + list] = PLANT_LISTS[list].0;
            list += 1;
        }
        keys[i + list] = PLANT_VECTOR_NAMES[i];
        i += 1;
    }
    assert!(list == PLANT_LISTS.len(), "PLANT_LISTS out of order");
    keys
}

/// The plant one episode flies: physical parameters, effects, sensor noise and delay.
#[derive(Clone, Debug, PartialEq)]
pub struct Plant {
    /// Physical parameters (mass, inertia, arm, yaw coefficient, f_max, ...).
    pub params: QuadParams,
    /// Motor lag, drag, wind and turbulence.
    pub effects: PlantEffects,
    /// Sensor-noise scale (0 = off; 1 = 1 cm, 0.5°, 2 cm/s, 0.02 rad/s).
    pub sensor_noise: f64,
    /// Transport delay of the action, whole control steps.
    pub action_delay: usize,
    /// How the inner loops (`ctbr`, `attitude`) differ from the nominal ones: gain
    /// factors and loop rate (Hz). The loop rate is the nominal loops' own unless varied.
    pub inner_loop: LoopVariation,
}

/// The thesis plant with every effect off (the default of every environment).
impl Default for Plant {
    fn default() -> Self {
        Self {
            params: QuadParams::default(),
            effects: PlantEffects::default(),
            sensor_noise: 0.0,
            action_delay: 0,
            inner_loop: LoopVariation::nominal(DEFAULT_LOOP_RATE),
        }
    }
}

/// Loop rate of the default plant, Hz: the thesis airframe's 4 substeps of 10 ms.
const DEFAULT_LOOP_RATE: f64 = 400.0;

impl Plant {
    /// The plant's values in the order of [`PLANT_VECTOR_NAMES`] (units there).
    pub fn values(&self) -> [f64; PLANT_DIM] {
        let p = &self.params;
        let e = &self.effects;
        [
            p.mass,
            p.inertia[0],
            p.inertia[1],
            p.inertia[2],
            p.arm,
            p.yaw_coeff,
            p.f_max,
            e.motor_time_constant,
            e.drag,
            e.body_drag,
            e.rotor_drag,
            e.wind[0],
            e.wind[1],
            e.wind[2],
            e.turbulence,
            self.sensor_noise,
            self.action_delay as f64,
            self.inner_loop.rate_gain_scale,
            self.inner_loop.attitude_gain_scale,
            self.inner_loop.loop_rate,
            e.motor_fall_time_constant,
            e.motor_noise,
            self.inner_loop.rate_damping_scale,
            self.inner_loop.yaw_rate_loop,
        ]
    }

    /// [`Plant::values`] as float32, for `info["plant_vector"]`.
    pub fn to_vector(&self) -> [f32; PLANT_DIM] {
        self.values().map(|v| v as f32)
    }

    /// Sets one value by its name in [`PLANT_VECTOR_NAMES`] (units there).
    ///
    /// `action_delay` must be a whole number ≥ 0. Other values are checked by
    /// [`Plant::validate`], not here.
    pub fn set(&mut self, name: &str, value: f64) -> Result<()> {
        let p = &mut self.params;
        let e = &mut self.effects;
        match name {
            "mass" => p.mass = value,
            "ixx" => p.inertia[0] = value,
            "iyy" => p.inertia[1] = value,
            "izz" => p.inertia[2] = value,
            "arm" => p.arm = value,
            "yaw_coeff" => p.yaw_coeff = value,
            "f_max" => p.f_max = value,
            "motor_time_constant" => e.motor_time_constant = value,
            "drag" => e.drag = value,
            "body_drag" => e.body_drag = value,
            "rotor_drag" => e.rotor_drag = value,
            "wind_north" => e.wind[0] = value,
            "wind_east" => e.wind[1] = value,
            "wind_down" => e.wind[2] = value,
            "turbulence" => e.turbulence = value,
            "sensor_noise" => self.sensor_noise = value,
            "rate_gain_scale" => self.inner_loop.rate_gain_scale = value,
            "attitude_gain_scale" => self.inner_loop.attitude_gain_scale = value,
            "loop_rate" => self.inner_loop.loop_rate = value,
            "motor_fall_time_constant" => e.motor_fall_time_constant = value,
            "motor_noise" => e.motor_noise = value,
            "rate_damping_scale" => self.inner_loop.rate_damping_scale = value,
            "yaw_rate_loop" => self.inner_loop.yaw_rate_loop = value,
            "action_delay" => {
                if !(value.is_finite() && value >= 0.0 && value.fract() == 0.0) {
                    return Err(Error::InvalidParameter(format!(
                        "action_delay takes a whole number of control steps ≥ 0, got {value}"
                    )));
                }
                self.action_delay = value as usize;
            }
            other => return Err(unknown("plant parameter", other, &PLANT_VECTOR_NAMES)),
        }
        Ok(())
    }

    /// Checks the physical parameters ([`QuadParams::validate`]), the effects
    /// ([`PlantEffects::validate`]), a finite sensor-noise scale ≥ 0, and
    /// `action_delay` ≤ [`MAX_ACTION_DELAY`].
    pub fn validate(&self) -> Result<()> {
        self.params.validate()?;
        self.effects.validate()?;
        self.inner_loop.validate()?;
        if !(self.sensor_noise.is_finite() && self.sensor_noise >= 0.0) {
            return Err(Error::InvalidParameter(format!(
                "sensor_noise must be finite and ≥ 0, got {}",
                self.sensor_noise
            )));
        }
        if self.action_delay > MAX_ACTION_DELAY {
            return Err(Error::InvalidParameter(format!(
                "action_delay = {} steps exceeds the maximum of {MAX_ACTION_DELAY}",
                self.action_delay
            )));
        }
        Ok(())
    }

    /// This plant with some values fixed, for `reset(options={"plant": {...}})`.
    ///
    /// Accepts the names in [`PLANT_KEYS`]: every [`PLANT_VECTOR_NAMES`] entry (a number)
    /// plus `inertia` and `wind` (lists of 3). Entries apply in the given order, so a later
    /// `ixx` overrides an earlier `inertia`. The result is validated as a whole; every
    /// error names the offending key (or, for a whole-plant check, the keys given).
    pub fn with_fixed(&self, fixed: &[(String, ParamValue)]) -> Result<Plant> {
        let mut plant = self.clone();
        for (key, value) in fixed {
            let values: Vec<(&str, f64)> = match (list_slots(key), key.as_str()) {
                (Some(slots), _) => {
                    let v = value.list::<3>(key)?;
                    PLANT_VECTOR_NAMES[slots].iter().copied().zip(v).collect()
                }
                (None, name) if PLANT_VECTOR_NAMES.contains(&name) => {
                    vec![(name, value.number(key)?)]
                }
                (None, other) => return Err(unknown("plant parameter", other, &PLANT_KEYS)),
            };
            for (name, v) in values {
                if !v.is_finite() {
                    return Err(Error::InvalidParameter(format!(
                        "plant {key} must be finite, got {v}"
                    )));
                }
                plant.set(name, v)?;
            }
        }
        plant.validate().map_err(|err| match err {
            Error::InvalidParameter(msg) => {
                let keys: Vec<&str> = fixed.iter().map(|(k, _)| k.as_str()).collect();
                Error::InvalidParameter(format!("plant with fixed {}: {msg}", keys.join(", ")))
            }
            other => other,
        })?;
        Ok(plant)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn nominal() -> Plant {
        Plant::default()
    }

    fn invalid(result: Result<Plant>) -> String {
        match result {
            Err(Error::InvalidParameter(msg)) => msg,
            other => panic!("expected InvalidParameter, got {other:?}"),
        }
    }

    #[test]
    fn plant_keys_are_the_vector_names_with_each_list_before_its_components() {
        assert_eq!(&PLANT_KEYS[..2], ["mass", "inertia"]);
        assert_eq!(&PLANT_KEYS[2..5], &PLANT_VECTOR_NAMES[1..4]);
        assert_eq!(PLANT_KEYS[12], "wind");
        assert_eq!(&PLANT_KEYS[13..16], &PLANT_VECTOR_NAMES[11..14]);
        let names: Vec<&str> = PLANT_KEYS
            .into_iter()
            .filter(|k| list_slots(k).is_none())
            .collect();
        assert_eq!(names, PLANT_VECTOR_NAMES);
        assert_eq!(list_slots("inertia"), Some(1..4));
        assert_eq!(list_slots("wind"), Some(11..14));
        assert_eq!(list_slots("ixx"), None);
    }

    #[test]
    fn set_and_values_round_trip_in_vector_order() {
        let mut plant = nominal();
        for (i, name) in PLANT_VECTOR_NAMES.iter().enumerate() {
            plant.set(name, (i + 1) as f64).unwrap();
        }
        let expected: [f64; PLANT_DIM] = std::array::from_fn(|i| (i + 1) as f64);
        assert_eq!(plant.values(), expected);
        assert_eq!(plant.to_vector(), expected.map(|v| v as f32));
        assert_eq!(plant.params.inertia, [2.0, 3.0, 4.0]);
        assert_eq!(plant.effects.wind, [12.0, 13.0, 14.0]);
        assert_eq!(plant.action_delay, 17);
        // Each name changes exactly its own slot.
        for (i, name) in PLANT_VECTOR_NAMES.iter().enumerate() {
            let mut p = nominal();
            let before = p.values();
            p.set(name, 7.0).unwrap();
            let after = p.values();
            for j in 0..PLANT_DIM {
                let expected = if i == j { 7.0 } else { before[j] };
                assert_eq!(after[j], expected, "set({name}) changed slot {j}");
            }
        }
    }

    #[test]
    fn set_refuses_unknown_names_and_fractional_delay() {
        let mut plant = nominal();
        let msg = match plant.set("weight", 1.0) {
            Err(Error::InvalidParameter(m)) => m,
            other => panic!("{other:?}"),
        };
        assert!(msg.contains("weight") && msg.contains("mass") && msg.contains("action_delay"));
        assert!(plant.set("action_delay", 1.5).is_err());
        assert!(plant.set("action_delay", -1.0).is_err());
        assert_eq!(plant, nominal());
    }

    #[test]
    fn validate_checks_every_part() {
        assert!(nominal().validate().is_ok());
        for (name, value) in [
            ("mass", -1.0),
            ("izz", 1.0),
            ("drag", -0.1),
            ("sensor_noise", f64::NAN),
            ("action_delay", 101.0),
        ] {
            let mut plant = nominal();
            plant.set(name, value).unwrap();
            assert!(plant.validate().is_err(), "{name} = {value} accepted");
        }
        let mut plant = nominal();
        plant.set("action_delay", MAX_ACTION_DELAY as f64).unwrap();
        assert!(plant.validate().is_ok());
    }

    #[test]
    fn with_fixed_applies_values() {
        let fixed = vec![
            ("mass".to_string(), ParamValue::Number(0.6)),
            (
                "inertia".to_string(),
                ParamValue::List(vec![0.007, 0.008, 0.012]),
            ),
            ("wind".to_string(), ParamValue::List(vec![1.0, -2.0, 0.5])),
            ("action_delay".to_string(), ParamValue::Number(3.0)),
            ("drag".to_string(), ParamValue::Number(0.1)),
        ];
        let plant = nominal().with_fixed(&fixed).unwrap();
        assert_eq!(plant.params.mass, 0.6);
        assert_eq!(plant.params.inertia, [0.007, 0.008, 0.012]);
        assert_eq!(plant.effects.wind, [1.0, -2.0, 0.5]);
        assert_eq!(plant.action_delay, 3);
        assert_eq!(plant.effects.drag, 0.1);
        assert_eq!(plant.params.f_max, nominal().params.f_max);
        assert_eq!(nominal().with_fixed(&[]).unwrap(), nominal());
    }

    #[test]
    fn with_fixed_refuses_bad_values_naming_the_key() {
        let cases: Vec<(&str, ParamValue, &str)> = vec![
            ("weight", ParamValue::Number(1.0), "weight"),
            ("mass", ParamValue::Number(-0.1), "mass"),
            ("mass", ParamValue::List(vec![1.0]), "mass"),
            ("inertia", ParamValue::List(vec![0.01, 0.01]), "inertia"),
            (
                "inertia",
                ParamValue::List(vec![0.001, 0.001, 0.01]),
                "inertia",
            ),
            (
                "wind",
                ParamValue::List(vec![f64::INFINITY, 0.0, 0.0]),
                "wind",
            ),
            ("action_delay", ParamValue::Number(0.5), "action_delay"),
            ("action_delay", ParamValue::Number(1000.0), "action_delay"),
            ("f_max", ParamValue::Number(1.0), "f_max"),
            ("sensor_noise", ParamValue::Number(-1.0), "sensor_noise"),
        ];
        for (key, value, named) in cases {
            let msg = invalid(nominal().with_fixed(&[(key.to_string(), value.clone())]));
            assert!(msg.contains(named), "{key} = {value:?}: {msg}");
        }
    }
}

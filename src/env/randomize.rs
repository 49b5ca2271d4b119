//! Domain randomization (`randomize=`): a spread per plant parameter, checked against the
//! nominal plant over the whole box of possible draws, and the seeded draw of one
//! episode's plant.
//!
//! Accepted names are [`PLANT_KEYS`]: every [`PLANT_VECTOR_NAMES`] entry plus
//! - `inertia`: one common factor s on all three moments, I = s · I_nominal, so their
//!   ratios (and the triangle inequality) are kept. A number h draws s = 1 + U(−h, h); a
//!   range `[lo, hi]` is a range of the *dimensionless factor* s, not of kg m².
//! - `wind`: the same spread drawn independently for each of north, east and down.
//!
//! `inertia` cannot be combined with `ixx`/`iyy`/`izz`, nor `wind` with its components.

use rand::Rng;

use crate::error::{Error, Result};
use crate::keywords::{unknown, ParamValue};

use super::plant::{
    list_slots, Plant, MAX_ACTION_DELAY, PLANT_DIM, PLANT_KEYS, PLANT_LISTS, PLANT_VECTOR_NAMES,
};

/// How one parameter is spread around the nominal plant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Spread {
    /// Relative half-width h, 0 ≤ h < 1: value = nominal · (1 + U(−h, h)).
    Relative(f64),
    /// Absolute range `[lo, hi]` in the parameter's unit (see [`PLANT_VECTOR_NAMES`]):
    /// value = U(lo, hi); for `action_delay` a uniform whole number in lo..=hi.
    Range(f64, f64),
}

/// The spreads of a `randomize=` dict, kept in the canonical order of [`PLANT_KEYS`]
/// (independent of the user's dict order), so that a seed always gives the same plant.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Randomization {
    entries: Vec<(&'static str, Spread)>,
}

fn invalid(msg: String) -> Error {
    Error::InvalidParameter(msg)
}

/// Indices into the plant vector that a randomization name drives.
fn slots(name: &str) -> &'static [usize] {
    const ALL: [usize; PLANT_DIM] = {
        let mut all = [0; PLANT_DIM];
        let mut i = 0;
        while i < PLANT_DIM {
            all[i] = i;
            i += 1;
        }
        all
    };
    if let Some(slots) = list_slots(name) {
        return &ALL[slots];
    }
    let i = PLANT_VECTOR_NAMES
        .iter()
        .position(|n| *n == name)
        .unwrap_or(0);
    &ALL[i..i + 1]
}

/// One draw. Degenerate spreads (h = 0, lo == hi) give their value without consuming
/// randomness.
fn sample<R: Rng>(spread: Spread, nominal: f64, rng: &mut R) -> f64 {
    match spread {
        Spread::Relative(0.0) => nominal,
        Spread::Relative(h) => nominal * (1.0 + rng.random_range(-h..=h)),
        Spread::Range(lo, hi) if lo == hi => lo,
        Spread::Range(lo, hi) => rng.random_range(lo..=hi),
    }
}

/// Plant-vector entries drawn as whole numbers, uniformly in lo..=hi: the action delay
/// (control steps) and the firmware's yaw mode (0 or 1).
const WHOLE: [&str; 2] = ["action_delay", "yaw_rate_loop"];

/// The spread `value` of the randomized parameter `name`: a number is a relative
/// half-width h, 0 ≤ h < 1; a list of two numbers an absolute range (see
/// [`Randomization::parse`]).
fn parse_spread(name: &'static str, value: &ParamValue) -> Result<Spread> {
    Ok(match value {
        ParamValue::Number(_) if WHOLE.contains(&name) => {
            return Err(invalid(format!(
                "randomize {name} takes a range [lo, hi] of whole numbers, not a relative \
                 half-width"
            )))
        }
        ParamValue::Number(h) if h.is_finite() && (0.0..1.0).contains(h) => Spread::Relative(*h),
        ParamValue::Number(h) => {
            return Err(invalid(format!(
                "randomize {name}: a relative half-width must satisfy 0 ≤ h < 1, got {h}"
            )))
        }
        ParamValue::List(v) if v.len() == 2 => parse_range(name, v[0], v[1])?,
        ParamValue::List(v) => {
            return Err(invalid(format!(
                "randomize {name} takes a relative half-width (a number) or a range \
                 [lo, hi], got a list of {} numbers",
                v.len()
            )))
        }
        other => {
            return Err(invalid(format!(
                "randomize {name} takes a relative half-width (a number) or a range \
                 [lo, hi], got {}",
                other.kind()
            )))
        }
    })
}

/// The absolute range `[lo, hi]` (in the parameter's unit) of the randomized parameter
/// `name`: finite, lo ≤ hi, and whole control steps for `action_delay`.
fn parse_range(name: &'static str, lo: f64, hi: f64) -> Result<Spread> {
    if !(lo.is_finite() && hi.is_finite() && (hi - lo).is_finite()) {
        return Err(invalid(format!(
            "randomize {name}: range bounds must be finite, got [{lo}, {hi}]"
        )));
    }
    if lo > hi {
        return Err(invalid(format!(
            "randomize {name}: range [{lo}, {hi}] has lo > hi"
        )));
    }
    if WHOLE.contains(&name) && (lo.fract() != 0.0 || hi.fract() != 0.0) {
        return Err(invalid(format!(
            "randomize {name}: range [{lo}, {hi}] must be whole numbers"
        )));
    }
    Ok(Spread::Range(lo, hi))
}

/// Refuses `inertia` or `wind` given together with one of their components in the parsed
/// entries `out` (rank, name, spread).
fn check_overlaps(out: &[(usize, &'static str, Spread)]) -> Result<()> {
    for (group, first) in PLANT_LISTS {
        let members = &PLANT_VECTOR_NAMES[first..first + 3];
        let has = |n: &str| out.iter().any(|e| e.1 == n);
        if let Some(m) = members.iter().find(|m| has(m)).filter(|_| has(group)) {
            return Err(invalid(format!(
                "randomize {group} and {m} are both given: {group} spreads all three \
                 components; give one or the other"
            )));
        }
    }
    Ok(())
}

impl Randomization {
    /// Parses a `randomize=` dict: a number is a relative half-width h with 0 ≤ h < 1; a
    /// list of two finite numbers is an absolute range `[lo, hi]` with lo ≤ hi.
    /// `action_delay` takes only a range of whole control steps. Unknown or repeated
    /// names, overlapping names (`inertia` with `ixx`, `wind` with `wind_east`, ...) and
    /// malformed values are refused with a message naming the parameter.
    pub fn parse(entries: &[(String, ParamValue)]) -> Result<Self> {
        let mut out: Vec<(usize, &'static str, Spread)> = Vec::new();
        for (key, value) in entries {
            let Some(rank) = PLANT_KEYS.iter().position(|k| k == key) else {
                return Err(unknown("randomize parameter", key, &PLANT_KEYS));
            };
            let name = PLANT_KEYS[rank];
            let spread = parse_spread(name, value)?;
            if out.iter().any(|e| e.1 == name) {
                return Err(invalid(format!("randomize {name} is given twice")));
            }
            out.push((rank, name, spread));
        }
        check_overlaps(&out)?;
        out.sort_by_key(|e| e.0);
        Ok(Self {
            entries: out.into_iter().map(|(_, n, s)| (n, s)).collect(),
        })
    }

    /// True when nothing is randomized ([`Randomization::draw`] then returns the nominal).
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// The randomized names, in canonical order.
    pub fn names(&self) -> Vec<&'static str> {
        self.entries.iter().map(|e| e.0).collect()
    }

    /// The spreads, in canonical order.
    pub fn entries(&self) -> &[(&'static str, Spread)] {
        &self.entries
    }

    fn has(&self, names: &[&str]) -> bool {
        self.entries.iter().any(|e| names.contains(&e.0))
    }

    /// Checks the spreads against `nominal` over the whole box of possible draws.
    ///
    /// Refuses: an invalid nominal; a relative spread on a parameter whose nominal is 0;
    /// a box that allows a non-positive mass, inertia, arm, yaw_coeff or f_max, or a
    /// negative time constant, drag, turbulence, noise or delay; an `action_delay` above
    /// [`MAX_ACTION_DELAY`]; inertia that some draw makes non-physical (min Ix + min Iy ≥
    /// max Iz, and cyclic, must hold over the box; when `inertia` is scaled together this
    /// holds iff it holds nominally); and, when mass or f_max is randomized, a draw whose
    /// hover is infeasible: 4 · min f_max ≤ max m · g · `gravity_margin`. The caller passes
    /// e.g. `gravity_margin = 1.2`, i.e. every draw keeps a thrust-to-weight ratio above 1.2.
    pub fn validate(&self, nominal: &Plant, gravity_margin: f64) -> Result<()> {
        nominal.validate().map_err(|e| match e {
            Error::InvalidParameter(m) => invalid(format!("nominal plant: {m}")),
            other => other,
        })?;
        if !(gravity_margin.is_finite() && gravity_margin > 0.0) {
            return Err(invalid(format!(
                "gravity_margin must be positive and finite, got {gravity_margin}"
            )));
        }
        let (lo, hi) = self.draw_box(&nominal.values())?;
        check_box_signs(&lo, &hi)?;
        self.check_hover_and_inertia(nominal, gravity_margin, &lo, &hi)
    }

    /// The box of possible draws, (lowest, highest) of each plant-vector entry (the units
    /// of [`PLANT_VECTOR_NAMES`]) around the nominal plant vector `nom`.
    fn draw_box(&self, nom: &[f64; PLANT_DIM]) -> Result<([f64; PLANT_DIM], [f64; PLANT_DIM])> {
        let nom = *nom;
        let (mut lo, mut hi) = (nom, nom);
        for &(name, spread) in &self.entries {
            if name == "inertia" {
                let (a, b) = inertia_factors(spread)?;
                for i in 1..4 {
                    (lo[i], hi[i]) = (nom[i] * a, nom[i] * b);
                }
                continue;
            }
            for &i in slots(name) {
                (lo[i], hi[i]) = match spread {
                    Spread::Relative(h) if nom[i] == 0.0 => {
                        return Err(invalid(format!(
                            "randomize {name}: a relative spread ±{h} of the nominal {} = 0 \
                             is always 0; use an absolute range [lo, hi]",
                            PLANT_VECTOR_NAMES[i]
                        )))
                    }
                    Spread::Relative(h) => {
                        let (a, b) = (nom[i] * (1.0 - h), nom[i] * (1.0 + h));
                        (a.min(b), a.max(b))
                    }
                    Spread::Range(a, b) => (a, b),
                };
            }
        }
        Ok((lo, hi))
    }

    /// Refuses, when mass or f_max is randomized, a box (`lo`, `hi`) whose heaviest draw
    /// cannot hover on its weakest rotors with `gravity_margin`, and, when a principal
    /// moment is randomized, one where some draw breaks the triangle inequality of inertia.
    fn check_hover_and_inertia(
        &self,
        nominal: &Plant,
        gravity_margin: f64,
        lo: &[f64; PLANT_DIM],
        hi: &[f64; PLANT_DIM],
    ) -> Result<()> {
        let g = nominal.params.gravity;
        if self.has(&["mass", "f_max"]) && 4.0 * lo[6] <= hi[0] * g * gravity_margin {
            return Err(invalid(format!(
                "randomize mass, f_max: hover is infeasible for some draw: 4 · min f_max = {} N \
                 ≤ max mass · g · margin = {} N (margin {gravity_margin})",
                4.0 * lo[6],
                hi[0] * g * gravity_margin
            )));
        }
        if self.has(&["ixx", "iyy", "izz"]) {
            for (a, b, c) in [(1, 2, 3), (2, 3, 1), (3, 1, 2)] {
                if lo[a] + lo[b] < hi[c] * (1.0 - 1e-9) {
                    let n = |i: usize| PLANT_VECTOR_NAMES[i];
                    return Err(invalid(format!(
                        "randomize ixx, iyy, izz: some draw violates the triangle inequality \
                         (no rigid body has it): min {} + min {} = {} < max {} = {}",
                        n(a),
                        n(b),
                        lo[a] + lo[b],
                        n(c),
                        hi[c]
                    )));
                }
            }
        }
        Ok(())
    }

    /// Draws one episode's plant. Assumes [`Randomization::validate`] passed.
    ///
    /// Entries are drawn in canonical order; relative → nominal · (1 + U(−h, h)); range →
    /// U(lo, hi); `action_delay` → a uniform whole number in lo..=hi; `inertia` → one
    /// common factor; `wind` → north, east, down in turn. A degenerate spread (h = 0 or
    /// lo == hi) sets its value and consumes no randomness, so an empty randomization
    /// returns `nominal` exactly and leaves `rng` untouched.
    pub fn draw<R: Rng>(&self, nominal: &Plant, rng: &mut R) -> Plant {
        let mut plant = nominal.clone();
        let nom = nominal.values();
        for &(name, spread) in &self.entries {
            match (name, spread) {
                ("inertia", _) => {
                    let s = sample(spread, 1.0, rng);
                    plant.params.inertia = nominal.params.inertia.map(|i| i * s);
                }
                ("action_delay", Spread::Range(lo, hi)) => {
                    let (lo, hi) = (lo as usize, hi as usize);
                    plant.action_delay = if lo == hi {
                        lo
                    } else {
                        rng.random_range(lo..=hi)
                    };
                }
                ("yaw_rate_loop", Spread::Range(lo, hi)) => {
                    let (lo, hi) = (lo as u32, hi as u32);
                    let mode = if lo == hi {
                        lo
                    } else {
                        rng.random_range(lo..=hi)
                    };
                    plant.inner_loop.yaw_rate_loop = f64::from(mode);
                }
                _ => {
                    for &i in slots(name) {
                        let v = sample(spread, nom[i], rng);
                        plant
                            .set(PLANT_VECTOR_NAMES[i], v)
                            .expect("a plant vector name takes any number");
                    }
                }
            }
        }
        plant
    }
}

/// The dimensionless range (a, b) of the common inertia factor of `spread`; refuses a
/// non-positive a.
fn inertia_factors(spread: Spread) -> Result<(f64, f64)> {
    let (a, b) = match spread {
        Spread::Relative(h) => (1.0 - h, 1.0 + h),
        Spread::Range(a, b) => (a, b),
    };
    if a <= 0.0 {
        return Err(invalid(format!(
            "randomize inertia: the factor range [{a}, {b}] (dimensionless, on all \
                 three moments) allows a non-positive inertia"
        )));
    }
    Ok((a, b))
}

/// Plant-vector entries that must stay positive; of the others, the wind components take
/// any sign and the rest (time constants, drag, turbulence, noise, delay) must be ≥ 0.
const POSITIVE: [&str; 10] = [
    "mass",
    "ixx",
    "iyy",
    "izz",
    "arm",
    "yaw_coeff",
    "f_max",
    "rate_gain_scale",
    "attitude_gain_scale",
    "loop_rate",
];

/// Refuses a box of possible draws (`lo`, `hi`, plant-vector units) that allows a
/// non-positive mass, inertia, arm, yaw_coeff, f_max, inner-loop gain factor or loop rate,
/// a negative time constant, drag, turbulence, noise or delay, or an action delay above
/// [`MAX_ACTION_DELAY`] steps.
fn check_box_signs(lo: &[f64; PLANT_DIM], hi: &[f64; PLANT_DIM]) -> Result<()> {
    for (i, name) in PLANT_VECTOR_NAMES.iter().enumerate() {
        if POSITIVE.contains(name) && lo[i] <= 0.0 {
            return Err(invalid(format!(
                "randomize allows a non-positive {name} (down to {})",
                lo[i]
            )));
        }
        if !name.starts_with("wind_") && lo[i] < 0.0 {
            return Err(invalid(format!(
                "randomize allows a negative {name} (down to {})",
                lo[i]
            )));
        }
    }
    let delay = PLANT_VECTOR_NAMES
        .iter()
        .position(|n| *n == "action_delay")
        .expect("action_delay is a plant parameter");
    if hi[delay] > MAX_ACTION_DELAY as f64 {
        return Err(invalid(format!(
            "randomize action_delay: up to {} steps exceeds the maximum of {MAX_ACTION_DELAY}",
            hi[delay]
        )));
    }
    let yaw = PLANT_VECTOR_NAMES
        .iter()
        .position(|n| *n == "yaw_rate_loop")
        .expect("yaw_rate_loop is a plant parameter");
    if hi[yaw] > 1.0 {
        return Err(invalid(format!(
            "randomize yaw_rate_loop: range up to {} exceeds 1 (it is 0 or 1)",
            hi[yaw]
        )));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngCore, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn nominal() -> Plant {
        Plant::default()
    }

    fn dict(entries: &[(&str, ParamValue)]) -> Vec<(String, ParamValue)> {
        entries
            .iter()
            .map(|(k, v)| (k.to_string(), v.clone()))
            .collect()
    }

    fn num(h: f64) -> ParamValue {
        ParamValue::Number(h)
    }

    fn range(lo: f64, hi: f64) -> ParamValue {
        ParamValue::List(vec![lo, hi])
    }

    /// Every vector parameter randomized; with its expected box.
    fn full() -> (Randomization, [(f64, f64); PLANT_DIM]) {
        let rel = ["mass", "iyy", "arm", "f_max", "rate_gain_scale"];
        let spreads: Vec<(&str, ParamValue)> = vec![
            ("action_delay", range(0.0, 3.0)),
            ("mass", num(0.2)),
            ("ixx", range(0.006, 0.007)),
            ("iyy", num(0.1)),
            ("izz", range(0.011, 0.0118)),
            ("arm", num(0.1)),
            ("yaw_coeff", range(0.008, 0.012)),
            ("f_max", num(0.1)),
            ("motor_time_constant", range(0.0, 0.05)),
            ("drag", range(0.0, 0.2)),
            ("body_drag", range(0.0, 0.05)),
            ("rotor_drag", range(0.0, 0.1)),
            ("wind_north", range(-2.0, 2.0)),
            ("wind_east", range(-1.0, 3.0)),
            ("wind_down", range(-0.5, 0.5)),
            ("turbulence", range(0.0, 1.0)),
            ("sensor_noise", range(0.0, 1.0)),
            ("rate_gain_scale", num(0.3)),
            ("attitude_gain_scale", range(0.7, 1.3)),
            ("loop_rate", range(250.0, 500.0)),
            ("motor_fall_time_constant", range(0.02, 0.08)),
            ("motor_noise", range(0.0, 0.05)),
            ("rate_damping_scale", range(0.0, 1.3)),
            ("yaw_rate_loop", range(0.0, 1.0)),
        ];
        let nom = nominal().values();
        let mut bounds = [(0.0, 0.0); PLANT_DIM];
        for (name, value) in &spreads {
            let i = PLANT_VECTOR_NAMES.iter().position(|n| n == name).unwrap();
            bounds[i] = match value {
                ParamValue::Number(h) if rel.contains(name) => {
                    (nom[i] * (1.0 - h), nom[i] * (1.0 + h))
                }
                ParamValue::List(v) => (v[0], v[1]),
                _ => unreachable!(),
            };
        }
        (Randomization::parse(&dict(&spreads)).unwrap(), bounds)
    }

    fn message(result: Result<()>) -> String {
        match result {
            Err(Error::InvalidParameter(msg)) => msg,
            other => panic!("expected InvalidParameter, got {other:?}"),
        }
    }

    #[test]
    fn draws_stay_within_their_ranges_for_every_parameter() {
        let (r, bounds) = full();
        r.validate(&nominal(), 1.2).unwrap();
        assert_eq!(r.names(), PLANT_VECTOR_NAMES.to_vec());
        let mut seen = [(f64::INFINITY, f64::NEG_INFINITY); PLANT_DIM];
        for seed in 0..500 {
            let plant = r.draw(&nominal(), &mut ChaCha8Rng::seed_from_u64(seed));
            plant.validate().unwrap();
            assert!(matches!(plant.inner_loop.yaw_rate_loop, 0.0 | 1.0));
            for (i, v) in plant.values().into_iter().enumerate() {
                let (lo, hi) = bounds[i];
                assert!(
                    lo <= v && v <= hi,
                    "{} = {v} outside [{lo}, {hi}]",
                    PLANT_VECTOR_NAMES[i]
                );
                seen[i] = (seen[i].0.min(v), seen[i].1.max(v));
            }
        }
        for (i, ((lo, hi), (min, max))) in bounds.iter().zip(seen).enumerate() {
            // Each parameter really varies over (most of) its range.
            assert!(
                max - min > 0.9 * (hi - lo),
                "{} spans only [{min}, {max}]",
                PLANT_VECTOR_NAMES[i]
            );
        }
        assert_eq!(seen[16], (0.0, 3.0), "action_delay reaches both ends");
        assert_eq!(seen[23], (0.0, 1.0), "both yaw modes are drawn");
    }

    #[test]
    fn inertia_scales_together_and_wind_components_are_independent() {
        let r = Randomization::parse(&dict(&[("wind", range(-1.0, 1.0)), ("inertia", num(0.3))]))
            .unwrap();
        r.validate(&nominal(), 1.2).unwrap();
        assert_eq!(r.names(), vec!["inertia", "wind"]);
        let nom = nominal().params.inertia;
        for seed in 0..200 {
            let plant = r.draw(&nominal(), &mut ChaCha8Rng::seed_from_u64(seed));
            let s = plant.params.inertia[0] / nom[0];
            assert!((0.7..=1.3).contains(&s));
            for (i, n) in plant.params.inertia.iter().zip(nom) {
                assert!((i - s * n).abs() < 1e-15);
            }
            let w = plant.effects.wind;
            assert!(w.iter().all(|c| (-1.0..=1.0).contains(c)));
            assert!(w[0] != w[1] && w[1] != w[2]);
        }
        // A factor range on inertia is dimensionless.
        let r = Randomization::parse(&dict(&[("inertia", range(2.0, 2.0))])).unwrap();
        let plant = r.draw(&nominal(), &mut ChaCha8Rng::seed_from_u64(0));
        assert_eq!(plant.params.inertia, nom.map(|i| 2.0 * i));
    }

    #[test]
    fn same_seed_same_plant_different_seeds_differ_any_dict_order() {
        let (r, _) = full();
        let draw =
            |r: &Randomization, seed| r.draw(&nominal(), &mut ChaCha8Rng::seed_from_u64(seed));
        assert_eq!(draw(&r, 7), draw(&r, 7));
        assert_ne!(draw(&r, 7), draw(&r, 8));
        let a =
            Randomization::parse(&dict(&[("mass", num(0.1)), ("drag", range(0.0, 1.0))])).unwrap();
        let b =
            Randomization::parse(&dict(&[("drag", range(0.0, 1.0)), ("mass", num(0.1))])).unwrap();
        assert_eq!(a, b);
        assert_eq!(draw(&a, 3), draw(&b, 3));
    }

    #[test]
    fn relative_mass_spread_is_uniform_around_nominal() {
        let r = Randomization::parse(&dict(&[("mass", num(0.2))])).unwrap();
        let m0 = nominal().params.mass;
        let mut rng = ChaCha8Rng::seed_from_u64(42);
        let n = 10_000;
        let masses: Vec<f64> = (0..n)
            .map(|_| r.draw(&nominal(), &mut rng).params.mass)
            .collect();
        let mean = masses.iter().sum::<f64>() / n as f64;
        let var = masses.iter().map(|m| (m - mean).powi(2)).sum::<f64>() / n as f64;
        let (min, max) = masses
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(a, b), &m| (a.min(m), b.max(m)));
        assert!((mean / m0 - 1.0).abs() < 0.005, "mean {mean}");
        // Uniform on ±h: variance (h m0)² / 3.
        assert!(
            (var / ((0.2 * m0).powi(2) / 3.0) - 1.0).abs() < 0.05,
            "variance {var}"
        );
        assert!(min >= 0.8 * m0 && min < 0.802 * m0, "min {min}");
        assert!(max <= 1.2 * m0 && max > 1.198 * m0, "max {max}");
        let mut bins = [0usize; 10];
        for m in &masses {
            bins[(((m / m0 - 0.8) / 0.04) as usize).min(9)] += 1;
        }
        assert!(bins.iter().all(|&b| (850..1150).contains(&b)), "{bins:?}");
    }

    #[test]
    fn empty_and_degenerate_randomizations_consume_no_randomness() {
        let fresh = || ChaCha8Rng::seed_from_u64(5);
        let empty = Randomization::parse(&[]).unwrap();
        assert!(empty.is_empty());
        empty.validate(&nominal(), 1.2).unwrap();
        let mut rng = fresh();
        assert_eq!(empty.draw(&nominal(), &mut rng), nominal());
        assert_eq!(rng.next_u64(), fresh().next_u64());
        let fixed =
            Randomization::parse(&dict(&[("mass", num(0.0)), ("drag", range(0.1, 0.1))])).unwrap();
        assert!(!fixed.is_empty());
        let mut rng = fresh();
        let plant = fixed.draw(&nominal(), &mut rng);
        assert_eq!(
            (plant.params.mass, plant.effects.drag),
            (nominal().params.mass, 0.1)
        );
        assert_eq!(rng.next_u64(), fresh().next_u64());
        // A real spread does consume randomness.
        let mut rng = fresh();
        Randomization::parse(&dict(&[("mass", num(0.1))]))
            .unwrap()
            .draw(&nominal(), &mut rng);
        assert_ne!(rng.next_u64(), fresh().next_u64());
    }

    #[test]
    fn bad_inputs_are_refused_naming_the_parameter() {
        let parse_errors: Vec<(ParamValue, &str, &str)> = vec![
            (num(0.1), "weight", "weight"),
            (num(1.0), "mass", "mass"),
            (num(-0.1), "mass", "mass"),
            (num(f64::NAN), "arm", "arm"),
            (range(0.6, 0.4), "mass", "mass"),
            (range(0.0, f64::INFINITY), "drag", "drag"),
            (ParamValue::List(vec![0.1, 0.2, 0.3]), "drag", "drag"),
            (num(0.1), "action_delay", "action_delay"),
            (range(0.5, 2.0), "action_delay", "action_delay"),
            (num(0.5), "yaw_rate_loop", "yaw_rate_loop"),
            (range(0.0, 0.5), "yaw_rate_loop", "yaw_rate_loop"),
        ];
        for (value, key, named) in parse_errors {
            let msg = message(Randomization::parse(&dict(&[(key, value.clone())])).map(|_| ()));
            assert!(msg.contains(named), "{key} = {value:?}: {msg}");
        }
        for (entries, named) in [
            (dict(&[("mass", num(0.1)), ("mass", num(0.2))]), "mass"),
            (dict(&[("inertia", num(0.1)), ("izz", num(0.2))]), "izz"),
            (
                dict(&[("wind_east", range(0.0, 1.0)), ("wind", range(0.0, 1.0))]),
                "wind_east",
            ),
        ] {
            let msg = message(Randomization::parse(&entries).map(|_| ()));
            assert!(msg.contains(named), "{msg}");
        }
        let validate_errors: Vec<(&str, ParamValue, &[&str])> = vec![
            ("izz", range(0.012, 0.02), &["izz", "triangle"]),
            ("ixx", num(0.5), &["ixx", "triangle"]),
            ("mass", range(0.4, 1.2), &["mass", "f_max", "hover"]),
            ("f_max", num(0.5), &["f_max", "hover"]),
            ("drag", num(0.2), &["drag", "absolute range"]),
            ("wind", num(0.2), &["wind", "absolute range"]),
            ("mass", range(-0.1, 0.5), &["mass", "non-positive"]),
            ("inertia", range(0.0, 1.0), &["inertia", "non-positive"]),
            ("yaw_coeff", range(0.0, 0.01), &["yaw_coeff"]),
            ("drag", range(-0.1, 0.1), &["drag", "negative"]),
            ("sensor_noise", range(-1.0, 1.0), &["sensor_noise"]),
            (
                "motor_fall_time_constant",
                range(-0.01, 0.05),
                &["motor_fall_time_constant", "negative"],
            ),
            ("action_delay", range(0.0, 101.0), &["action_delay"]),
            ("action_delay", range(-1.0, 2.0), &["action_delay"]),
            ("yaw_rate_loop", range(0.0, 2.0), &["yaw_rate_loop"]),
        ];
        for (key, value, named) in validate_errors {
            let r = Randomization::parse(&dict(&[(key, value.clone())])).unwrap();
            let msg = message(r.validate(&nominal(), 1.2));
            assert!(
                named.iter().all(|n| msg.contains(n)),
                "{key} = {value:?}: {msg}"
            );
        }
        // Scaled together, inertia keeps the nominal's (valid) triangle inequality.
        let r = Randomization::parse(&dict(&[("inertia", num(0.5))])).unwrap();
        r.validate(&nominal(), 1.2).unwrap();
        // The margin matters: thrust-to-weight of the thesis plant is 2.1.
        let r = Randomization::parse(&dict(&[("mass", num(0.1))])).unwrap();
        r.validate(&nominal(), 1.2).unwrap();
        assert!(message(r.validate(&nominal(), 2.0)).contains("hover"));
    }
}

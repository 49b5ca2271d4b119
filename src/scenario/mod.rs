//! Reference trajectories: the four thesis scenarios of DESIGN §3, a seeded random smooth
//! reference, and the Hover set-point task.
//!
//! All positions are NED world coordinates in metres (altitude is −z); velocities in m/s,
//! accelerations in m/s². The reference yaw is 0 throughout. Times are in seconds from the
//! episode start. Every scenario starts at p0 = (0, 0, −1) ([`start_position`]); the curved
//! ones (and `random`) start at rest through the time warp of [`time_warp`]. Beyond its
//! duration every scenario holds its final point at rest.
//!
//! Build one by name with [`make`] or [`from_name`], or use the types directly.

mod helix;
mod hover;
mod lines;
mod random;
mod smooth;
mod spiral;
#[cfg(test)]
mod testutil;
mod trig;
mod warp;

pub use helix::Helix;
pub use hover::{sample_hover, HoverTask};
pub use lines::{Lines, LINES_WAYPOINTS};
pub use random::{RandomLimits, RandomSmooth};
pub use smooth::Smooth;
pub use spiral::Spiral;
pub use warp::{time_warp, WARP_TAU};

use crate::error::{Error, Result};
use nalgebra::Vector3;
use std::fmt;
use std::str::FromStr;

/// The common start position p0 = (0, 0, −1) of every tracking scenario, NED, m
/// (1 m altitude).
pub fn start_position() -> Vector3<f64> {
    Vector3::new(0.0, 0.0, -1.0)
}

/// One sample of a reference trajectory at a given time, NED world frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RefPoint {
    /// Reference position, m.
    pub position: Vector3<f64>,
    /// Reference velocity, m/s (time derivative of `position`).
    pub velocity: Vector3<f64>,
    /// Reference acceleration, m/s² (time derivative of `velocity`).
    pub acceleration: Vector3<f64>,
}

impl RefPoint {
    /// A reference at rest at `position`.
    pub fn at_rest(position: Vector3<f64>) -> Self {
        Self {
            position,
            velocity: Vector3::zeros(),
            acceleration: Vector3::zeros(),
        }
    }
}

/// `at(t)` up to `duration` (s); beyond it, the final point at rest.
pub(crate) fn held_after(duration: f64, t: f64, at: impl Fn(f64) -> RefPoint) -> RefPoint {
    if t > duration {
        RefPoint::at_rest(at(duration).position)
    } else {
        at(t)
    }
}

/// Implements [`Scenario`] for a unit struct with a `DURATION` constant and an
/// `at(t) -> RefPoint` function, holding the final point after the end.
macro_rules! analytic_scenario {
    ($ty:ty, $name:literal) => {
        impl $crate::scenario::Scenario for $ty {
            fn name(&self) -> &str {
                $name
            }
            fn duration(&self) -> f64 {
                Self::DURATION
            }
            fn reference(&self, t: f64) -> $crate::scenario::RefPoint {
                $crate::scenario::held_after(Self::DURATION, t, Self::at)
            }
        }
    };
}
pub(crate) use analytic_scenario;

/// A reference trajectory p(t) with analytic derivatives.
///
/// Implementations are cheap to evaluate (no allocation) and defined for every t ≥ 0;
/// beyond [`Scenario::duration`] they hold a value that keeps the derivatives consistent.
pub trait Scenario: Send + Sync {
    /// The scenario's name, e.g. `"helix"`.
    fn name(&self) -> &str;
    /// Length of the scenario, s. An episode is truncated at this time.
    fn duration(&self) -> f64;
    /// Reference position, velocity and acceleration at time `t` (s, from the episode start).
    fn reference(&self, t: f64) -> RefPoint;
    /// Reference position at time `t` (s), NED m: `reference(t).position`, which a
    /// scenario may compute more cheaply (the observation's preview needs only this).
    fn position(&self, t: f64) -> Vector3<f64> {
        self.reference(t).position
    }
    /// Reference positions at each of `times` (s) into `out` (NED m, one per time), each
    /// equal to [`Scenario::position`] bit for bit. The observation asks for its preview
    /// points in one call so that a scenario can evaluate them together.
    fn positions(&self, times: &[f64], out: &mut [Vector3<f64>]) {
        debug_assert_eq!(times.len(), out.len());
        for (p, &t) in out.iter_mut().zip(times) {
            *p = self.position(t);
        }
    }
}

/// The tracking scenarios by name: the four thesis scenarios of DESIGN §3 and `random`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ScenarioName {
    /// [`Smooth`], 10 s.
    Smooth,
    /// [`Helix`], 10 s.
    Helix,
    /// [`Lines`], 20 s.
    Lines,
    /// [`Spiral`], 20 s.
    Spiral,
    /// [`RandomSmooth`], 10 s, drawn from a seeded generator.
    Random,
}

impl ScenarioName {
    /// The four thesis scenarios, in the order of DESIGN §3.
    pub const ALL_THESIS: [ScenarioName; 4] = [
        ScenarioName::Smooth,
        ScenarioName::Helix,
        ScenarioName::Lines,
        ScenarioName::Spiral,
    ];
    /// Every tracking scenario: the thesis four, then `random`.
    pub const ALL: [ScenarioName; 5] = [
        ScenarioName::Smooth,
        ScenarioName::Helix,
        ScenarioName::Lines,
        ScenarioName::Spiral,
        ScenarioName::Random,
    ];

    /// The lowercase name, e.g. `"helix"`; what [`Scenario::name`] returns and what
    /// [`FromStr`] accepts.
    pub const fn as_str(self) -> &'static str {
        match self {
            ScenarioName::Smooth => "smooth",
            ScenarioName::Helix => "helix",
            ScenarioName::Lines => "lines",
            ScenarioName::Spiral => "spiral",
            ScenarioName::Random => "random",
        }
    }
}

/// The names of `scenarios`, in their order (for the name lists below).
const fn scenario_names<const N: usize>(scenarios: [ScenarioName; N]) -> [&'static str; N] {
    let mut names = [""; N];
    let mut i = 0;
    while i < N {
        names[i] = scenarios[i].as_str();
        i += 1;
    }
    names
}

/// Every tracking scenario's name ([`ScenarioName::ALL`]): what `rotorgym/Track-v0` takes.
pub const SCENARIO_NAMES: [&str; ScenarioName::ALL.len()] = scenario_names(ScenarioName::ALL);

/// The thesis scenarios' names ([`ScenarioName::ALL_THESIS`]), in the order of DESIGN §3.
pub const THESIS_SCENARIO_NAMES: [&str; ScenarioName::ALL_THESIS.len()] =
    scenario_names(ScenarioName::ALL_THESIS);

impl fmt::Display for ScenarioName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl FromStr for ScenarioName {
    type Err = Error;

    /// Parses an exact lowercase name; anything else is [`Error::UnknownScenario`].
    fn from_str(s: &str) -> Result<Self> {
        ScenarioName::ALL
            .into_iter()
            .find(|n| n.as_str() == s)
            .ok_or_else(|| Error::UnknownScenario(s.to_string()))
    }
}

/// Builds the named scenario. `rng` is drawn from only for [`ScenarioName::Random`].
pub fn make(name: ScenarioName, rng: &mut impl rand::Rng) -> Box<dyn Scenario> {
    make_within(name, rng, &RandomLimits::default())
}

/// [`make`], with a `random` reference drawn within `limits` (the thesis scenarios ignore
/// them).
pub fn make_within(
    name: ScenarioName,
    rng: &mut impl rand::Rng,
    limits: &RandomLimits,
) -> Box<dyn Scenario> {
    match name {
        ScenarioName::Smooth => Box::new(Smooth),
        ScenarioName::Helix => Box::new(Helix),
        ScenarioName::Lines => Box::new(Lines),
        ScenarioName::Spiral => Box::new(Spiral),
        ScenarioName::Random => Box::new(RandomSmooth::within(rng, limits)),
    }
}

/// Parses `name` and builds the scenario, see [`make`]; an unknown name is
/// [`Error::UnknownScenario`].
pub fn from_name(name: &str, rng: &mut impl rand::Rng) -> Result<Box<dyn Scenario>> {
    Ok(make(name.parse()?, rng))
}

/// The reference of the thesis scenario `name` (NED world frame) at each of `times` (s from
/// the scenario's start), and the scenario's duration (s); after the duration the final
/// point is held at rest, as in the env.
///
/// `random` is refused: its reference is drawn per episode (read it from the env's
/// `info["reference"]`). An unknown name is [`Error::UnknownScenario`]; a negative or
/// non-finite time is [`Error::InvalidParameter`].
pub fn thesis_reference(name: &str, times: &[f64]) -> Result<(Vec<RefPoint>, f64)> {
    let parsed: ScenarioName = name.parse()?;
    if parsed == ScenarioName::Random {
        return Err(Error::InvalidParameter(
            "the random scenario's reference is drawn per episode; sample a thesis scenario \
             (smooth, helix, lines, spiral) or read an episode's info[\"reference\"]"
                .into(),
        ));
    }
    if let Some(t) = times.iter().find(|t| !(t.is_finite() && **t >= 0.0)) {
        return Err(Error::InvalidParameter(format!(
            "reference times must be finite and ≥ 0 s, got {t}"
        )));
    }
    // The thesis scenarios draw nothing from the generator.
    let mut unused = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(0);
    let scenario = make(parsed, &mut unused);
    let points = times.iter().map(|&t| scenario.reference(t)).collect();
    Ok((points, scenario.duration()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn names_round_trip_and_match_the_built_scenario() {
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        for n in ScenarioName::ALL {
            assert_eq!(n.as_str().parse::<ScenarioName>(), Ok(n));
            assert_eq!(n.to_string(), n.as_str());
            assert_eq!(make(n, &mut rng).name(), n.as_str());
        }
        let want = ["smooth", "helix", "lines", "spiral"];
        let got: Vec<_> = ScenarioName::ALL_THESIS
            .iter()
            .map(|n| n.as_str())
            .collect();
        assert_eq!(got, want);
    }

    #[test]
    fn durations_are_10_10_20_20_and_10() {
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        let got: Vec<f64> = ScenarioName::ALL
            .iter()
            .map(|&n| make(n, &mut rng).duration())
            .collect();
        assert_eq!(got, [10.0, 10.0, 20.0, 20.0, 10.0]);
    }

    #[test]
    fn every_scenario_starts_at_p0_and_curved_ones_at_rest() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        for n in ScenarioName::ALL {
            let sc = make(n, &mut rng);
            let r = sc.reference(0.0);
            assert!(
                (r.position - Vector3::new(0.0, 0.0, -1.0)).norm() < 1e-12,
                "{n}"
            );
            if n != ScenarioName::Lines {
                assert!(r.velocity.norm() < 1e-12, "{n}");
            }
        }
    }

    #[test]
    fn unknown_name_is_refused_with_the_valid_names() {
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        let err = "bogus".parse::<ScenarioName>().unwrap_err();
        assert_eq!(err, Error::UnknownScenario("bogus".into()));
        let msg = err.to_string();
        assert!(msg.contains("bogus"), "{msg}");
        for n in ScenarioName::ALL {
            assert!(msg.contains(n.as_str()), "{msg} does not name {n}");
        }
        assert!(from_name("Helix ", &mut rng).is_err());
        assert!(from_name("", &mut rng).is_err());
        assert_eq!(
            from_name("spiral", &mut rng).map(|s| s.duration()),
            Ok(20.0)
        );
    }

    #[test]
    fn only_random_draws_from_the_rng() {
        let mut a = ChaCha8Rng::seed_from_u64(5);
        let b = ChaCha8Rng::seed_from_u64(5);
        for n in ScenarioName::ALL_THESIS {
            make(n, &mut a);
        }
        assert_eq!(a, b);
    }
}

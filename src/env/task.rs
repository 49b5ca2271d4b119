//! What the quadrotor is asked to do ([`Task`]), and the drawing of a task's reference and
//! start.

use rand_chacha::ChaCha8Rng;

use crate::error::Result;
use crate::model::state::{idx, State};
use crate::scenario::{
    self, sample_hover, HoverTask, RandomLimits, Scenario, ScenarioName, SCENARIO_NAMES,
};

/// The hover task's name, beside the scenario names a tracking task takes.
pub const HOVER: &str = "hover";

/// Every task name [`Task::parse`] accepts: the scenario names ([`SCENARIO_NAMES`]), then
/// [`HOVER`].
pub const TASK_NAMES: [&str; SCENARIO_NAMES.len() + 1] = {
    let mut names = [HOVER; SCENARIO_NAMES.len() + 1];
    let mut i = 0;
    while i < SCENARIO_NAMES.len() {
        names[i] = SCENARIO_NAMES[i];
        i += 1;
    }
    names
};

/// What the quadrotor is asked to do.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Task {
    /// Track a scenario's reference trajectory from its start; truncated at its end.
    Track(ScenarioName),
    /// Reach and hold a random set point from a random start; truncated after 5 s.
    Hover,
}

impl Task {
    /// Parses [`HOVER`] or a scenario name.
    pub fn parse(name: &str) -> Result<Self> {
        if name == HOVER {
            Ok(Self::Hover)
        } else {
            Ok(Self::Track(name.parse()?))
        }
    }

    /// The name [`Task::parse`] takes: [`HOVER`] or the scenario's.
    pub fn as_str(&self) -> &'static str {
        match self {
            Task::Track(name) => name.as_str(),
            Task::Hover => HOVER,
        }
    }

    /// How long an episode of the task lasts, s: the duration of every reference
    /// [`Task::draw`] can draw (each scenario's is a constant).
    pub fn duration(&self) -> f64 {
        match self {
            Task::Track(ScenarioName::Smooth) => scenario::Smooth::DURATION,
            Task::Track(ScenarioName::Helix) => scenario::Helix::DURATION,
            Task::Track(ScenarioName::Lines) => scenario::Lines::DURATION,
            Task::Track(ScenarioName::Spiral) => scenario::Spiral::DURATION,
            Task::Track(ScenarioName::Random) => scenario::RandomSmooth::DURATION,
            Task::Hover => HoverTask::DURATION,
        }
    }

    /// The task's reference and start drawn from `rng` (a `random` reference within
    /// `limits`).
    pub(crate) fn draw(
        &self,
        limits: &RandomLimits,
        rng: &mut ChaCha8Rng,
    ) -> (Box<dyn Scenario>, State) {
        match self {
            Task::Track(name) => {
                let r = scenario::make_within(*name, rng, limits);
                let mut s = State::zeros();
                s.fixed_rows_mut::<3>(idx::X)
                    .copy_from(&r.reference(0.0).position);
                (r, s)
            }
            Task::Hover => {
                let (task, start) = sample_hover(rng);
                (Box::new(task), start)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn every_task_name_parses_back_and_lasts_as_long_as_its_drawn_reference() {
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        for name in TASK_NAMES {
            let task = Task::parse(name).unwrap();
            assert_eq!(task.as_str(), name);
            let (reference, _) = task.draw(&RandomLimits::default(), &mut rng);
            assert_eq!(
                task.duration().to_bits(),
                reference.duration().to_bits(),
                "{name}"
            );
        }
        assert_eq!(TASK_NAMES.last(), Some(&HOVER));
        assert!(Task::parse("Hover").is_err());
    }
}

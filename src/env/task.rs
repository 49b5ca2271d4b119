//! What the quadrotor is asked to do ([`Task`]), and the drawing of a task's reference and
//! start.

use rand_chacha::ChaCha8Rng;

use crate::error::Result;
use crate::model::state::{idx, State};
use crate::scenario::{self, sample_hover, RandomLimits, Scenario, ScenarioName};

/// What the quadrotor is asked to do.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Task {
    /// Track a scenario's reference trajectory from its start; truncated at its end.
    Track(ScenarioName),
    /// Reach and hold a random set point from a random start; truncated after 5 s.
    Hover,
}

impl Task {
    /// Parses `"hover"` or a scenario name.
    pub fn parse(name: &str) -> Result<Self> {
        if name == "hover" {
            Ok(Self::Hover)
        } else {
            Ok(Self::Track(name.parse()?))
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

//! The reward: documented terms, each returned separately.
//!
//! Per step, with e_p the position error (m), e_v the world velocity error (m/s), ω the body
//! rates (rad/s), c the cosine of the tilt (R_b^I(3,3)) and a, a⁻ this and the previous
//! normalized action:
//!
//! | term | value | range |
//! |---|---|---|
//! | `alive` | +0.5 | 0.5 |
//! | `position` | exp(−‖e_p‖ / 0.5 m) | (0, 1] |
//! | `velocity` | −0.1 tanh(‖e_v‖ / 2 m/s) | (−0.1, 0] |
//! | `attitude` | −0.1 (1 − c) / 2 | [−0.1, 0] |
//! | `rates` | −0.1 tanh(‖ω‖ / 5 rad/s) | (−0.1, 0] |
//! | `action` | −0.05 ‖a − a⁻‖² / 16 | [−0.05, 0] |
//! | `crash` | −50 on the step that terminates, else 0 | |
//!
//! Every flying step earns at least 0.15, so crashing early never pays better than flying
//! on; a crash also costs 50.

use nalgebra::Vector3;

/// Weights of the reward terms (see the module docs for the formulas).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RewardWeights {
    /// Constant reward per flying step.
    pub alive: f64,
    /// Weight of the position-tracking term.
    pub position: f64,
    /// Length scale of the position term, m.
    pub position_scale: f64,
    /// Weight of the velocity-error penalty.
    pub velocity: f64,
    /// Weight of the tilt penalty.
    pub attitude: f64,
    /// Weight of the body-rate penalty.
    pub rates: f64,
    /// Weight of the action-change penalty.
    pub action: f64,
    /// Penalty on termination (crash or leaving the flight volume), positive number.
    pub crash: f64,
}

impl Default for RewardWeights {
    fn default() -> Self {
        Self {
            alive: 0.5,
            position: 1.0,
            position_scale: 0.5,
            velocity: 0.1,
            attitude: 0.1,
            rates: 0.1,
            action: 0.05,
            crash: 50.0,
        }
    }
}

/// The reward of one step, term by term.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RewardTerms {
    /// `alive` term.
    pub alive: f64,
    /// `position` term.
    pub position: f64,
    /// `velocity` term.
    pub velocity: f64,
    /// `attitude` term.
    pub attitude: f64,
    /// `rates` term.
    pub rates: f64,
    /// `action` term.
    pub action: f64,
    /// `crash` term.
    pub crash: f64,
}

impl RewardTerms {
    /// Names of the terms, in the order of [`RewardTerms::values`].
    pub const NAMES: [&'static str; 7] = [
        "alive", "position", "velocity", "attitude", "rates", "action", "crash",
    ];

    /// Term values in the order of [`RewardTerms::NAMES`].
    pub fn values(&self) -> [f64; 7] {
        [
            self.alive,
            self.position,
            self.velocity,
            self.attitude,
            self.rates,
            self.action,
            self.crash,
        ]
    }

    /// The total reward.
    pub fn total(&self) -> f64 {
        self.values().iter().sum()
    }
}

/// Inputs of the reward for one step.
pub struct RewardInputs<'a> {
    /// Position error, world NED, m.
    pub position_error: Vector3<f64>,
    /// Velocity error, world NED, m/s.
    pub velocity_error: Vector3<f64>,
    /// Body rates, rad/s.
    pub rates: Vector3<f64>,
    /// Cosine of the tilt angle (R_b^I(3,3)).
    pub cos_tilt: f64,
    /// This step's normalized action.
    pub action: &'a [f32; 4],
    /// The previous normalized action.
    pub previous_action: &'a [f32; 4],
    /// Whether this step terminated the episode.
    pub terminated: bool,
}

impl RewardWeights {
    /// Evaluates every term.
    pub fn evaluate(&self, x: &RewardInputs) -> RewardTerms {
        let change: f64 = x
            .action
            .iter()
            .zip(x.previous_action)
            .map(|(a, b)| f64::from(a - b).powi(2))
            .sum();
        RewardTerms {
            alive: self.alive,
            position: self.position * (-x.position_error.norm() / self.position_scale).exp(),
            velocity: -self.velocity * (x.velocity_error.norm() / 2.0).tanh(),
            attitude: -self.attitude * (1.0 - x.cos_tilt) / 2.0,
            rates: -self.rates * (x.rates.norm() / 5.0).tanh(),
            action: -self.action * change / 16.0,
            crash: if x.terminated { -self.crash } else { 0.0 },
        }
    }

    /// Refuses negative or non-finite weights and a non-positive length scale.
    pub fn validate(&self) -> crate::Result<()> {
        let all = [
            ("alive", self.alive),
            ("position", self.position),
            ("velocity", self.velocity),
            ("attitude", self.attitude),
            ("rates", self.rates),
            ("action", self.action),
            ("crash", self.crash),
        ];
        for (name, w) in all {
            if !w.is_finite() || w < 0.0 {
                return Err(crate::Error::InvalidParameter(format!(
                    "reward weight {name} must be finite and ≥ 0, got {w}"
                )));
            }
        }
        if !(self.position_scale.is_finite() && self.position_scale > 0.0) {
            return Err(crate::Error::InvalidParameter(format!(
                "reward position_scale must be positive, got {}",
                self.position_scale
            )));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_flying_step_earns_at_least_0_15_and_a_termination_costs_50() {
        let w = RewardWeights::default();
        let worst_action = [1.0f32; 4];
        let previous = [-1.0f32; 4];
        let inputs = |e: f64, terminated: bool| RewardInputs {
            position_error: Vector3::new(e, -e, e),
            velocity_error: Vector3::new(1e3, 1e3, 1e3),
            rates: Vector3::new(1e3, -1e3, 1e3),
            cos_tilt: -1.0,
            action: &worst_action,
            previous_action: &previous,
            terminated,
        };
        for e in [0.0, 0.5, 3.0, 1e6] {
            let flying = w.evaluate(&inputs(e, false)).total();
            assert!(flying >= 0.15 - 1e-12, "error {e}: {flying}");
            let crashed = w.evaluate(&inputs(e, true)).total();
            assert!((flying - crashed - 50.0).abs() < 1e-9);
        }
        // Perfect tracking at rest earns alive + position = 1.5.
        let calm = RewardInputs {
            position_error: Vector3::zeros(),
            velocity_error: Vector3::zeros(),
            rates: Vector3::zeros(),
            cos_tilt: 1.0,
            action: &[0.0; 4],
            previous_action: &[0.0; 4],
            terminated: false,
        };
        assert!((w.evaluate(&calm).total() - 1.5).abs() < 1e-12);
    }
}

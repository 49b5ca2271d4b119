//! Rollouts of different lengths stacked over the episodes: row-major (episodes, steps)
//! and (episodes, steps, width) arrays, NaN after each episode's end, for callers that want
//! one array per quantity (the Python `rollout_batch`).

use super::RolloutData;

/// Per-step values of every rollout, each a row-major array over (episode, step[, column]);
/// `steps` is the longest episode's length and the rows after an episode's end are NaN.
#[derive(Clone, Debug, PartialEq)]
pub struct StackedRollouts {
    /// Number of episodes.
    pub episodes: usize,
    /// Steps of the longest episode.
    pub steps: usize,
    /// Times t_k, s: (episodes, steps).
    pub t: Vec<f64>,
    /// True states: (episodes, steps, 12).
    pub state: Vec<f64>,
    /// Reference positions, NED, m: (episodes, steps, 3).
    pub reference: Vec<f64>,
    /// Applied rotor thrusts, N: (episodes, steps, 4).
    pub thrust: Vec<f64>,
    /// Step rewards: (episodes, steps).
    pub reward: Vec<f64>,
    /// Controller solve times, s: (episodes, steps).
    pub solve_time: Vec<f64>,
}

impl StackedRollouts {
    /// Width of a row of [`StackedRollouts::state`].
    pub const STATE_WIDTH: usize = 12;
    /// Width of a row of [`StackedRollouts::reference`].
    pub const REFERENCE_WIDTH: usize = 3;
    /// Width of a row of [`StackedRollouts::thrust`].
    pub const THRUST_WIDTH: usize = 4;

    /// The rollouts `runs` stacked, in their order.
    pub fn new(runs: &[RolloutData]) -> Self {
        let episodes = runs.len();
        let steps = runs.iter().map(|r| r.t.len()).max().unwrap_or(0);
        let nan = |width: usize| vec![f64::NAN; episodes * steps * width];
        let mut out = Self {
            episodes,
            steps,
            t: nan(1),
            state: nan(Self::STATE_WIDTH),
            reference: nan(Self::REFERENCE_WIDTH),
            thrust: nan(Self::THRUST_WIDTH),
            reward: nan(1),
            solve_time: nan(1),
        };
        for (j, run) in runs.iter().enumerate() {
            for k in 0..run.t.len() {
                let row = j * steps + k;
                let put = |array: &mut Vec<f64>, values: &[f64]| {
                    let w = values.len();
                    array[row * w..(row + 1) * w].copy_from_slice(values);
                };
                put(&mut out.state, run.state[k].as_slice());
                put(&mut out.reference, run.reference[k].as_slice());
                put(&mut out.thrust, run.thrust[k].as_slice());
                out.t[row] = run.t[k];
                out.reward[row] = run.reward[k];
                out.solve_time[row] = run.solve_time[k];
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{State, Thrust};
    use nalgebra::Vector3;

    fn run(steps: usize, offset: f64) -> RolloutData {
        let k = |i: usize| i as f64 + offset;
        RolloutData {
            t: (0..steps).map(k).collect(),
            state: (0..steps).map(|i| State::from_element(k(i))).collect(),
            reference: (0..steps).map(|i| Vector3::from_element(-k(i))).collect(),
            thrust: (0..steps)
                .map(|i| Thrust::from_element(2.0 * k(i)))
                .collect(),
            reward: (0..steps).map(|i| 3.0 * k(i)).collect(),
            solve_time: (0..steps).map(|i| 4.0 * k(i)).collect(),
            ..RolloutData::default()
        }
    }

    #[test]
    fn shorter_episodes_are_padded_with_nan_and_rows_keep_their_values() {
        let s = StackedRollouts::new(&[run(3, 0.0), run(1, 10.0)]);
        assert_eq!((s.episodes, s.steps), (2, 3));
        assert_eq!(s.t[..3], [0.0, 1.0, 2.0]);
        assert_eq!(s.t[3], 10.0);
        assert!(s.t[4].is_nan() && s.t[5].is_nan());
        assert_eq!(s.state.len(), 2 * 3 * 12);
        assert!(s.state[..36]
            .iter()
            .enumerate()
            .all(|(i, v)| *v == (i / 12) as f64));
        assert!(s.state[36..48].iter().all(|v| *v == 10.0));
        assert!(s.state[48..].iter().all(|v| v.is_nan()));
        assert_eq!(s.reference[3..6], [-1.0; 3]);
        assert_eq!(s.thrust[3 * 4..3 * 4 + 4], [20.0; 4]);
        assert_eq!((s.reward[3], s.solve_time[3]), (30.0, 40.0));
        assert!(s.reward[5].is_nan() && s.solve_time[5].is_nan());
        let empty = StackedRollouts::new(&[]);
        assert_eq!((empty.episodes, empty.steps, empty.t.len()), (0, 0, 0));
    }
}

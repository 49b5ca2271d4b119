//! The [`Controller`] trait and what a controller reports: [`SolveStatus`], the bounded
//! [`SolveTimes`] record and [`Diagnostics`].

use crate::model::{State, Thrust};
use crate::scenario::Scenario;

/// Outcome of a controller's last solve.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum SolveStatus {
    /// No solve yet since reset.
    #[default]
    NotRun,
    /// Solved to the requested accuracy.
    Solved,
    /// Solved to a reduced accuracy (still used).
    AlmostSolved,
    /// Iteration or time limit reached.
    MaxIterations,
    /// The problem was reported infeasible.
    Infeasible,
    /// Numerical failure (Riccati iteration, factorization, clarabel error).
    NumericalError,
    /// The state or the solver's result was not finite.
    NonFinite,
}

impl SolveStatus {
    pub(crate) fn from_clarabel(s: clarabel::solver::SolverStatus) -> Self {
        use clarabel::solver::SolverStatus as C;
        match s {
            C::Solved => Self::Solved,
            C::AlmostSolved => Self::AlmostSolved,
            C::MaxIterations | C::MaxTime => Self::MaxIterations,
            C::PrimalInfeasible
            | C::DualInfeasible
            | C::AlmostPrimalInfeasible
            | C::AlmostDualInfeasible => Self::Infeasible,
            _ => Self::NumericalError,
        }
    }

    /// Whether the result of the solve can be used.
    pub fn is_ok(self) -> bool {
        matches!(self, Self::Solved | Self::AlmostSolved)
    }
}

/// How many solve times a controller keeps: the last 65,536 (about 11 minutes of control
/// at 100 Hz, 512 KiB), so that an expert that is never reset stays bounded in memory.
pub const SOLVE_TIME_CAPACITY: usize = 1 << 16;

/// The wall times of the last solves (s), oldest first, in a ring of bounded capacity.
#[derive(Clone, Debug, PartialEq)]
pub struct SolveTimes {
    buf: Vec<f64>,
    next: usize,
    capacity: usize,
    total: u64,
}

impl Default for SolveTimes {
    fn default() -> Self {
        Self::with_capacity(SOLVE_TIME_CAPACITY)
    }
}

impl SolveTimes {
    /// An empty record keeping the last `capacity` (≥ 1) times.
    pub fn with_capacity(capacity: usize) -> Self {
        Self {
            buf: Vec::new(),
            next: 0,
            capacity: capacity.max(1),
            total: 0,
        }
    }

    /// Records one time, dropping the oldest when full.
    pub fn push(&mut self, time: f64) {
        if self.buf.len() < self.capacity {
            self.buf.push(time);
        } else {
            self.buf[self.next] = time;
        }
        self.next = (self.next + 1) % self.capacity;
        self.total += 1;
    }

    /// Number of times held (at most the capacity).
    pub fn len(&self) -> usize {
        self.buf.len()
    }

    /// Whether no time is held.
    pub fn is_empty(&self) -> bool {
        self.buf.is_empty()
    }

    /// The capacity.
    pub fn capacity(&self) -> usize {
        self.capacity
    }

    /// Number of times recorded since the last clear, including those dropped.
    pub fn total(&self) -> u64 {
        self.total
    }

    /// The times held, oldest first.
    pub fn iter(&self) -> impl Iterator<Item = &f64> + '_ {
        let split = if self.buf.len() < self.capacity {
            0
        } else {
            self.next
        };
        self.buf[split..].iter().chain(self.buf[..split].iter())
    }

    /// The times held, oldest first, as a vector.
    pub fn to_vec(&self) -> Vec<f64> {
        self.iter().copied().collect()
    }
}

/// Solver statistics of a controller.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Diagnostics {
    /// Wall time of the last `act` (model build + solve), s.
    pub last_solve_time: f64,
    /// Iterations of the last solve: clarabel's interior-point iterations plus the
    /// active-set iterations of the box-constrained solve (0 when the unconstrained
    /// optimum was feasible, or for the SDRE).
    pub iterations: u32,
    /// Status of the last solve.
    pub status: SolveStatus,
    /// Whether the last action came from the LQR fallback.
    pub last_was_fallback: bool,
    /// Number of fallback actions since reset.
    pub fallback_count: usize,
    /// Wall time of the last [`SOLVE_TIME_CAPACITY`] `act` calls since reset, s.
    pub solve_times: SolveTimes,
}

impl Diagnostics {
    pub(crate) fn record(
        &mut self,
        time: f64,
        iterations: u32,
        status: SolveStatus,
        fallback: bool,
    ) {
        self.last_solve_time = time;
        self.iterations = iterations;
        self.status = status;
        self.last_was_fallback = fallback;
        if fallback {
            self.fallback_count += 1;
        }
        self.solve_times.push(time);
    }

    pub(crate) fn clear(&mut self) {
        *self = Self::default();
    }
}

/// A feedback controller producing rotor thrusts from the state and a reference.
pub trait Controller: Send {
    /// Short name: `"mpc"`, `"sdre"`, `"nmpc"` or `"blended"`.
    fn name(&self) -> &'static str;
    /// Forgets the previous input and the diagnostics; call at the start of an episode.
    fn reset(&mut self);
    /// Rotor thrusts (N, each finite and in [0, f_max]) for `state` at time `t` (s) while
    /// tracking `reference`.
    fn act(&mut self, state: &State, t: f64, reference: &dyn Scenario) -> Thrust;
    /// Tells the controller the rotor thrusts (N) that were really applied over the period
    /// since its last `act`, when they may differ from its own output (a student's action
    /// under DAgger, the blend's mix, the inner loops of another action mode). Its previous
    /// input (u_{−1} of the ΔU penalty) and its observer's prediction then use them. Call
    /// it between two `act`s; a non-finite thrust is ignored. The SDRE has no memory of
    /// its input and ignores it.
    fn observe(&mut self, applied: &Thrust) {
        let _ = applied;
    }
    /// Tells the controller the rotor thrusts (N) now, at the state of the next `act`: the
    /// motors' state, which a controller planning with lagging motors takes as part of its
    /// state (measured rotor speeds, or an estimate). Call it between two `act`s; a
    /// non-finite thrust is ignored. Controllers that plan with instantaneous thrust ignore
    /// it.
    fn set_rotor_thrust(&mut self, rotor: &Thrust) {
        let _ = rotor;
    }
    /// [`Controller::set_rotor_thrust`] for the collective and the roll and pitch moments of
    /// `rotor` only: the yaw moment of the rotor thrusts stays the controller's own
    /// estimate. For an inner loop that yaws the rotors by its own law (the Crazyflie
    /// firmware's yaw-angle loop) rather than as the plan's commands: planning from the
    /// measured yaw moment, the controller fights that loop.
    fn set_rotor_thrust_keeping_yaw(&mut self, rotor: &Thrust) {
        self.set_rotor_thrust(rotor);
    }
    /// For a controller that plans with lagging motors: the state and the rotor thrusts
    /// (N) its last action was planned for (predicted through a delay, if any), which the
    /// action modes' inverse needs (`flight::plan_to_action`). None for instantaneous
    /// thrust.
    fn planned_for(&self) -> Option<(State, Thrust)> {
        None
    }
    /// Statistics of the solves since reset.
    fn diagnostics(&self) -> &Diagnostics;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solve_time_record_is_bounded_and_keeps_the_latest() {
        let mut r = SolveTimes::with_capacity(4);
        assert!(r.is_empty());
        for k in 0..3 {
            r.push(k as f64);
        }
        assert_eq!(r.to_vec(), vec![0.0, 1.0, 2.0]);
        for k in 3..10 {
            r.push(k as f64);
        }
        assert_eq!(r.len(), 4);
        assert_eq!(r.total(), 10);
        assert_eq!(r.to_vec(), vec![6.0, 7.0, 8.0, 9.0]);
        // A controller's record holds at most SOLVE_TIME_CAPACITY times.
        let mut d = Diagnostics::default();
        for k in 0..SOLVE_TIME_CAPACITY + 10 {
            d.record(k as f64, 0, SolveStatus::Solved, false);
        }
        assert_eq!(d.solve_times.len(), SOLVE_TIME_CAPACITY);
        assert_eq!(d.solve_times.to_vec()[0], 10.0);
        assert_eq!(
            *d.solve_times.iter().last().unwrap(),
            (SOLVE_TIME_CAPACITY + 9) as f64
        );
        d.clear();
        assert!(d.solve_times.is_empty());
    }
}

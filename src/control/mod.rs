//! Expert controllers of the thesis: linear MPC (ch. 3), SDRE (ch. 4), SDC-based NMPC
//! (ch. 5) and the NMPC + SDRE blend (ch. 6), behind one small [`Controller`] trait.
//!
//! Frames and units: states are the public 12-vector `[x y z φ θ ψ u v w p q r]` (NED world
//! position in m, ZYX Euler angles in rad, FRD body velocity in m/s and rates in rad/s);
//! actions are the four rotor thrusts in N, always finite and within [0, f_max].
//!
//! Every controller tracks the full 12-state reference in its heading frame
//! ([`ControlFrame`]) and, for a state outside its domain ([`in_domain`]: non-finite, or
//! |θ| ≥ [`DEFAULT_PITCH_GUARD`]) or when its solver fails or returns a non-finite result,
//! falls back to the saturated hover-LQR law (counted in [`Diagnostics`]). Every state
//! thus gives a finite action in [0, f_max].

pub mod blended;
pub mod closed_loop;
pub mod defaults;
pub mod discretize;
pub mod kalman;
pub mod mpc;
mod mpc_core;
pub mod name;
pub mod nmpc;
pub mod observed;
pub mod qp;
pub mod qp_sparse;
pub mod riccati;
pub mod sdre;

use nalgebra::{DMatrix, SMatrix, Vector3};

use crate::error::Result;
use crate::model::sdc::hover_linearization;
use crate::model::{idx, QuadParams, State, Thrust};
use crate::scenario::Scenario;

pub use blended::Blended;
pub use closed_loop::{simulate, ClosedLoopResult};
pub use defaults::{default_weights, ControllerOptions, Weights, CONTROLLER_KEYWORDS};
pub use discretize::{expm, zoh};
pub use kalman::KalmanFilter;
pub use mpc::LinearMpc;
pub use name::ControllerName;
pub use nmpc::SdcNmpc;
pub use observed::Observed;
pub use riccati::{dare, dare_residual, lqr};
pub use sdre::Sdre;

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
    fn from_clarabel(s: clarabel::solver::SolverStatus) -> Self {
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
    /// Iterations of the last solve (interior-point or doubling steps).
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
    fn record(&mut self, time: f64, iterations: u32, status: SolveStatus, fallback: bool) {
        self.last_solve_time = time;
        self.iterations = iterations;
        self.status = status;
        self.last_was_fallback = fallback;
        if fallback {
            self.fallback_count += 1;
        }
        self.solve_times.push(time);
    }

    fn clear(&mut self) {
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
    /// Statistics of the solves since reset.
    fn diagnostics(&self) -> &Diagnostics;
}

/// Names accepted by [`make_controller`], in the order of [`ControllerName::ALL`].
pub const CONTROLLER_NAMES: [&str; 4] = ["mpc", "sdre", "nmpc", "blended"];

/// Builds a controller by name with the per-scenario defaults of [`defaults`] and the
/// given overrides.
pub fn make_controller(
    name: &str,
    scenario: &str,
    params: &QuadParams,
    overrides: &ControllerOptions,
) -> Result<Box<dyn Controller>> {
    let name: ControllerName = name.parse()?;
    params.validate()?;
    overrides.validate()?;
    let options = overrides.resolve(name.as_str(), scenario)?;
    Ok(match name {
        ControllerName::Mpc => Box::new(LinearMpc::new(params, &options)?),
        ControllerName::Sdre => Box::new(Sdre::new(params, &options)?),
        ControllerName::Nmpc => Box::new(SdcNmpc::new(params, &options)?),
        ControllerName::Blended => Box::new(Blended::new(params, &options)?),
    })
}

/// Default |θ| (rad, about 74.5°) from which every controller hands over to its fallback
/// law, the saturated hover LQR (option `pitch_guard`).
///
/// Chosen by measurement (`pitch_guard_study` in `tests/control_closed_loop.rs`): the SDC
/// matrices and their Riccati solution stay well defined up to |θ| = 1.55 (relative DARE
/// residual below 1e-14, gains within 1.5× of hover's), but the frozen, discretized SDC
/// model the NMPC predicts with does not: its median error over 0.1 s against the
/// nonlinear model is 1.45×, 1.75×, 2.7×, 4.3×, 8.6× and 44× the error at hover at |θ| =
/// 1.2, 1.3, 1.4, 1.45, 1.5 and 1.55 (worst case 6.9×, 12.6×, 52×, …), and the Euler
/// kinematics it relies on scale with 1/cos θ (3.7 at 1.3, 14 at 1.5). 1.3 rad is the last
/// of these before the error grows steeply. From rest at θ0 = 0.8 … 1.55 the linear MPC
/// and the NMPC recover with every guard tried (1.0 … π/2); the blend recovers up to 1.5
/// with this guard but not from 1.55, where it did with the former guard at π/2 − 1e-6
/// (its SDRE part does not recover from tilts of 0.8 rad or more with any guard).
pub const DEFAULT_PITCH_GUARD: f64 = 1.3;

/// Whether a (controller-frame) state is one a controller acts on: finite, and |θ| below
/// `pitch_guard` (rad). Every other state — NaN or inf anywhere, |θ| at or beyond the guard
/// (including |θ| ≥ π/2, where ZYX Euler angles are singular) — gets the fallback law,
/// the saturated hover LQR of [`LqrFallback`] (the hover thrust for a non-finite state),
/// and is counted in [`Diagnostics::fallback_count`].
pub fn in_domain(x: &State, pitch_guard: f64) -> bool {
    x.iter().all(|v| v.is_finite()) && x[idx::THETA].abs() < pitch_guard
}

/// Default bound on the yaw error a controller acts on, rad (see [`ControlFrame`]).
///
/// Chosen by measurement (helix from ψ0 = 3.0, 3.1 spinning at 1 rad/s and −3.1 rad, with
/// and without sensor noise, `tests/expert_yaw.rs`): at 1.0 rad the SDRE still crashes
/// from five of the six starts; at 0.5, 0.3 and 0.2 rad every expert flies to the end, the
/// average RMS falling as the bound falls (SDRE 0.085–0.113, 0.066–0.102, 0.051–0.094 m;
/// NMPC 0.023–0.025, 0.020–0.021, 0.018 m). 0.3 rad is the smallest of these above every
/// yaw excursion of the default flights (at most 0.23 rad, the SDRE at the corners of
/// `lines`), so it changes none of the default tracking figures.
pub const DEFAULT_MAX_YAW_ERROR: f64 = 0.3;

/// The frame a controller plans in at one step: the world frame (NED) turned about its z
/// axis by the heading ψ_h, the yaw of the state (rad, wrapped to (−π, π]), with the
/// reference flown at a yaw within a bounded error of the state's.
///
/// Why: the linear MPC's hover model is linearized at ψ = 0, and the tilt and velocity
/// references of thesis ch. 3–6 are written for a quadrotor at ψ ≈ ψ_ref. Far from there a
/// pitch forward no longer moves the quadrotor north, and the linear MPC and SDRE flew into
/// the ground from a start near ψ = π. In the heading frame the state's own yaw is 0, so
/// every model the controllers use (the hover model, the SDC matrices A(x), which depend
/// on ψ only through the rotation of the position rows, and the hover-LQR fallback) is
/// evaluated at the state's heading. The models are invariant under this rotation (the
/// dynamics do not depend on the position, and ψ only turns the horizontal plane).
///
/// **Bounded yaw error.** The controllers act on a yaw error of at most e_max =
/// `max_yaw_error` (rad; default [`DEFAULT_MAX_YAW_ERROR`]): the yaw they are asked to
/// reach is ψ_r = ψ_h − clamp(wrap(ψ_h − ψ_ref), −e_max, e_max), in the frame
/// ψ'_r = ψ_r − ψ_h. A yaw error of up to π through a model linearized about the current
/// heading would demand more yaw moment than the rotors give (k = 0.01 m of yaw moment per
/// N) and take the thrust needed to stay aloft; bounded, the heading turns back at a
/// bounded rate while the position is tracked. ψ_ref is 0 in every scenario (DESIGN §3).
///
/// **Reference.** The reference is the scenario flown by a quadrotor at the yaw ψ_r: its
/// position turned into the frame, p' = R_z(ψ_h)ᵀ p (m); its body velocity R_z(ψ_r)ᵀ v (m/s)
/// and its tilt from the acceleration in its own heading, R_z(ψ_r)ᵀ a (see
/// [`ControlFrame::reference`]). Whenever the yaw error is within the bound, ψ_r = ψ_ref =
/// 0 exactly, so the velocity, tilt and rate references are those of [`reference_state`]
/// bit for bit and only the position turns with the frame; at ψ_h = 0 the frame is the
/// identity. (Turning the velocity and tilt references by ψ_h instead halved the SDRE's
/// helix and spiral figures but made its `lines` corners harsher: 3–5 % worse in `motor`
/// mode and a crash in `ctbr` mode; it is not used.)
///
/// What changes in the frame: position p' = R_z(ψ_h)ᵀ p (m); yaw ψ' = wrap(ψ − ψ_h), so
/// the state's yaw is 0 (rad). Roll, pitch, body velocity and body rates are unchanged
/// (ZYX: yaw is the outermost rotation).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControlFrame {
    heading: f64,
    cos: f64,
    sin: f64,
    yaw_ref: f64,
    ref_cos: f64,
    ref_sin: f64,
}

/// (sin a, cos a), exactly (0, 1) at a = 0.
fn sin_cos(a: f64) -> (f64, f64) {
    if a == 0.0 {
        (0.0, 1.0)
    } else {
        a.sin_cos()
    }
}

/// R_z(a)ᵀ v for a = atan2(sin, cos) given as (cos, sin); v itself at a = 0.
fn turn(cos: f64, sin: f64, v: &Vector3<f64>) -> Vector3<f64> {
    if sin == 0.0 && cos == 1.0 {
        return *v;
    }
    Vector3::new(cos * v.x + sin * v.y, -sin * v.x + cos * v.y, v.z)
}

impl ControlFrame {
    /// The frame at the (world-frame) `state` for the world yaw reference `psi_ref` (rad)
    /// and the yaw-error bound `max_yaw_error` (rad, > 0). A non-finite yaw gives the
    /// world frame (heading 0), so a non-finite state stays non-finite in the frame.
    pub fn new(state: &State, psi_ref: f64, max_yaw_error: f64) -> Self {
        let psi = state[idx::PSI];
        let heading = if psi.is_finite() {
            wrap_angle(psi)
        } else {
            0.0
        };
        let (sin, cos) = sin_cos(heading);
        let e = angle_error(heading, psi_ref);
        let e_max = max_yaw_error.abs();
        let yaw_ref = if e.is_finite() {
            -e.clamp(-e_max, e_max)
        } else {
            0.0
        };
        // ψ_r = ψ_h + ψ'_r: exactly ψ_ref = 0 when the error is within the bound.
        let (ref_sin, ref_cos) = sin_cos(wrap_angle(heading + yaw_ref));
        Self {
            heading,
            cos,
            sin,
            yaw_ref,
            ref_cos,
            ref_sin,
        }
    }

    /// The world frame with a zero yaw reference (the frame of [`reference_state`]).
    pub fn world() -> Self {
        Self {
            heading: 0.0,
            cos: 1.0,
            sin: 0.0,
            yaw_ref: 0.0,
            ref_cos: 1.0,
            ref_sin: 0.0,
        }
    }

    /// The heading ψ_h of the frame, rad.
    pub fn heading(&self) -> f64 {
        self.heading
    }

    /// The yaw reference in the frame, ψ'_r, rad (at most the yaw-error bound from 0).
    pub fn yaw_reference(&self) -> f64 {
        self.yaw_ref
    }

    /// A world vector in the frame: R_z(ψ_h)ᵀ v.
    pub fn vector(&self, v: &Vector3<f64>) -> Vector3<f64> {
        turn(self.cos, self.sin, v)
    }

    /// A world vector in the heading of the reference: R_z(ψ_r)ᵀ v.
    fn reference_vector(&self, v: &Vector3<f64>) -> Vector3<f64> {
        turn(self.ref_cos, self.ref_sin, v)
    }

    /// The (world-frame) state `x` in the frame: its position turned, its yaw less ψ_h.
    pub fn state(&self, x: &State) -> State {
        if self.heading == 0.0 {
            return *x;
        }
        let mut out = *x;
        let p = self.vector(&Vector3::new(x[idx::X], x[idx::Y], x[idx::Z]));
        out.fixed_rows_mut::<3>(idx::X).copy_from(&p);
        out[idx::PSI] = angle_error(x[idx::PSI], self.heading);
        out
    }

    /// The 12-state reference at time `t` (s) in the frame:
    ///
    /// - position: the scenario's position, turned into the frame (m);
    /// - attitude: the small-angle hover relation between tilt and the horizontal
    ///   acceleration a_r = R_z(ψ_r)ᵀ a in the reference's heading, θ_ref = −a_r,x / g,
    ///   φ_ref = a_r,y / g (rad); yaw ψ'_r (rad);
    /// - body velocity: R_z(ψ_r)ᵀ v, the reference's velocity in its heading. Rotating it
    ///   on by the tilt would need the attitude; at the small reference tilts that rotation
    ///   is within cos θ_ref of the identity, so it is left out (m/s);
    /// - body rates: the time derivative of (φ_ref, θ_ref) by a central difference of
    ///   ±Ts/2 (the scenarios give no jerk), r_ref = 0 (rad/s).
    pub fn reference(&self, params: &QuadParams, reference: &dyn Scenario, t: f64) -> State {
        let g = params.gravity;
        let rp = reference.reference(t);
        let acc = self.reference_vector(&rp.acceleration);
        let mut x = State::zeros();
        x.fixed_rows_mut::<3>(idx::X)
            .copy_from(&self.vector(&rp.position));
        x.fixed_rows_mut::<3>(idx::U)
            .copy_from(&self.reference_vector(&rp.velocity));
        x[idx::PHI] = acc.y / g;
        x[idx::THETA] = -acc.x / g;
        x[idx::PSI] = self.yaw_ref;
        let h = 0.5 * params.dt;
        let a_plus = self.reference_vector(&reference.reference(t + h).acceleration);
        let a_minus = self.reference_vector(&reference.reference((t - h).max(0.0)).acceleration);
        let span = t + h - (t - h).max(0.0);
        x[idx::P] = (a_plus.y - a_minus.y) / (g * span);
        x[idx::Q] = -(a_plus.x - a_minus.x) / (g * span);
        x
    }
}

/// The 12-state reference at time `t` (s) in the world frame, for a quadrotor heading
/// ψ ≈ 0: [`ControlFrame::reference`] of [`ControlFrame::world`]. The controllers use the
/// reference in their heading frame instead.
pub fn reference_state(params: &QuadParams, reference: &dyn Scenario, t: f64) -> State {
    ControlFrame::world().reference(params, reference, t)
}

/// The Euler-angle components of the state: φ, θ, ψ.
const EULER: [usize; 3] = [idx::PHI, idx::THETA, idx::PSI];

/// `a` wrapped to (−π, π] rad; an angle already in (−π, π] (or a non-finite one) is
/// returned unchanged, bit for bit.
pub fn wrap_angle(a: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    if !a.is_finite() || (a > -PI && a <= PI) {
        return a;
    }
    let w = (a + PI).rem_euclid(TAU) - PI;
    if w <= -PI {
        w + TAU
    } else {
        w
    }
}

/// The angle error `a − b` (rad) wrapped to (−π, π]: the shortest rotation from `b` to `a`.
pub fn angle_error(a: f64, b: f64) -> f64 {
    wrap_angle(a - b)
}

/// `x − x_ref` with the Euler-angle errors (φ, θ, ψ) wrapped by [`angle_error`], so that
/// no controller sees a 2π jump when an angle crosses ±π. Equal to `x − x_ref` whenever
/// every angle error is already in (−π, π].
pub fn state_error(x: &State, x_ref: &State) -> State {
    let mut e = x - x_ref;
    for i in EULER {
        e[i] = angle_error(x[i], x_ref[i]);
    }
    e
}

/// `x` with each Euler angle moved by whole turns to within π of the same angle of
/// `x_ref`, so that `x' − x_ref` = [`state_error`]`(x, x_ref)`; for the controllers that
/// take the absolute state (the MPC QPs). `x` itself whenever no angle error wraps.
pub fn unwrap_angles(x: &State, x_ref: &State) -> State {
    let mut out = *x;
    for i in EULER {
        let raw = x[i] - x_ref[i];
        let turns = raw - angle_error(x[i], x_ref[i]);
        if turns != 0.0 {
            out[i] = x[i] - turns;
        }
    }
    out
}

/// `x` with its Euler angles wrapped to (−π, π] (the observer's estimate).
pub fn wrap_angles(x: &State) -> State {
    let mut out = *x;
    for i in EULER {
        out[i] = wrap_angle(x[i]);
    }
    out
}

/// Clamps thrusts into [0, f_max]; a non-finite entry becomes the hover thrust.
pub fn saturate(f: &Thrust, params: &QuadParams) -> Thrust {
    f.map(|v| {
        if v.is_finite() {
            v.clamp(0.0, params.f_max)
        } else {
            params.hover_thrust().clamp(0.0, params.f_max)
        }
    })
}

pub(crate) fn to_dmatrix<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> DMatrix<f64> {
    DMatrix::from_fn(R, C, |i, j| m[(i, j)])
}

pub(crate) fn diag(values: &[f64]) -> DMatrix<f64> {
    DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(values))
}

/// The saturated hover-LQR law F = F_h − K_h (x − x_ref), the fallback of every controller.
#[derive(Clone, Debug)]
pub struct LqrFallback {
    k: SMatrix<f64, 4, 12>,
    params: QuadParams,
}

impl LqrFallback {
    /// LQR on the ZOH hover model with diagonal weights `q` (12) and `r` (4).
    pub fn new(params: &QuadParams, q: &[f64; 12], r: &[f64; 4]) -> Result<Self> {
        let (a, b) = hover_linearization(params);
        let (ad, bd) = zoh(&to_dmatrix(&a), &to_dmatrix(&b), params.dt)?;
        let (k, _) = lqr(&ad, &bd, &diag(q), &diag(r))?;
        Ok(Self {
            k: SMatrix::<f64, 4, 12>::from_fn(|i, j| k[(i, j)]),
            params: params.clone(),
        })
    }

    /// Thrusts (N) for `x` tracking `x_ref`; the hover thrust if `x` is not finite.
    pub fn act(&self, x: &State, x_ref: &State) -> Thrust {
        let e = state_error(x, x_ref);
        if e.iter().any(|v| !v.is_finite()) {
            return saturate(&Thrust::repeat(self.params.hover_thrust()), &self.params);
        }
        saturate(
            &(Thrust::repeat(self.params.hover_thrust()) - self.k * e),
            &self.params,
        )
    }
}

#[cfg(test)]
pub(crate) mod test_support {
    //! Fixture loading and a simple circle reference for tests.
    use nalgebra::{DMatrix, Vector3};
    use serde_json::Value;

    use crate::scenario::{RefPoint, Scenario};

    fn load(name: &str) -> Value {
        let path = format!("{}/tests/fixtures/{name}", env!("CARGO_MANIFEST_DIR"));
        let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
        serde_json::from_str(&text).unwrap()
    }

    pub fn lqr_fixture() -> Value {
        load("lqr_hover_reference.json")
    }

    pub fn mpc_fixture() -> Value {
        load("mpc_qp_reference.json")
    }

    /// The moving-start QP reference: x0 moving, u_prev not hover, per-state weights; cases
    /// `moving` (80 of 100 thrust bounds active) and `moving_free` (none active).
    pub fn mpc_moving_fixture() -> Value {
        load("mpc_qp_reference_moving.json")
    }

    /// One case of an MPC QP fixture: its start, previous input, references, first input,
    /// optimal cost and optimal moves Δu (clarabel's).
    pub struct QpCase {
        pub x0: crate::model::State,
        pub u_prev: nalgebra::Vector4<f64>,
        pub refs: Vec<crate::model::State>,
        pub u0: nalgebra::Vector4<f64>,
        pub j: f64,
        pub moves: Vec<f64>,
    }

    /// The case `case` (a key prefix such as `step1` or `moving_free`) of fixture `fx`.
    pub fn qp_case(fx: &Value, case: &str) -> QpCase {
        let get = |key: &str| fixture_matrix(&fx[format!("{case}_{key}").as_str()]);
        let n = fx["N"].as_f64().unwrap() as usize;
        let x0 = get("x0");
        let up = get("u_prev");
        let rr = get("Rref");
        let u0 = get("u0");
        QpCase {
            x0: crate::model::State::from_column_slice(&x0.as_slice()[..12]),
            u_prev: nalgebra::Vector4::new(up[0], up[1], up[2], up[3]),
            refs: (0..n)
                .map(|k| crate::model::State::from_fn(|i, _| rr[(k, i)]))
                .collect(),
            u0: nalgebra::Vector4::new(u0[0], u0[1], u0[2], u0[3]),
            j: fx[format!("{case}_J").as_str()].as_f64().unwrap(),
            moves: get("z_clarabel").as_slice().to_vec(),
        }
    }

    /// The fixture's cost J = Σ_k ‖x_k − r_k‖²_Q + Σ_j ‖u_j − u_{j−1}‖²_R of `inputs`
    /// (u_0 … u_{M−1}, held after M), computed by simulating the fixture's own A_d, B_d
    /// with its full (diagonal) Q and R — independent of the QP's condensing.
    pub fn fixture_cost(fx: &Value, case: &QpCase, inputs: &[nalgebra::Vector4<f64>]) -> f64 {
        let ad = fixture_matrix(&fx["Ad"]);
        let bd = fixture_matrix(&fx["Bd"]);
        let q = fixture_matrix(&fx["Q"]);
        let r = fixture_matrix(&fx["R"]);
        let mut x = DMatrix::from_column_slice(12, 1, case.x0.as_slice());
        let mut j = 0.0;
        let mut prev = DMatrix::from_column_slice(4, 1, case.u_prev.as_slice());
        for (k, reference) in case.refs.iter().enumerate() {
            let u = DMatrix::from_column_slice(4, 1, inputs[k.min(inputs.len() - 1)].as_slice());
            if k < inputs.len() {
                let du = &u - &prev;
                j += (du.transpose() * &r * &du)[(0, 0)];
                prev = u.clone();
            }
            x = &ad * &x + &bd * &u;
            let e = &x - DMatrix::from_column_slice(12, 1, reference.as_slice());
            j += (e.transpose() * &q * &e)[(0, 0)];
        }
        j
    }

    /// The QP of the MPC fixture: its horizons, diagonal weights, thrust bounds
    /// 0 ≤ F ≤ 2.5 N around its hover thrust, and the thesis's angle limits.
    pub fn mpc_fixture_spec(fx: &Value) -> crate::control::qp::MpcQpSpec {
        let qm = fixture_matrix(&fx["Q"]);
        let rm = fixture_matrix(&fx["R"]);
        let fh = fx["F_hover"].as_f64().unwrap();
        crate::control::qp::MpcQpSpec {
            n: fx["N"].as_f64().unwrap() as usize,
            m: fx["M"].as_f64().unwrap() as usize,
            q: std::array::from_fn(|i| qm[(i, i)]),
            r: std::array::from_fn(|i| rm[(i, i)]),
            lb: -fh,
            ub: 2.5 - fh,
            phi_max: std::f64::consts::PI,
            theta_max: std::f64::consts::FRAC_PI_2,
            max_iter: 200,
        }
    }

    /// A JSON number, vector or nested list as a matrix (vectors become columns).
    pub fn fixture_matrix(v: &Value) -> DMatrix<f64> {
        match v {
            Value::Number(x) => DMatrix::from_element(1, 1, x.as_f64().unwrap()),
            Value::Array(rows) if rows.first().is_some_and(|r| r.is_array()) => {
                let r = rows.len();
                let c = rows[0].as_array().unwrap().len();
                DMatrix::from_fn(r, c, |i, j| rows[i][j].as_f64().unwrap())
            }
            Value::Array(vals) => DMatrix::from_fn(vals.len(), 1, |i, _| vals[i].as_f64().unwrap()),
            _ => panic!("not a matrix: {v}"),
        }
    }

    /// Horizontal circle of radius `radius` m and period `period` s at 1 m altitude,
    /// starting at rest through a warped time like the thesis scenarios.
    pub struct Circle {
        pub radius: f64,
        pub period: f64,
        pub duration: f64,
    }

    impl Circle {
        /// The circle the controller tests fly: 1 m radius, 5 s period, 3 s long.
        pub fn standard() -> Self {
            Self {
                radius: 1.0,
                period: 5.0,
                duration: 3.0,
            }
        }
    }

    impl Scenario for Circle {
        fn name(&self) -> &str {
            "circle"
        }
        fn duration(&self) -> f64 {
            self.duration
        }
        fn reference(&self, t: f64) -> RefPoint {
            let tau = 0.5;
            let e = (-t / tau).exp();
            let s = t - tau * (1.0 - e);
            let ds = 1.0 - e;
            let dds = e / tau;
            let w = 2.0 * std::f64::consts::PI / self.period;
            let (sn, cs) = (w * s).sin_cos();
            let rad = self.radius;
            let position = Vector3::new(rad * sn, rad * (1.0 - cs), -1.0);
            let dp = Vector3::new(rad * w * cs, rad * w * sn, 0.0);
            let ddp = Vector3::new(-rad * w * w * sn, rad * w * w * cs, 0.0);
            RefPoint {
                position,
                velocity: dp * ds,
                acceleration: ddp * ds * ds + dp * dds,
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::test_support::Circle;
    use super::*;

    fn circle() -> Circle {
        Circle::standard()
    }

    #[test]
    fn angle_errors_wrap_to_half_open_interval() {
        use std::f64::consts::{PI, TAU};
        for a in [0.0, 0.3, -0.3, 3.0, -3.0, PI, -PI + 1e-9] {
            assert_eq!(wrap_angle(a).to_bits(), a.to_bits(), "{a}");
        }
        assert_eq!(wrap_angle(-PI), PI);
        assert!((wrap_angle(PI + 0.1) - (-PI + 0.1)).abs() < 1e-12);
        assert!((wrap_angle(-PI - 0.1) - (PI - 0.1)).abs() < 1e-12);
        assert!((wrap_angle(5.0 * TAU + 0.2) - 0.2).abs() < 1e-9);
        assert!((angle_error(3.1, -3.1) - (6.2 - TAU)).abs() < 1e-12);
        assert!((angle_error(-3.1, 3.1) - (TAU - 6.2)).abs() < 1e-12);
        assert!(wrap_angle(f64::NAN).is_nan());

        let mut x = State::from_fn(|i, _| 0.1 * i as f64);
        let mut r = State::from_fn(|i, _| -0.05 * i as f64);
        assert_eq!(state_error(&x, &r), x - r);
        assert_eq!(unwrap_angles(&x, &r), x);
        x[idx::PSI] = 3.1;
        r[idx::PSI] = -3.1;
        let e = state_error(&x, &r);
        assert!((e[idx::PSI] - (6.2 - TAU)).abs() < 1e-12);
        let xu = unwrap_angles(&x, &r);
        assert!((xu[idx::PSI] - (3.1 - TAU)).abs() < 1e-12);
        assert!(((xu - r)[idx::PSI] - e[idx::PSI]).abs() < 1e-12);
        assert_eq!(xu[idx::X], x[idx::X]);
        assert!((wrap_angles(&xu)[idx::PSI] - 3.1).abs() < 1e-12);
    }

    #[test]
    fn control_frame_turns_positions_and_bounds_the_yaw_error() {
        use std::f64::consts::FRAC_PI_2;
        let p = QuadParams::default();
        let c = circle();
        let mut x = State::from_fn(|i, _| 0.1 * (i as f64 + 1.0));
        // At heading 0 the frame is the identity, bit for bit, and the reference is the
        // world one.
        x[idx::PSI] = 0.0;
        let f0 = ControlFrame::new(&x, 0.0, 0.5);
        assert_eq!(f0, ControlFrame::world());
        assert_eq!(f0.state(&x), x);
        for t in [0.0, 0.37, 1.2] {
            assert_eq!(f0.reference(&p, &c, t), reference_state(&p, &c, t));
        }
        // At heading π/2 (facing east) north becomes −y' and east x'; body-frame parts stay.
        x[idx::PSI] = FRAC_PI_2;
        let f = ControlFrame::new(&x, 0.0, 0.5);
        let xf = f.state(&x);
        assert!((xf[idx::X] - x[idx::Y]).abs() < 1e-15);
        assert!((xf[idx::Y] + x[idx::X]).abs() < 1e-15);
        assert_eq!(xf[idx::Z], x[idx::Z]);
        assert_eq!(xf[idx::PSI], 0.0);
        for i in [
            idx::PHI,
            idx::THETA,
            idx::U,
            idx::V,
            idx::W,
            idx::P,
            idx::Q,
            idx::R,
        ] {
            assert_eq!(xf[i], x[i], "component {i}");
        }
        // The yaw error acted on is clamped to the bound: ψ' − ψ'_r = 0.5, and the
        // reference is flown at ψ_r = π/2 − 0.5: its velocity and tilt in that heading.
        assert_eq!(f.yaw_reference(), -0.5);
        let t = 1.2;
        let rw = reference_state(&p, &c, t);
        let rf = f.reference(&p, &c, t);
        assert_eq!(rf[idx::PSI], -0.5);
        let (s_r, c_r) = (FRAC_PI_2 - 0.5).sin_cos();
        let vw = c.reference(t).velocity;
        assert!((rf[idx::U] - (c_r * vw.x + s_r * vw.y)).abs() < 1e-12);
        assert!((rf[idx::V] - (-s_r * vw.x + c_r * vw.y)).abs() < 1e-12);
        assert!((rf[idx::PHI] - (s_r * rw[idx::THETA] + c_r * rw[idx::PHI])).abs() < 1e-12);
        assert!((rf[idx::THETA] - (c_r * rw[idx::THETA] - s_r * rw[idx::PHI])).abs() < 1e-12);
        let pw = c.reference(t).position;
        assert!((rf[idx::X] - pw.y).abs() < 1e-12 && (rf[idx::Y] + pw.x).abs() < 1e-12);
        // Within the bound the reference is flown at ψ_ref = 0: velocity, tilt and rates
        // are the world reference's bit for bit; only the position turns with the frame.
        x[idx::PSI] = 0.2;
        let f2 = ControlFrame::new(&x, 0.0, 0.5);
        let r2 = f2.reference(&p, &c, t);
        for i in [
            idx::PHI,
            idx::THETA,
            idx::U,
            idx::V,
            idx::W,
            idx::P,
            idx::Q,
            idx::R,
        ] {
            assert_eq!(r2[i], rw[i], "component {i}");
        }
        assert_eq!(r2[idx::PSI], -0.2);
        assert!((r2[idx::X] - (0.2f64.cos() * pw.x + 0.2f64.sin() * pw.y)).abs() < 1e-12);
        // Within the bound the yaw error is kept; across ±π it is the short way round.
        x[idx::PSI] = 0.2;
        assert_eq!(ControlFrame::new(&x, 0.0, 0.5).yaw_reference(), -0.2);
        x[idx::PSI] = 3.1;
        let near_pi = ControlFrame::new(&x, -3.1, 0.5);
        assert!((near_pi.yaw_reference() + (6.2 - std::f64::consts::TAU)).abs() < 1e-12);
        // A non-finite yaw gives the world frame and a non-finite state stays non-finite.
        x[idx::PSI] = f64::NAN;
        let fnan = ControlFrame::new(&x, 0.0, 0.5);
        assert_eq!(fnan.heading(), 0.0);
        assert!(fnan.state(&x)[idx::PSI].is_nan());
    }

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

    #[test]
    fn unknown_controller_lists_valid_names() {
        let p = QuadParams::default();
        match make_controller("pid", "smooth", &p, &ControllerOptions::default()) {
            Err(crate::error::Error::InvalidParameter(msg)) => {
                for n in CONTROLLER_NAMES {
                    assert!(msg.contains(n), "{msg}");
                }
            }
            Err(e) => panic!("wrong error {e}"),
            Ok(_) => panic!("accepted an unknown controller"),
        }
        let bad = ControllerOptions {
            alpha: Some(-0.1),
            ..Default::default()
        };
        assert!(make_controller("blended", "smooth", &p, &bad).is_err());
    }

    #[test]
    fn every_controller_tracks_a_circle() {
        let p = QuadParams::default();
        for name in CONTROLLER_NAMES {
            let mut c = make_controller(name, "smooth", &p, &ControllerOptions::default()).unwrap();
            let r = simulate(c.as_mut(), &circle(), &p);
            assert!(r.completed, "{name} did not finish");
            assert!(
                r.min_thrust >= 0.0 && r.max_thrust <= p.f_max,
                "{name} thrust range"
            );
            assert!(r.avg_rms < 0.2, "{name}: avg RMS {}", r.avg_rms);
            assert_eq!(r.fallback_count, 0, "{name} fell back");
        }
    }

    #[test]
    fn solver_failure_falls_back_to_lqr() {
        let p = QuadParams::default();
        let opts = ControllerOptions {
            max_iter: Some(0),
            clarabel_every_step: Some(true),
            ..Default::default()
        };
        for name in ["mpc", "nmpc", "blended"] {
            let mut c = make_controller(name, "smooth", &p, &opts).unwrap();
            let r = simulate(c.as_mut(), &circle(), &p);
            assert!(r.completed, "{name}: the LQR fallback should still fly");
            assert_eq!(
                r.fallback_count, r.steps,
                "{name}: every step should fall back"
            );
            assert!(c.diagnostics().last_was_fallback);
            assert_eq!(c.diagnostics().status, SolveStatus::MaxIterations);
        }
    }

    #[test]
    fn non_finite_state_gives_finite_thrust() {
        let p = QuadParams::default();
        for name in CONTROLLER_NAMES {
            let mut c = make_controller(name, "smooth", &p, &ControllerOptions::default()).unwrap();
            let mut x = State::zeros();
            x[idx::Z] = -1.0;
            x[idx::U] = f64::NAN;
            let f = c.act(&x, 0.0, &circle());
            assert!(
                f.iter()
                    .all(|v| v.is_finite() && *v >= 0.0 && *v <= p.f_max),
                "{name}: {f:?}"
            );
            assert!(c.diagnostics().last_was_fallback, "{name}");
            assert_eq!(c.diagnostics().fallback_count, 1);
            x[idx::U] = 0.0;
            x[idx::THETA] = 2.0; // beyond the Euler singularity
            let f = c.act(&x, 0.01, &circle());
            assert!(
                f.iter()
                    .all(|v| v.is_finite() && *v >= 0.0 && *v <= p.f_max),
                "{name}: {f:?}"
            );
            c.reset();
            assert_eq!(c.diagnostics().fallback_count, 0);
        }
    }
}

//! The experts' model of the actuators: the rotor-speed lag of DESIGN §8 and the transport
//! delay of the action, and the prediction models built on them.
//!
//! **Motor lag.** The plant's rotor speed follows its command to first order,
//! ω̇ = (ω_cmd − ω)/τ_m, with F = k_f ω² and ω_cmd = √(F_cmd/k_f), so √F follows √F_cmd
//! and k_f drops out: d√F/dt = (√F_cmd − √F)/τ_m. Linearized about any operating point
//! F₀ = F_cmd,₀ this is Ḟ = (F_cmd − F)/τ_m (the factor 2√F₀ of dF = 2√F₀ d√F cancels
//! between the two sides), so the linear and SDC models take the rotor thrusts as four
//! more states: with ΔF = F − F_h the thrust deviation (N) and u = F_cmd − F_h the command,
//!
//! ```text
//! ẋ  = A x + B ΔF            (the airframe's 12-state model, A and B of model::sdc)
//! ΔḞ = (u − ΔF) / τ_m
//! ```
//!
//! discretized exactly (zero-order hold on u, [`zoh_lagged`]). Over one period Ts the
//! nonlinear lag moves √F by the exact fraction 1 − e^(−Ts/τ_m) towards √F_cmd
//! ([`MotorModel::advance`]), which is what the physics does over its substeps.
//!
//! **Delay.** With a transport delay of d control steps the command issued now acts from
//! t + d Ts on, while the d commands issued before it act in between. The experts predict
//! the state and the rotor thrusts through those queued commands with the nonlinear model
//! ([`MotorModel::predict`]) and plan from the predicted state at t + d Ts.

use nalgebra::{SMatrix, SVector, Vector4};

use super::controller::Controller;
use super::linalg::small::Mat;
use crate::error::{Error, Result};
use crate::model::sdc::{Mat12, Mat12x4};
use crate::model::{derivative, QuadParams, State, Thrust};
use crate::scenario::Scenario;
use crate::simd::with_avx2;

/// States of the lag-augmented model: the 12 of the public state, then the four rotor
/// thrust deviations ΔF = F − F_h (N).
pub const LAGGED_STATES: usize = 16;

/// 16 × 16 state matrix of the lag-augmented model.
pub type Mat16 = SMatrix<f64, LAGGED_STATES, LAGGED_STATES>;
/// 16 × 4 input matrix of the lag-augmented model.
pub type Mat16x4 = SMatrix<f64, LAGGED_STATES, 4>;

/// The actuators an expert plans with: the rotor-speed time constant and the transport
/// delay of the action.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Actuators {
    /// Rotor-speed time constant τ_m, s (0 = instantaneous thrust).
    pub motor_time_constant: f64,
    /// Transport delay of the action, whole control steps.
    pub action_delay: usize,
}

impl Actuators {
    /// Instantaneous thrust without delay: the thesis plant.
    pub fn ideal() -> Self {
        Self::default()
    }

    /// Whether the rotor thrust lags its command.
    pub fn lags(&self) -> bool {
        self.motor_time_constant > 0.0
    }

    /// Whether the actuators differ from the ideal ones at all.
    pub fn is_ideal(&self) -> bool {
        !self.lags() && self.action_delay == 0
    }

    /// Refuses a negative or non-finite time constant.
    pub fn validate(&self) -> Result<()> {
        if !(self.motor_time_constant.is_finite() && self.motor_time_constant >= 0.0) {
            return Err(Error::InvalidParameter(format!(
                "motor_time_constant must be finite and ≥ 0, got {}",
                self.motor_time_constant
            )));
        }
        Ok(())
    }
}

/// Exact zero-order-hold discretization over `ts` (s) of the lag-augmented model built on
/// the 12-state (A, B) (see the module docs) with time constant `tau` (s, > 0): the
/// exponential of the 20 × 20 matrix [[A, B, 0], [0, −I/τ, I/τ], [0, 0, 0]] Ts gives
/// [[A_d, B_d], [0, I]].
pub fn zoh_lagged(a: &Mat12, b: &Mat12x4, tau: f64, ts: f64) -> Result<(Mat16, Mat16x4)> {
    if !(ts.is_finite() && ts > 0.0) {
        return Err(Error::InvalidParameter(format!(
            "zoh: Ts must be positive, got {ts}"
        )));
    }
    if !(tau.is_finite() && tau > 0.0) {
        return Err(Error::InvalidParameter(format!(
            "lagged model: the motor time constant must be positive, got {tau}"
        )));
    }
    // Column-major: m[j][i] is row i, column j.
    let mut m = [[0.0; 20]; 20];
    for j in 0..12 {
        for i in 0..12 {
            m[j][i] = a[(i, j)] * ts;
        }
    }
    for j in 0..4 {
        for i in 0..12 {
            m[12 + j][i] = b[(i, j)] * ts;
        }
        m[12 + j][12 + j] = -ts / tau;
        m[16 + j][12 + j] = ts / tau;
    }
    let e = exponential_20(&m).ok_or_else(|| {
        Error::Numerical("expm: matrix has non-finite entries or too large a norm".into())
    })?;
    Ok((
        Mat16::from_fn(|i, j| e[j][i]),
        Mat16x4::from_fn(|i, j| e[16 + j][i]),
    ))
}

with_avx2!(
    /// e^M of a 20 × 20 matrix (column-major).
    exponential_20 => small_expm_20(m: &Mat<20, 20>) -> Option<Mat<20, 20>>
);

#[inline(always)]
fn small_expm_20(m: &Mat<20, 20>) -> Option<Mat<20, 20>> {
    super::linalg::expm::expm_fixed(m)
}

/// The exact discretization of a controller's prediction model of `NX` states from the
/// airframe's continuous 12-state (A, B): the plain zero-order hold for 12 states, the
/// lag-augmented one ([`zoh_lagged`]) for 16.
#[derive(Clone, Copy)]
pub(crate) struct Discretization<const NX: usize> {
    /// Motor time constant τ_m, s (0 for the 12-state model).
    pub(crate) tau: f64,
    /// (A, B, τ_m, Ts) → (A_d, B_d).
    pub(crate) discretize: DiscretizeFn<NX>,
}

/// (A, B, τ_m, Ts) → (A_d, B_d) of a model of `NX` states.
pub(crate) type DiscretizeFn<const NX: usize> =
    fn(&Mat12, &Mat12x4, f64, f64) -> Result<(SMatrix<f64, NX, NX>, SMatrix<f64, NX, 4>)>;

impl Discretization<12> {
    /// Instantaneous thrust: the 12-state model.
    pub(crate) fn instantaneous() -> Self {
        Self {
            tau: 0.0,
            discretize: |a, b, _, ts| super::linalg::zoh_quadrotor(a, b, ts),
        }
    }
}

impl Discretization<16> {
    /// Rotor thrusts lagging by `tau` (s): the 16-state model.
    pub(crate) fn lagged(tau: f64) -> Self {
        Self {
            tau,
            discretize: zoh_lagged,
        }
    }
}

impl<const NX: usize> Discretization<NX> {
    /// (A_d, B_d) of the continuous (A, B) over Ts = `params.dt`.
    pub(crate) fn apply(
        &self,
        params: &QuadParams,
        a: &Mat12,
        b: &Mat12x4,
    ) -> Result<(SMatrix<f64, NX, NX>, SMatrix<f64, NX, 4>)> {
        (self.discretize)(a, b, self.tau, params.dt)
    }
}

/// The rotor thrusts a controller planning with lagging motors takes as its last four
/// states, as deviations from hover F − F_h (N); zero (hover, where the plant's rotors
/// start) until set.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct RotorDeviation {
    hover: f64,
    deviation: Vector4<f64>,
}

impl RotorDeviation {
    /// Hover rotors of the airframe `params`.
    pub(crate) fn new(params: &QuadParams) -> Self {
        Self {
            hover: params.hover_thrust(),
            deviation: Vector4::zeros(),
        }
    }

    /// Back to hover.
    pub(crate) fn reset(&mut self) {
        self.deviation = Vector4::zeros();
    }

    /// Sets the rotor thrusts now (N); a non-finite one is ignored.
    pub(crate) fn set(&mut self, rotor: &Thrust) {
        if rotor.iter().all(|v| v.is_finite()) {
            self.deviation = rotor - Thrust::repeat(self.hover);
        }
    }

    /// The rotor thrust deviations F − F_h now (N).
    pub(crate) fn deviation(&self) -> &Vector4<f64> {
        &self.deviation
    }

    /// The state of a model of `NX` states for the 12-state `x`: `x` itself for 12 states,
    /// [x; F − F_h] for 16.
    pub(crate) fn lift<const NX: usize>(&self, x: &State) -> SVector<f64, NX> {
        SVector::<f64, NX>::from_fn(|i, _| if i < 12 { x[i] } else { self.deviation[i - 12] })
    }
}

/// The nonlinear actuator model of one airframe, for the experts' estimate of the rotor
/// thrusts and their prediction through the delay.
#[derive(Clone, Debug)]
pub struct MotorModel {
    params: QuadParams,
    actuators: Actuators,
    /// e^(−Ts/τ_m): the share of √F's distance to its command left after one period.
    keep: f64,
}

impl MotorModel {
    /// The model of airframe `params` with `actuators`.
    pub fn new(params: &QuadParams, actuators: &Actuators) -> Self {
        let keep = if actuators.lags() {
            (-params.dt / actuators.motor_time_constant).exp()
        } else {
            0.0
        };
        Self {
            params: params.clone(),
            actuators: *actuators,
            keep,
        }
    }

    /// The actuators.
    pub fn actuators(&self) -> &Actuators {
        &self.actuators
    }

    /// The rotor thrusts (N) after one control period from `rotor` under the held command
    /// `command` (N): √F moves the exact fraction 1 − e^(−Ts/τ_m) towards √F_cmd.
    pub fn advance(&self, rotor: &Thrust, command: &Thrust) -> Thrust {
        if !self.actuators.lags() {
            return *command;
        }
        self.thrust_after(rotor, command, self.keep)
    }

    /// The rotor thrusts after keeping the share `keep` of √F's distance to √F_cmd.
    fn thrust_after(&self, rotor: &Thrust, command: &Thrust, keep: f64) -> Thrust {
        Thrust::from_fn(|i, _| {
            let s0 = rotor[i].max(0.0).sqrt();
            let sc = command[i].max(0.0).sqrt();
            let s = sc + (s0 - sc) * keep;
            s * s
        })
    }

    /// The state and rotor thrusts one control period after (`x`, `rotor`) under the held
    /// command `command` (N): the analytic model integrated by RK4 in `substeps` steps,
    /// with the rotor thrusts of the exact lag at each stage's time.
    pub fn step(
        &self,
        x: &State,
        rotor: &Thrust,
        command: &Thrust,
        substeps: usize,
    ) -> (State, Thrust) {
        let p = &self.params;
        let n = substeps.max(1);
        let h = p.dt / n as f64;
        let tau = self.actuators.motor_time_constant;
        let thrust_at = |t: f64| {
            if self.actuators.lags() {
                self.thrust_after(rotor, command, (-t / tau).exp())
            } else {
                *command
            }
        };
        let mut x = *x;
        for k in 0..n {
            let t0 = k as f64 * h;
            let f0 = thrust_at(t0);
            let fm = thrust_at(t0 + 0.5 * h);
            let f1 = thrust_at(t0 + h);
            let k1 = derivative(p, &x, &f0);
            let k2 = derivative(p, &(x + k1 * (0.5 * h)), &fm);
            let k3 = derivative(p, &(x + k2 * (0.5 * h)), &fm);
            let k4 = derivative(p, &(x + k3 * h), &f1);
            x += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
        }
        (x, thrust_at(p.dt))
    }

    /// The state and rotor thrusts after the queued commands `queue` (N, oldest first, one
    /// per control period) from (`x`, `rotor`), by [`MotorModel::step`] with 4 RK4 steps a
    /// period.
    pub fn predict<'a>(
        &self,
        x: &State,
        rotor: &Thrust,
        queue: impl IntoIterator<Item = &'a Thrust>,
    ) -> (State, Thrust) {
        let (mut x, mut f) = (*x, *rotor);
        for c in queue {
            (x, f) = self.step(&x, &f, c, 4);
        }
        (x, f)
    }
}

/// A controller flying lagging or delayed actuators: it keeps an estimate of the rotor
/// thrusts and the queue of the commands it issued that have not acted yet, predicts the
/// state and the rotor thrusts through that queue ([`MotorModel::predict`]) and asks the
/// inner controller (which plans with the lag, see [`super::make_controller_for`]) for the
/// command at the predicted state, time t + d Ts.
///
/// **Rotor thrusts.** The estimate follows the commands through the exact lag
/// ([`MotorModel::advance`]) from hover at reset (where the plant's rotors start); a
/// measurement reported by [`Controller::set_rotor_thrust`] (rotor speeds: F = k_f ω²)
/// replaces it at the next `act`.
///
/// **Applied input.** [`Controller::observe`] reports a thrust averaged over the last
/// period, which under lag is not the command that acted; the queue and the previous input
/// of the ΔU penalty stay the commands this controller issued, so the report is ignored.
/// Under DAgger (another policy's actions applied) report measured rotor thrusts.
pub struct Actuated {
    inner: Box<dyn Controller>,
    model: MotorModel,
    hover: Thrust,
    /// Estimated rotor thrusts now, N.
    rotor: Thrust,
    /// Rotor thrusts measured since the last `act`, N, and whether the estimate's yaw
    /// moment is kept ([`Controller::set_rotor_thrust_keeping_yaw`]).
    measured: Option<(Thrust, bool)>,
    /// Commands issued and not yet acting, oldest first (N; `action_delay` of them).
    queue: std::collections::VecDeque<Thrust>,
    /// The (predicted) state and rotor thrusts the last command was planned for.
    planned_for: Option<(State, Thrust)>,
}

impl Actuated {
    /// `inner` (planning with the lag of `actuators`) on the airframe `params`.
    pub fn new(inner: Box<dyn Controller>, params: &QuadParams, actuators: &Actuators) -> Self {
        let hover = Thrust::repeat(params.hover_thrust());
        Self {
            inner,
            model: MotorModel::new(params, actuators),
            hover,
            rotor: hover,
            measured: None,
            queue: std::iter::repeat_n(hover, actuators.action_delay).collect(),
            planned_for: None,
        }
    }
}

impl Controller for Actuated {
    fn name(&self) -> &'static str {
        self.inner.name()
    }

    fn reset(&mut self) {
        self.inner.reset();
        self.rotor = self.hover;
        self.measured = None;
        self.planned_for = None;
        for c in self.queue.iter_mut() {
            *c = self.hover;
        }
    }

    fn act(&mut self, state: &State, t: f64, reference: &dyn Scenario) -> Thrust {
        if let Some((m, keep_yaw)) = self.measured.take() {
            self.rotor = if keep_yaw {
                with_yaw_of(&self.model.params, &m, &self.rotor)
            } else {
                m
            };
        }
        let delay = self.queue.len();
        let (x, rotor) = if delay == 0 {
            (*state, self.rotor)
        } else {
            self.model.predict(state, &self.rotor, self.queue.iter())
        };
        let (x, rotor) = if x.iter().chain(rotor.iter()).all(|v| v.is_finite()) {
            (x, rotor)
        } else {
            // A state the model cannot predict from: the controller's own fallback acts on it.
            (*state, self.rotor)
        };
        self.inner.set_rotor_thrust(&rotor);
        self.planned_for = Some((x, rotor));
        let plan = self
            .inner
            .act(&x, t + delay as f64 * self.model.params.dt, reference);
        let acting = if delay == 0 {
            plan
        } else {
            self.queue.push_back(plan);
            self.queue
                .pop_front()
                .expect("a delay of at least one step")
        };
        self.rotor = self.model.advance(&self.rotor, &acting);
        plan
    }

    fn set_rotor_thrust(&mut self, rotor: &Thrust) {
        if rotor.iter().all(|v| v.is_finite()) {
            self.measured = Some((*rotor, false));
        }
    }

    fn set_rotor_thrust_keeping_yaw(&mut self, rotor: &Thrust) {
        if rotor.iter().all(|v| v.is_finite()) {
            self.measured = Some((*rotor, true));
        }
    }

    fn planned_for(&self) -> Option<(State, Thrust)> {
        if self.model.actuators.lags() {
            self.planned_for
        } else {
            None
        }
    }

    fn diagnostics(&self) -> &super::controller::Diagnostics {
        self.inner.diagnostics()
    }
}

/// The rotor thrusts (N) with the collective, roll and pitch moments of `measured` and the
/// yaw moment of `estimate`, on the airframe `params` (through its allocation matrix).
fn with_yaw_of(params: &QuadParams, measured: &Thrust, estimate: &Thrust) -> Thrust {
    let a = params.allocation();
    let Some(inverse) = a.try_inverse() else {
        return *measured;
    };
    let mut wrench = a * measured;
    wrench[3] = (a * estimate)[3];
    inverse * wrench
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::linalg::zoh_quadrotor;
    use crate::model::idx;
    use crate::model::sdc::{hover_linearization, sdc_matrices};

    fn cf2x() -> QuadParams {
        crate::airframe::airframe("cf2x").unwrap().params
    }

    /// The continuous lag-augmented model at (x, F) against central finite differences of
    /// the plant's own equations: the analytic model ẋ = f(x, F) and the rotor-speed lag
    /// d√F/dt = (√F_cmd − √F)/τ (so Ḟ = 2√F (√F_cmd − √F)/τ), linearized at F = F_cmd.
    #[test]
    fn the_lagged_model_is_the_linearization_of_the_plant() {
        let p = cf2x();
        let tau = 0.15;
        let mut x = State::zeros();
        x[idx::Z] = -1.0;
        let f0 = Thrust::repeat(p.hover_thrust());
        let (a, b) = hover_linearization(&p);
        // ẋ = A x + B ΔF: the Jacobian of f in F is B.
        let h = 1e-6;
        for j in 0..4 {
            let mut fp = f0;
            let mut fm = f0;
            fp[j] += h;
            fm[j] -= h;
            let col = (derivative(&p, &x, &fp) - derivative(&p, &x, &fm)) / (2.0 * h);
            for i in 0..12 {
                assert!(
                    (col[i] - b[(i, j)]).abs() < 1e-6 * (1.0 + b[(i, j)].abs()),
                    "B[{i},{j}]"
                );
            }
        }
        // The thrust row: ∂Ḟ/∂F = −1/τ and ∂Ḟ/∂F_cmd = 1/τ at F = F_cmd, for any F₀.
        let fdot = |f: f64, fc: f64| 2.0 * f.sqrt() * (fc.sqrt() - f.sqrt()) / tau;
        for f in [0.2 * p.f_max, p.hover_thrust(), 0.9 * p.f_max] {
            let hf = 1e-7 * f;
            let d_f = (fdot(f + hf, f) - fdot(f - hf, f)) / (2.0 * hf);
            let d_c = (fdot(f, f + hf) - fdot(f, f - hf)) / (2.0 * hf);
            assert!((d_f + 1.0 / tau).abs() < 1e-5 / tau, "{d_f}");
            assert!((d_c - 1.0 / tau).abs() < 1e-5 / tau, "{d_c}");
        }
        // Its exact discretization: one period of the 16-state model from (x, ΔF) under u
        // against the nonlinear plant (RK4 and the exact lag), for small deviations.
        let (ad, bd) = zoh_lagged(&a, &b, tau, p.dt).unwrap();
        let model = MotorModel::new(
            &p,
            &Actuators {
                motor_time_constant: tau,
                action_delay: 0,
            },
        );
        let dfs = Thrust::new(1e-4, -2e-4, 3e-4, 0.5e-4);
        let du = Thrust::new(-1e-4, 2e-4, 1e-4, -3e-4);
        let (x1, f1) = model.step(&x, &(f0 + dfs), &(f0 + du), 50);
        let mut rotor = RotorDeviation::new(&p);
        rotor.set(&(f0 + dfs));
        let z1 = ad * rotor.lift::<16>(&x) + bd * du;
        let scale = dfs.amax().max(du.amax());
        for i in 0..16 {
            let nonlinear = if i < 12 {
                x1[i]
            } else {
                f1[i - 12] - p.hover_thrust()
            };
            // Deviations of 1e-4 N: the linearization error is second order in them.
            assert!(
                (z1[i] - nonlinear).abs() < 1e-3 * scale * (1.0 + ad.row(i).amax()),
                "row {i}: {} vs {nonlinear}",
                z1[i]
            );
        }
    }

    /// The augmented discretization's blocks: its 12-state block is the plain ZOH's A_d, its
    /// thrust rows are the exact lag (e^(−Ts/τ) and 1 − e^(−Ts/τ)), and its input block has
    /// no direct thrust-to-state column beyond what the lag passes on.
    #[test]
    fn the_lagged_discretization_contains_the_plain_one_and_the_exact_lag() {
        let p = cf2x();
        let mut x = State::zeros();
        x[idx::PHI] = 0.2;
        x[idx::THETA] = -0.1;
        x[idx::Q] = 1.0;
        let (a, b) = sdc_matrices(&p, &x);
        let tau = 0.05;
        let (ad, bd) = zoh_lagged(&a, &b, tau, p.dt).unwrap();
        let (a12, b12) = zoh_quadrotor(&a, &b, p.dt).unwrap();
        for i in 0..12 {
            for j in 0..12 {
                assert!((ad[(i, j)] - a12[(i, j)]).abs() < 1e-12, "A[{i},{j}]");
            }
        }
        let keep = (-p.dt / tau).exp();
        for i in 0..4 {
            for j in 0..4 {
                let (diag, input) = if i == j {
                    (keep, 1.0 - keep)
                } else {
                    (0.0, 0.0)
                };
                assert!((ad[(12 + i, 12 + j)] - diag).abs() < 1e-14);
                assert!((bd[(12 + i, j)] - input).abs() < 1e-14);
            }
        }
        // As τ → 0 the augmented input response approaches the instantaneous one.
        let (_, bd_fast) = zoh_lagged(&a, &b, 1e-5, p.dt).unwrap();
        for i in 0..12 {
            for j in 0..4 {
                assert!((bd_fast[(i, j)] - b12[(i, j)]).abs() < 2e-3 * b12.amax());
            }
        }
        assert!(zoh_lagged(&a, &b, 0.0, p.dt).is_err());
        assert!(zoh_lagged(&a, &b, 0.1, -1.0).is_err());
    }

    /// Prediction through a known queue: the same as stepping the model command by command,
    /// and the exact lag for the thrusts.
    #[test]
    fn prediction_through_the_queue_is_the_model_stepped_through_it() {
        let p = cf2x();
        let act = Actuators {
            motor_time_constant: 0.15,
            action_delay: 3,
        };
        let model = MotorModel::new(&p, &act);
        let mut x = State::zeros();
        x[idx::Z] = -1.0;
        x[idx::U] = 0.3;
        let f0 = Thrust::repeat(p.hover_thrust());
        let queue = [
            Thrust::new(0.05, 0.06, 0.07, 0.08),
            Thrust::new(0.09, 0.05, 0.05, 0.09),
            Thrust::repeat(0.1),
        ];
        let (xp, fp) = model.predict(&x, &f0, &queue);
        let mut xs = x;
        let mut fs = f0;
        for c in &queue {
            (xs, fs) = model.step(&xs, &fs, c, 4);
        }
        assert_eq!(xp, xs);
        assert_eq!(fp, fs);
        // The thrusts: √F_k = √c + (√F_{k−1} − √c) e^(−Ts/τ), closed form.
        let keep = (-p.dt / 0.15f64).exp();
        let mut s = f0.map(f64::sqrt);
        for c in &queue {
            s = Thrust::from_fn(|i, _| c[i].sqrt() + (s[i] - c[i].sqrt()) * keep);
        }
        for i in 0..4 {
            assert!((fp[i] - s[i] * s[i]).abs() < 1e-15);
        }
        // An empty queue predicts nothing.
        assert_eq!(model.predict(&x, &f0, &[]), (x, f0));
        // Without lag the thrust is the command at once.
        let ideal = MotorModel::new(&p, &Actuators::ideal());
        assert_eq!(ideal.advance(&f0, &queue[0]), queue[0]);
    }

    /// A measured rotor thrust replaces the estimate at the next `act` (the inner controller
    /// plans from it); without one the estimate follows the commands through the exact lag.
    #[test]
    fn measured_rotor_thrusts_replace_the_estimate() {
        let p = cf2x();
        let act = Actuators {
            motor_time_constant: 0.15,
            action_delay: 0,
        };
        let cfg = crate::control::defaults::ControllerOptions::default()
            .resolve("mpc", "hover")
            .unwrap();
        let inner = crate::control::LinearMpc::lagged(&p, &cfg, 0.15).unwrap();
        let mut c = Actuated::new(Box::new(inner), &p, &act);
        let reference = crate::control::test_support::Circle::standard();
        let mut x = State::zeros();
        x[idx::Z] = -1.0;
        let hover = Thrust::repeat(p.hover_thrust());
        let first = c.act(&x, 0.0, &reference);
        assert_eq!(c.planned_for().unwrap().1, hover);
        // Unmeasured, the next plan starts from the exact lag of the first command.
        c.act(&x, 0.01, &reference);
        let model = MotorModel::new(&p, &act);
        assert_eq!(c.planned_for().unwrap().1, model.advance(&hover, &first));
        let measured = Thrust::new(0.05, 0.06, 0.07, 0.08);
        c.set_rotor_thrust(&measured);
        c.set_rotor_thrust(&Thrust::repeat(f64::NAN)); // ignored
        c.act(&x, 0.02, &reference);
        assert_eq!(c.planned_for().unwrap().1, measured);
        c.reset();
        c.act(&x, 0.0, &reference);
        assert_eq!(c.planned_for().unwrap().1, hover);
    }
}

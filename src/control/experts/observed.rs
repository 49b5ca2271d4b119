//! A state observer in front of any controller (thesis eq. 3.3), for noisy measurements.
//!
//! The estimate is propagated with the nonlinear model (one RK4 step of the applied thrust
//! over Ts: the controller's own output, or what [`Controller::observe`] reported) and corrected with the steady-state Kalman gain of the ZOH hover model for
//! full-state measurements: x̂ ← x̂⁻ + L (y − x̂⁻). The gain comes from
//! [`super::kalman::KalmanFilter`] with the measurement covariance of the sensor noise and a small
//! process covariance. Nonlinear prediction keeps the estimate unbiased on aggressive
//! references, where the hover model alone would lag.

use nalgebra::{DMatrix, DVector, SMatrix};

use super::kalman::KalmanFilter;
use crate::control::controller::{Controller, Diagnostics};
use crate::control::frame::{state_error, wrap_angles};
use crate::control::linalg::discretize::zoh;
use crate::control::linalg::small::to_dmatrix;
use crate::error::Result;
use crate::model::sdc::hover_linearization;
use crate::model::{rk4_step, QuadParams, State, Thrust};
use crate::scenario::Scenario;

/// Process-noise standard deviation per state component and step (model uncertainty):
/// 1 mm, 1 mrad, 1 cm/s, 0.02 rad/s.
const PROCESS_SD: [f64; 12] = [
    1e-3, 1e-3, 1e-3, 1e-3, 1e-3, 1e-3, 1e-2, 1e-2, 1e-2, 2e-2, 2e-2, 2e-2,
];

/// A controller that acts on a Kalman estimate instead of the raw measurement.
pub struct Observed {
    inner: Box<dyn Controller>,
    params: QuadParams,
    gain: SMatrix<f64, 12, 12>,
    estimate: Option<State>,
    last_thrust: Thrust,
}

impl Observed {
    /// Wraps `inner` with an observer tuned to the measurement noise `noise_sd`: the
    /// standard deviation of each state component, in state order (m, rad, m/s, rad/s).
    pub fn new(
        inner: Box<dyn Controller>,
        params: &QuadParams,
        noise_sd: &[f64; 12],
    ) -> Result<Self> {
        let (a, b) = hover_linearization(params);
        let (ad, bd) = zoh(&to_dmatrix(&a), &to_dmatrix(&b), params.dt)?;
        let w = DMatrix::from_diagonal(&DVector::from_iterator(
            12,
            PROCESS_SD.iter().map(|s| s * s),
        ));
        let v = DMatrix::from_diagonal(&DVector::from_iterator(
            12,
            noise_sd.iter().map(|s| (s * s).max(1e-12)),
        ));
        let filter = KalmanFilter::new(
            ad,
            bd,
            DMatrix::identity(12, 12),
            &w,
            &v,
            DVector::zeros(12),
        )?;
        let gain = SMatrix::<f64, 12, 12>::from_fn(|i, j| filter.gain()[(i, j)]);
        Ok(Self {
            inner,
            params: params.clone(),
            gain,
            estimate: None,
            last_thrust: Thrust::repeat(params.hover_thrust()),
        })
    }

    /// The current state estimate, if any measurement has been seen.
    pub fn estimate(&self) -> Option<&State> {
        self.estimate.as_ref()
    }
}

impl Controller for Observed {
    fn name(&self) -> &'static str {
        self.inner.name()
    }

    fn reset(&mut self) {
        self.inner.reset();
        self.estimate = None;
        self.last_thrust = Thrust::repeat(self.params.hover_thrust());
    }

    fn act(&mut self, measured: &State, t: f64, reference: &dyn Scenario) -> Thrust {
        let x_hat = match self.estimate {
            None => *measured,
            Some(previous) => {
                let predicted =
                    rk4_step(&self.params, &previous, &self.last_thrust, self.params.dt);
                // The innovation's angle errors are wrapped: a measured angle crossing ±π
                // is not a 2π jump; the estimate's angles are kept in (−π, π].
                let corrected =
                    wrap_angles(&(predicted + self.gain * state_error(measured, &predicted)));
                if corrected.iter().all(|v| v.is_finite()) {
                    corrected
                } else {
                    *measured
                }
            }
        };
        self.estimate = Some(x_hat);
        let thrust = self.inner.act(&x_hat, t, reference);
        self.last_thrust = thrust;
        thrust
    }

    fn observe(&mut self, applied: &Thrust) {
        if applied.iter().all(|v| v.is_finite()) {
            self.last_thrust = *applied;
        }
        self.inner.observe(applied);
    }

    fn set_rotor_thrust(&mut self, rotor: &Thrust) {
        self.inner.set_rotor_thrust(rotor);
    }

    fn set_rotor_thrust_keeping_yaw(&mut self, rotor: &Thrust) {
        self.inner.set_rotor_thrust_keeping_yaw(rotor);
    }

    fn planned_for(&self) -> Option<(State, Thrust)> {
        self.inner.planned_for()
    }

    fn diagnostics(&self) -> &Diagnostics {
        self.inner.diagnostics()
    }
}

//! Steady-state Kalman filter (the observer of thesis eq. 3.3) for
//! x_{k+1} = A x_k + B u_k + w_k, y_k = C x_k + v_k with cov(w) = W, cov(v) = V.
//!
//! The a-priori error covariance P solves the dual DARE
//! P = A P A' − A P C'(C P C' + V)⁻¹ C P A' + W, i.e. `dare`(A', C', W, V);
//! the measurement-update gain is L = P C'(C P C' + V)⁻¹.

use nalgebra::{DMatrix, DVector};

use crate::control::linalg::riccati::dare;
use crate::error::{Error, Result};

/// Steady-state Kalman filter in predict/update form.
#[derive(Clone, Debug)]
pub struct KalmanFilter {
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    c: DMatrix<f64>,
    gain: DMatrix<f64>,
    x_hat: DVector<f64>,
}

impl KalmanFilter {
    /// Builds the filter; `x0` is the initial estimate.
    pub fn new(
        a: DMatrix<f64>,
        b: DMatrix<f64>,
        c: DMatrix<f64>,
        w: &DMatrix<f64>,
        v: &DMatrix<f64>,
        x0: DVector<f64>,
    ) -> Result<Self> {
        let n = a.nrows();
        if c.ncols() != n || x0.len() != n || b.nrows() != n {
            return Err(Error::InvalidParameter(format!(
                "Kalman filter: C must have {n} columns, B {n} rows and x0 {n} entries"
            )));
        }
        let p = dare(&a.transpose(), &c.transpose(), w, v)?;
        let s = &c * &p * c.transpose() + v;
        let gain = s
            .lu()
            .solve(&(&c * &p))
            .ok_or_else(|| Error::Numerical("Kalman filter: C P C' + V is singular".into()))?
            .transpose();
        Ok(Self {
            a,
            b,
            c,
            gain,
            x_hat: x0,
        })
    }

    /// The steady-state gain L (n × p).
    pub fn gain(&self) -> &DMatrix<f64> {
        &self.gain
    }

    /// The current estimate.
    pub fn estimate(&self) -> &DVector<f64> {
        &self.x_hat
    }

    /// Resets the estimate.
    pub fn reset(&mut self, x0: DVector<f64>) {
        self.x_hat = x0;
    }

    /// Time update with the input applied over the last period: x̂ ← A x̂ + B u.
    pub fn predict(&mut self, u: &DVector<f64>) {
        self.x_hat = &self.a * &self.x_hat + &self.b * u;
    }

    /// Measurement update: x̂ ← x̂ + L (y − C x̂). A non-finite measurement is ignored.
    pub fn update(&mut self, y: &DVector<f64>) -> &DVector<f64> {
        if y.iter().all(|v| v.is_finite()) {
            let innovation = y - &self.c * &self.x_hat;
            self.x_hat += &self.gain * innovation;
        }
        &self.x_hat
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::linalg::small::to_dmatrix;
    use crate::control::linalg::{lqr, zoh};
    use crate::control::test_support::diag;
    use crate::model::sdc::hover_linearization;
    use crate::model::QuadParams;
    use rand::{Rng, SeedableRng};

    fn gauss(rng: &mut impl Rng) -> f64 {
        let u1: f64 = rng.random_range(1e-12..1.0);
        let u2: f64 = rng.random_range(0.0..1.0);
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }

    #[test]
    fn filter_reduces_noise_on_a_simulated_hover() {
        let params = QuadParams::default();
        let (a, b) = hover_linearization(&params);
        let (ad, bd) = zoh(&to_dmatrix(&a), &to_dmatrix(&b), params.dt).unwrap();
        let (k, _) = lqr(&ad, &bd, &diag(&[1.0; 12]), &diag(&[0.05; 4])).unwrap();
        let c = DMatrix::<f64>::identity(12, 12);
        let sw = 1e-3;
        let sv = 0.05;
        let w = DMatrix::<f64>::identity(12, 12) * (sw * sw);
        let v = DMatrix::<f64>::identity(12, 12) * (sv * sv);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let mut x = DVector::from_element(12, 0.0);
        x[0] = 0.3;
        let mut kf =
            KalmanFilter::new(ad.clone(), bd.clone(), c.clone(), &w, &v, x.clone()).unwrap();
        let (mut e_meas, mut e_est) = (0.0, 0.0);
        let steps = 2000;
        for _ in 0..steps {
            let y = &x + DVector::from_fn(12, |_, _| sv * gauss(&mut rng));
            let xh = kf.update(&y).clone();
            e_meas += (&y - &x).norm_squared();
            e_est += (&xh - &x).norm_squared();
            let u = -&k * &xh;
            x = &ad * &x + &bd * &u + DVector::from_fn(12, |_, _| sw * gauss(&mut rng));
            kf.predict(&u);
        }
        let rms_meas = (e_meas / steps as f64).sqrt();
        let rms_est = (e_est / steps as f64).sqrt();
        assert!(
            rms_est < 0.5 * rms_meas,
            "estimate RMS {rms_est} vs measurement RMS {rms_meas}"
        );
    }
}

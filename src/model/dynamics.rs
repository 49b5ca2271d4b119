//! The analytic 6-DoF rigid-body model of thesis eqs. 2.7, 2.9, 2.15 and 2.24, with the two
//! misprints of the text corrected (DESIGN §1): the second row of eq. 2.7 is
//! (0, cos φ, −sin φ), and eq. 2.24 reads I ω̇ = M − ω × (I ω).
//!
//! This is the controllers' prediction model and the reference that the rapier physics is
//! validated against.

use nalgebra::Vector3;

use super::params::QuadParams;
use super::state::{body_rates, body_to_world, body_velocity, idx, State, Thrust};

/// Body-frame total force (N) and moment (N·m) of the rotors.
///
/// Each rotor thrust acts along −z_body; the moments come from the layout's allocation
/// matrix ([`QuadParams::allocation`]); for the plus layout L = d (F4 − F2),
/// M = d (F1 − F3), N = k (F1 − F2 + F3 − F4).
pub fn rotor_wrench(params: &QuadParams, thrust: &Thrust) -> (Vector3<f64>, Vector3<f64>) {
    let w = params.allocation() * thrust;
    (
        Vector3::new(0.0, 0.0, -w[0]),
        Vector3::new(w[1], w[2], w[3]),
    )
}

/// Time derivative of the public state under rotor thrusts `thrust` (N).
pub fn derivative(params: &QuadParams, x: &State, thrust: &Thrust) -> State {
    let (phi, theta, psi) = (x[idx::PHI], x[idx::THETA], x[idx::PSI]);
    let v_b = body_velocity(x);
    let w_b = body_rates(x);
    let (force, moment) = rotor_wrench(params, thrust);

    // eq. 2.9: position kinematics.
    let r_bi = body_to_world(phi, theta, psi);
    let p_dot = r_bi * v_b;

    // eq. 2.7 (corrected): Euler-angle kinematics.
    let (sf, cf) = phi.sin_cos();
    let (st, ct) = theta.sin_cos();
    let tt = st / ct;
    let (p, q, r) = (w_b[0], w_b[1], w_b[2]);
    let phi_dot = p + tt * (sf * q + cf * r);
    let theta_dot = cf * q - sf * r;
    let psi_dot = (sf * q + cf * r) / ct;

    // eq. 2.15: translational dynamics in the body frame; T_I^b (0,0,g) is g times the
    // last row of R_b^I.
    let gravity_b = params.gravity * Vector3::new(-st, sf * ct, cf * ct);
    let v_dot = force / params.mass + gravity_b - w_b.cross(&v_b);

    // eq. 2.24 (corrected): Euler's rotational equation.
    let inertia = Vector3::from(params.inertia);
    let h = inertia.component_mul(&w_b);
    let w_dot = (moment - w_b.cross(&h)).component_div(&inertia);

    let mut dx = State::zeros();
    dx.fixed_rows_mut::<3>(idx::X).copy_from(&p_dot);
    dx[idx::PHI] = phi_dot;
    dx[idx::THETA] = theta_dot;
    dx[idx::PSI] = psi_dot;
    dx.fixed_rows_mut::<3>(idx::U).copy_from(&v_dot);
    dx.fixed_rows_mut::<3>(idx::P).copy_from(&w_dot);
    dx
}

/// One classical fourth-order Runge–Kutta step of length `dt` (s) with thrust held constant.
pub fn rk4_step(params: &QuadParams, x: &State, thrust: &Thrust, dt: f64) -> State {
    let k1 = derivative(params, x, thrust);
    let k2 = derivative(params, &(x + k1 * (dt / 2.0)), thrust);
    let k3 = derivative(params, &(x + k2 * (dt / 2.0)), thrust);
    let k4 = derivative(params, &(x + k3 * dt), thrust);
    x + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (dt / 6.0)
}

/// Integrates over `duration` (s) with `substeps` RK4 steps, thrust held constant.
pub fn rk4_integrate(
    params: &QuadParams,
    x: &State,
    thrust: &Thrust,
    duration: f64,
    substeps: usize,
) -> State {
    let h = duration / substeps as f64;
    let mut s = *x;
    for _ in 0..substeps {
        s = rk4_step(params, &s, thrust, h);
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::state::hover_state;

    #[test]
    fn hover_is_an_equilibrium() {
        let p = QuadParams::default();
        let x = hover_state(Vector3::new(1.0, -2.0, -3.0));
        let f = Thrust::repeat(p.hover_thrust());
        assert!(derivative(&p, &x, &f).norm() < 1e-12);
    }

    #[test]
    fn wrench_matches_rotor_cross_products() {
        // Independent check: sum of r_i × F_i over the rotor positions, plus yaw torques.
        let p = QuadParams::default();
        let f = Thrust::new(0.3, 1.1, 0.7, 2.0);
        let (force, moment) = rotor_wrench(&p, &f);
        let mut m = Vector3::zeros();
        for (i, r) in p.rotor_positions().iter().enumerate() {
            let fi = Vector3::new(0.0, 0.0, -f[i]);
            m += Vector3::from(*r).cross(&fi);
            m.z += QuadParams::YAW_SIGNS[i] * p.yaw_coeff * f[i];
        }
        assert!((moment - m).norm() < 1e-15);
        assert_eq!(force, Vector3::new(0.0, 0.0, -f.sum()));
    }

    #[test]
    fn free_fall_accelerates_down_at_g() {
        let p = QuadParams::default();
        let x = hover_state(Vector3::new(0.0, 0.0, -5.0));
        let dx = derivative(&p, &x, &Thrust::zeros());
        assert!((dx[idx::W] - p.gravity).abs() < 1e-12);
    }

    #[test]
    fn euler_rates_invert_eq_2_5() {
        // eq. 2.5 maps Euler rates to body rates; our eq. 2.7 must be its inverse.
        let p = QuadParams::default();
        let mut x = State::zeros();
        x[idx::PHI] = 0.4;
        x[idx::THETA] = -0.3;
        x[idx::PSI] = 1.2;
        x[idx::P] = 0.5;
        x[idx::Q] = -0.8;
        x[idx::R] = 0.3;
        let dx = derivative(&p, &x, &Thrust::zeros());
        let (sf, cf) = x[idx::PHI].sin_cos();
        let (st, ct) = x[idx::THETA].sin_cos();
        let e = nalgebra::Matrix3::new(1.0, 0.0, -st, 0.0, cf, sf * ct, 0.0, -sf, cf * ct);
        let rates = e * Vector3::new(dx[idx::PHI], dx[idx::THETA], dx[idx::PSI]);
        assert!((rates - body_rates(&x)).norm() < 1e-12);
    }
}

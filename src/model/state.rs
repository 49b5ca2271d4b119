//! The public 12-element state vector and its layout.
//!
//! Order (DESIGN §1): `[x, y, z, phi, theta, psi, u, v, w, p, q, r]`.
//! - `x, y, z`: position of the centre of gravity in the NED world frame, m (altitude is −z);
//! - `phi, theta, psi`: ZYX (3-2-1) Euler angles roll, pitch, yaw, rad;
//! - `u, v, w`: velocity in the FRD body frame, m/s;
//! - `p, q, r`: angular velocity in the FRD body frame, rad/s.

use nalgebra::{Matrix3, SVector, Vector3, Vector4};

/// The public state, see the module docs for the layout.
pub type State = SVector<f64, 12>;
/// Rotor thrusts (F1, F2, F3, F4), N.
pub type Thrust = Vector4<f64>;

/// Index of each component of [`State`].
pub mod idx {
    /// North position, m.
    pub const X: usize = 0;
    /// East position, m.
    pub const Y: usize = 1;
    /// Down position, m.
    pub const Z: usize = 2;
    /// Roll angle, rad.
    pub const PHI: usize = 3;
    /// Pitch angle, rad.
    pub const THETA: usize = 4;
    /// Yaw angle, rad.
    pub const PSI: usize = 5;
    /// Body-x velocity, m/s.
    pub const U: usize = 6;
    /// Body-y velocity, m/s.
    pub const V: usize = 7;
    /// Body-z velocity, m/s.
    pub const W: usize = 8;
    /// Roll rate, rad/s.
    pub const P: usize = 9;
    /// Pitch rate, rad/s.
    pub const Q: usize = 10;
    /// Yaw rate, rad/s.
    pub const R: usize = 11;
}

/// The hover state at a NED position with zero attitude and velocities.
pub fn hover_state(position: Vector3<f64>) -> State {
    let mut s = State::zeros();
    s.fixed_rows_mut::<3>(idx::X).copy_from(&position);
    s
}

/// Position (world NED, m).
pub fn position(s: &State) -> Vector3<f64> {
    s.fixed_rows::<3>(idx::X).into_owned()
}

/// Euler angles (phi, theta, psi), rad.
pub fn euler(s: &State) -> Vector3<f64> {
    s.fixed_rows::<3>(idx::PHI).into_owned()
}

/// Body-frame velocity (u, v, w), m/s.
pub fn body_velocity(s: &State) -> Vector3<f64> {
    s.fixed_rows::<3>(idx::U).into_owned()
}

/// Body-frame angular velocity (p, q, r), rad/s.
pub fn body_rates(s: &State) -> Vector3<f64> {
    s.fixed_rows::<3>(idx::P).into_owned()
}

/// World-frame (NED) velocity, m/s: R_b^I (u, v, w).
pub fn world_velocity(s: &State) -> Vector3<f64> {
    body_to_world(s[idx::PHI], s[idx::THETA], s[idx::PSI]) * body_velocity(s)
}

/// Rotation matrix R_b^I from body FRD to world NED for ZYX Euler angles; the transpose of
/// T_I^b of thesis eq. 2.2, i.e. the matrix of eq. 2.9.
pub fn body_to_world(phi: f64, theta: f64, psi: f64) -> Matrix3<f64> {
    let (sf, cf) = phi.sin_cos();
    let (st, ct) = theta.sin_cos();
    let (sp, cp) = psi.sin_cos();
    Matrix3::new(
        ct * cp,
        st * sf * cp - cf * sp,
        st * cf * cp + sf * sp,
        ct * sp,
        st * sf * sp + cf * cp,
        st * cf * sp - sf * cp,
        -st,
        ct * sf,
        ct * cf,
    )
}

/// ZYX Euler angles (phi, theta, psi) of a body-to-world rotation matrix; the inverse of
/// [`body_to_world`]. theta is in [−π/2, π/2], phi and psi in (−π, π].
pub fn euler_from_matrix(r: &Matrix3<f64>) -> Vector3<f64> {
    let theta = (-r[(2, 0)]).clamp(-1.0, 1.0).asin();
    let phi = r[(2, 1)].atan2(r[(2, 2)]);
    let psi = r[(1, 0)].atan2(r[(0, 0)]);
    Vector3::new(phi, theta, psi)
}

/// Checks a slice is a finite 12-vector and converts it.
pub fn state_from_slice(values: &[f64]) -> crate::error::Result<State> {
    if values.len() != 12 {
        return Err(crate::error::Error::InvalidState(format!(
            "expected 12 values [x y z phi theta psi u v w p q r], got {}",
            values.len()
        )));
    }
    if let Some(i) = values.iter().position(|v| !v.is_finite()) {
        return Err(crate::error::Error::InvalidState(format!(
            "component {i} is not finite ({})",
            values[i]
        )));
    }
    if values[idx::THETA].abs() >= std::f64::consts::FRAC_PI_2 {
        return Err(crate::error::Error::InvalidState(format!(
            "pitch theta = {} rad is outside (−π/2, π/2), where ZYX Euler angles are singular",
            values[idx::THETA]
        )));
    }
    Ok(State::from_column_slice(values))
}

//! The observation vector (float32) and its layout.
//!
//! | index | content | frame, unit, scale |
//! |---|---|---|
//! | 0..3 | position error p − p_ref | world NED, m |
//! | 3..6 | velocity error v − v_ref | world NED, m/s, × 0.5 |
//! | 6..15 | rotation matrix R_b^I (body FRD → world NED), row-major | unitless |
//! | 15..18 | body rates (p, q, r) | body FRD, rad/s, × 0.25 |
//! | 18..22 | previous action (normalized thrusts in [−1, 1]) | unitless |
//! | 22..34 | preview p_ref(t + τ) − p for τ = 0.1, 0.25, 0.5, 1.0 s | world NED, m |
//!
//! Every entry is O(1) in normal flight. Each entry is clipped to ±[`OBS_HIGH`] (10 for the
//! error, rate and preview blocks, 1 for the rotation matrix and the action), so the
//! observation always lies in its Box space.

use nalgebra::{Matrix3, Vector3};

use crate::model::state::{body_rates, idx, position, State};
use crate::scenario::{RefPoint, Scenario};

/// Length of the observation vector.
pub const OBS_DIM: usize = 34;
/// Look-ahead times of the reference preview, s.
pub const PREVIEW_TIMES: [f64; 4] = [0.1, 0.25, 0.5, 1.0];
/// Scale applied to the velocity error.
pub const VELOCITY_SCALE: f64 = 0.5;
/// Scale applied to the body rates.
pub const RATE_SCALE: f64 = 0.25;

/// Symmetric bound of each observation entry: the observation lies in [−OBS_HIGH, OBS_HIGH].
pub const OBS_HIGH: [f32; OBS_DIM] = {
    let mut high = [10.0f32; OBS_DIM];
    let mut i = 0;
    while i < 9 {
        high[slot::ROTATION + i] = 1.0;
        i += 1;
    }
    let mut j = 0;
    while j < 4 {
        high[slot::LAST_ACTION + j] = 1.0;
        j += 1;
    }
    high
};

/// Start index of each block in the observation.
pub mod slot {
    /// Position error (3).
    pub const POSITION_ERROR: usize = 0;
    /// Scaled velocity error (3).
    pub const VELOCITY_ERROR: usize = 3;
    /// Rotation matrix, row-major (9).
    pub const ROTATION: usize = 6;
    /// Scaled body rates (3).
    pub const RATES: usize = 15;
    /// Previous action (4).
    pub const LAST_ACTION: usize = 18;
    /// Reference preview, 3 per look-ahead time (12).
    pub const PREVIEW: usize = 22;
}

fn put(out: &mut [f32], at: usize, v: &Vector3<f64>, scale: f64) {
    for k in 0..3 {
        out[at + k] = (v[k] * scale) as f32;
    }
}

/// Writes the observation of `state` at time `t` (s) into `out`; `r` is the state's
/// body-to-world rotation, `now` the reference at `t` and `reference` gives the preview.
pub fn write_observation(
    out: &mut [f32; OBS_DIM],
    state: &State,
    r: &Matrix3<f64>,
    t: f64,
    now: &RefPoint,
    reference: &dyn Scenario,
    last_action: &[f32; 4],
) {
    let p = position(state);
    let v_world = r * Vector3::new(state[idx::U], state[idx::V], state[idx::W]);
    put(out, slot::POSITION_ERROR, &(p - now.position), 1.0);
    put(
        out,
        slot::VELOCITY_ERROR,
        &(v_world - now.velocity),
        VELOCITY_SCALE,
    );
    for row in 0..3 {
        for col in 0..3 {
            out[slot::ROTATION + 3 * row + col] = r[(row, col)] as f32;
        }
    }
    put(out, slot::RATES, &body_rates(state), RATE_SCALE);
    out[slot::LAST_ACTION..slot::LAST_ACTION + 4].copy_from_slice(last_action);
    let times = PREVIEW_TIMES.map(|tau| t + tau);
    let mut ahead = [Vector3::zeros(); PREVIEW_TIMES.len()];
    reference.positions(&times, &mut ahead);
    for (j, ahead) in ahead.iter().enumerate() {
        put(out, slot::PREVIEW + 3 * j, &(ahead - p), 1.0);
    }
    for (value, high) in out.iter_mut().zip(OBS_HIGH) {
        *value = value.clamp(-high, high);
    }
}

//! The environment's observation ([`write_observation`]) as C99, built from what a flight
//! controller has: its state estimate in NED/FRD (position, velocity, attitude quaternion,
//! gyro rates), the set point, and the policy's previous action; and the conversions from
//! the ENU/FLU frames many flight stacks (the Crazyflie's among them) keep their estimate
//! in. Float32, no allocation, no library call; the constants are the environment's own.
//!
//! [`write_observation`]: crate::env::observation::write_observation

use std::fmt::Write;

use crate::env::observation::{slot, OBS_DIM, OBS_HIGH, PREVIEW_TIMES, RATE_SCALE, VELOCITY_SCALE};

/// The frame conversions (ENU/FLU and z-up to NED/FRD) and the quaternion product they use.
const FRAME_CONVERSIONS: &str =
    "void rotorgym_enu_to_ned(const float enu[3], float ned[3])\n{\n    \
         const float e = enu[0], n = enu[1], u = enu[2];\n    \
         ned[0] = n;\n    ned[1] = e;\n    ned[2] = -u;\n}\n\n\
         void rotorgym_flu_to_frd(const float flu[3], float frd[3])\n{\n    \
         const float f = flu[0], l = flu[1], u = flu[2];\n    \
         frd[0] = f;\n    frd[1] = -l;\n    frd[2] = -u;\n}\n\n\
         /* a * b, quaternions [w x y z]. */\n\
         static void quaternion_product(const float a[4], const float b[4], float out[4])\n{\n    \
         out[0] = a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3];\n    \
         out[1] = a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2];\n    \
         out[2] = a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1];\n    \
         out[3] = a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0];\n}\n\n\
         void rotorgym_quaternion_enu_flu_to_ned_frd(const float q[4], float out[4])\n{\n    \
         static const float enu_to_ned[4] = {0.0f, 7.0710678e-1f, 7.0710678e-1f, 0.0f};\n    \
         static const float frd_to_flu[4] = {0.0f, 1.0f, 0.0f, 0.0f};\n    \
         float left[4];\n    \
         quaternion_product(enu_to_ned, q, left);\n    \
         quaternion_product(left, frd_to_flu, out);\n}\n\n\
         void rotorgym_quaternion_flu_to_frd(const float q[4], float out[4])\n{\n    \
         static const float half_turn_x[4] = {0.0f, 1.0f, 0.0f, 0.0f};\n    \
         float left[4];\n    \
         quaternion_product(half_turn_x, q, left);\n    \
         quaternion_product(left, half_turn_x, out);\n}\n";

/// Declarations for the header.
pub(super) fn declarations() -> String {
    format!(
        "#define ROTORGYM_OBSERVATION_DIM {OBS_DIM}\n\
         #define ROTORGYM_PREVIEW_POINTS {points}\n\n\
         /* rotorgym's observation (ROTORGYM_OBSERVATION_DIM values) from a state estimate, all\n \
         * in world NED / body FRD: position (m), velocity (m/s), quaternion [w x y z] of the\n \
         * attitude body FRD -> world NED (any norm), gyro rates p q r (rad/s); the reference\n \
         * position now (m) and its velocity (m/s; NULL for a set point at rest); the reference\n \
         * positions at t + {times} s, x y z each (NULL: all at reference, a set point); the\n \
         * previous action given to the env (the policy's last output; zeros at the start). No\n \
         * observation_delay is applied: on the drone the estimate's own latency is that delay. */\n\
         void rotorgym_observation(const float position[3], const float velocity[3],\n    \
         const float quaternion[4], const float rates[3], const float reference[3],\n    \
         const float reference_velocity[3], const float preview[3 * ROTORGYM_PREVIEW_POINTS],\n    \
         const float last_action[4], float obs[ROTORGYM_OBSERVATION_DIM]);\n\n\
         /* World ENU (x east, y north, z up) -> NED (x north, y east, z down): (y, x, -z). */\n\
         void rotorgym_enu_to_ned(const float enu[3], float ned[3]);\n\
         /* Body FLU (x forward, y left, z up) -> FRD (x forward, y right, z down): (x, -y, -z). */\n\
         void rotorgym_flu_to_frd(const float flu[3], float frd[3]);\n\
         /* Attitude quaternion [w x y z] of body FLU -> world ENU, as body FRD -> world NED:\n \
         * q_ned_frd = q_enu_to_ned * q * q_frd_to_flu (pi about (1, 1, 0)/sqrt 2, pi about x). */\n\
         void rotorgym_quaternion_enu_flu_to_ned_frd(const float q[4], float out[4]);\n\
         /* The same for a z-up world whose x is not east (x forward at the start, y left, z up,\n \
         * as a flight controller without a compass keeps it): positions, velocities and rates\n \
         * go through rotorgym_flu_to_frd, the attitude through this: q' = qx * q * qx, qx a\n \
         * half turn about x. */\n\
         void rotorgym_quaternion_flu_to_frd(const float q[4], float out[4]);\n",
        points = PREVIEW_TIMES.len(),
        times = PREVIEW_TIMES
            .iter()
            .map(|t| t.to_string())
            .collect::<Vec<_>>()
            .join(", "),
    )
}

/// The definitions for the source.
pub(super) fn definitions(out: &mut String) {
    let high: Vec<String> = OBS_HIGH.iter().map(|h| format!("{h:e}f")).collect();
    let _ = write!(
        out,
        "static const float OBS_BOUND[{OBS_DIM}] = {{\n    {high}\n}};\n\n\
         void rotorgym_observation(const float position[3], const float velocity[3],\n    \
         const float quaternion[4], const float rates[3], const float reference[3],\n    \
         const float reference_velocity[3], const float preview[3 * ROTORGYM_PREVIEW_POINTS],\n    \
         const float last_action[4], float obs[ROTORGYM_OBSERVATION_DIM])\n{{\n    \
         const float w = quaternion[0], x = quaternion[1], y = quaternion[2], z = quaternion[3];\n    \
         const float s = 2.0f / (w * w + x * x + y * y + z * z);\n    \
         const float r[9] = {{\n        \
         1.0f - s * (y * y + z * z), s * (x * y - w * z), s * (x * z + w * y),\n        \
         s * (x * y + w * z), 1.0f - s * (x * x + z * z), s * (y * z - w * x),\n        \
         s * (x * z - w * y), s * (y * z + w * x), 1.0f - s * (x * x + y * y),\n    }};\n    \
         for (int k = 0; k < 3; ++k) {{\n        \
         const float v_ref = reference_velocity ? reference_velocity[k] : 0.0f;\n        \
         obs[{pos} + k] = position[k] - reference[k];\n        \
         obs[{vel} + k] = (velocity[k] - v_ref) * {vscale:e}f;\n        \
         obs[{rate} + k] = rates[k] * {rscale:e}f;\n        \
         for (int j = 0; j < ROTORGYM_PREVIEW_POINTS; ++j) {{\n            \
         const float ahead = preview ? preview[3 * j + k] : reference[k];\n            \
         obs[{preview} + 3 * j + k] = ahead - position[k];\n        }}\n    }}\n    \
         for (int i = 0; i < 9; ++i) {{\n        obs[{rot} + i] = r[i];\n    }}\n    \
         for (int i = 0; i < 4; ++i) {{\n        obs[{act} + i] = last_action[i];\n    }}\n    \
         for (int i = 0; i < ROTORGYM_OBSERVATION_DIM; ++i) {{\n        \
         obs[i] = clip(obs[i], -OBS_BOUND[i], OBS_BOUND[i]);\n    }}\n}}\n\n",
        high = high.join(", "),
        pos = slot::POSITION_ERROR,
        vel = slot::VELOCITY_ERROR,
        rate = slot::RATES,
        preview = slot::PREVIEW,
        rot = slot::ROTATION,
        act = slot::LAST_ACTION,
        vscale = VELOCITY_SCALE,
        rscale = RATE_SCALE,
    );
    out.push_str(FRAME_CONVERSIONS);
}

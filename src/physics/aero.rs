//! Aerodynamic effects as pure functions: ground effect on rotor thrust, rotor (induced)
//! drag and quadratic body drag (DESIGN §8, [`PlantEffects`](super::PlantEffects)).
//!
//! Frames follow DESIGN §1: world NED (z down, altitude −z), body FRD. All velocities are
//! *air* velocities, v_air = v − (wind + gust), in m/s; forces are in N.

use nalgebra::Vector3;

/// The ground-effect formula is held constant below this rotor height, as a fraction of the
/// rotor radius: z_cap = 0.5 R. The Cheeseman–Bennett ratio diverges at z = R/4 and is not
/// meaningful that close to the ground; at z_cap it is 1 / (1 − (1/2)²) = 4/3.
pub const GROUND_EFFECT_MIN_HEIGHT_RATIO: f64 = 0.5;

/// Largest thrust ratio T_IGE / T_OGE that [`ground_effect_factor`] returns (4/3), reached at
/// and below [`GROUND_EFFECT_MIN_HEIGHT_RATIO`] · R.
pub const GROUND_EFFECT_MAX_FACTOR: f64 = 4.0 / 3.0;

/// Cheeseman–Bennett ground effect: the thrust ratio T_IGE / T_OGE of a rotor at a given
/// height at constant power,
///
/// T_IGE / T_OGE = 1 / (1 − (R / (4 z))²),
///
/// with `height` z the rotor disc's height above the ground (m; altitude, i.e. −z_NED of the
/// rotor hub) and `rotor_radius` R (m).
///
/// - For z ≤ z_cap = [`GROUND_EFFECT_MIN_HEIGHT_RATIO`] · R, for z ≤ 0 and for NaN heights the
///   value at z_cap, [`GROUND_EFFECT_MAX_FACTOR`] = 4/3, is returned.
/// - The factor decreases monotonically with height and tends to 1 far from the ground
///   (z = +∞ gives exactly 1).
/// - A rotor radius that is not finite and positive means no rotor disc: the factor is 1.
pub fn ground_effect_factor(height: f64, rotor_radius: f64) -> f64 {
    if !(rotor_radius.is_finite() && rotor_radius > 0.0) {
        return 1.0;
    }
    let z_cap = GROUND_EFFECT_MIN_HEIGHT_RATIO * rotor_radius;
    if height.is_nan() || height <= z_cap {
        return GROUND_EFFECT_MAX_FACTOR;
    }
    let ratio = rotor_radius / (4.0 * height);
    1.0 / (1.0 - ratio * ratio)
}

/// Rotor (induced) drag, body frame FRD, N:
///
/// F = −c_r T (v_x, v_y, 0),
///
/// with `coefficient` c_r in s/m, `collective` the collective thrust T = Σ F_i (N, ≥ 0) and
/// `air_velocity_body` the air velocity of the body expressed in the body frame (m/s). The
/// force opposes the in-plane (rotor-disc) air velocity and has no body-z component.
pub fn rotor_drag_body(
    coefficient: f64,
    collective: f64,
    air_velocity_body: &Vector3<f64>,
) -> Vector3<f64> {
    let k = -coefficient * collective;
    Vector3::new(k * air_velocity_body.x, k * air_velocity_body.y, 0.0)
}

/// Quadratic body drag at the centre of gravity, world frame NED, N:
///
/// F = −c_q |v| v,
///
/// with `coefficient` c_q in N·s²/m² and `air_velocity_world` v the air velocity (m/s, NED).
pub fn body_drag_world(coefficient: f64, air_velocity_world: &Vector3<f64>) -> Vector3<f64> {
    -coefficient * air_velocity_world.norm() * air_velocity_world
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The thrust ratio written out independently of the implementation.
    fn cheeseman_bennett(z_over_r: f64) -> f64 {
        1.0 / (1.0 - 1.0 / (16.0 * z_over_r * z_over_r))
    }

    #[test]
    fn ground_effect_matches_formula() {
        for r in [0.023, 0.1, 0.25] {
            for z_over_r in [0.6, 1.0, 2.0, 5.0] {
                let f = ground_effect_factor(z_over_r * r, r);
                let want = cheeseman_bennett(z_over_r);
                assert!((f - want).abs() < 1e-12, "z/R={z_over_r}: {f} vs {want}");
            }
        }
        // Hand values: z = R → 16/15, z = 2R → 64/63.
        assert!((ground_effect_factor(0.1, 0.1) - 16.0 / 15.0).abs() < 1e-14);
        assert!((ground_effect_factor(0.2, 0.1) - 64.0 / 63.0).abs() < 1e-14);
    }

    #[test]
    fn ground_effect_cap_and_degenerate_inputs() {
        let r = 0.1;
        assert!((GROUND_EFFECT_MAX_FACTOR - cheeseman_bennett(0.5)).abs() < 1e-15);
        for z in [0.05, 0.049, 0.03, 0.0, -1.0, f64::NAN, f64::NEG_INFINITY] {
            assert_eq!(
                ground_effect_factor(z, r),
                GROUND_EFFECT_MAX_FACTOR,
                "z={z}"
            );
        }
        // Just above the cap the formula takes over continuously.
        assert!((ground_effect_factor(0.05 + 1e-12, r) - 4.0 / 3.0).abs() < 1e-9);
        assert_eq!(ground_effect_factor(f64::INFINITY, r), 1.0);
        for bad_r in [0.0, -0.1, f64::NAN, f64::INFINITY] {
            assert_eq!(ground_effect_factor(0.01, bad_r), 1.0);
        }
    }

    #[test]
    fn ground_effect_decreases_monotonically_to_one() {
        let r = 0.12;
        let mut prev = ground_effect_factor(0.0, r);
        for i in 1..=2000 {
            let z = i as f64 * 0.005;
            let f = ground_effect_factor(z, r);
            assert!(f <= prev && f >= 1.0, "z={z}: {f} after {prev}");
            prev = f;
        }
        assert!(prev - 1.0 < 1e-4, "at 10 m: {prev}");
        assert!(ground_effect_factor(1e3, r) - 1.0 < 1e-9);
    }

    #[test]
    fn rotor_drag_hand_values_and_direction() {
        let v = Vector3::new(2.0, -3.0, 5.0);
        let f = rotor_drag_body(0.01, 20.0, &v);
        assert!((f - Vector3::new(-0.4, 0.6, 0.0)).norm() < 1e-15);
        // Opposes the in-plane air velocity, nothing along body z.
        assert!(f.dot(&v) < 0.0);
        assert_eq!(f.z, 0.0);
        assert_eq!(f.x * v.y, f.y * v.x);
        assert_eq!(rotor_drag_body(0.0, 20.0, &v), Vector3::zeros());
        assert_eq!(rotor_drag_body(0.01, 0.0, &v), Vector3::zeros());
    }

    #[test]
    fn body_drag_hand_values_and_direction() {
        let v = Vector3::new(3.0, 0.0, -4.0); // |v| = 5
        let f = body_drag_world(0.02, &v);
        assert!((f - Vector3::new(-0.3, 0.0, 0.4)).norm() < 1e-15);
        assert!((f.norm() - 0.02 * 25.0).abs() < 1e-15);
        assert!((f.normalize() + v.normalize()).norm() < 1e-15);
        assert_eq!(body_drag_world(0.02, &Vector3::zeros()), Vector3::zeros());
    }
}

//! A sine and cosine for the `random` reference that costs a fraction of libm's.
//!
//! The `random` reference evaluates 45 sinusoids per environment step (9 terms at the
//! current time and at the four preview times); through libm's `sin_cos` that was about
//! 40 % of a whole batch step. This version reduces the argument to |r| ≤ π/4 with a
//! three-part π/2 (Cody–Waite) and sums the Taylor series of sin and cos on that interval
//! to beyond double precision, with no branches except the quadrant selection.
//!
//! Accuracy: within 2.5e-16 of libm for |x| ≤ 1e5 rad (tested); the references use
//! |x| < 40 rad. The thesis scenarios keep libm, so their results do not move.

use std::f64::consts::FRAC_2_PI;

/// π/2 = PIO2_HI + PIO2_MID + PIO2_LO, the first two with 33 significant bits so that
/// k·PIO2_HI and k·PIO2_MID are exact for |k| < 2²⁰.
const PIO2_HI: f64 = 1.570_796_326_734_125_6;
const PIO2_MID: f64 = 6.077_100_506_303_966e-11;
const PIO2_LO: f64 = 2.022_266_248_795_950_6e-21;

/// 1.5·2⁵²: adding it rounds a double of magnitude below 2⁵⁰ to an integer.
const ROUNDING_SHIFT: f64 = 6_755_399_441_055_744.0;

/// (−1)ⁿ/(2n+1)! for n = 1..=8: the sine series beyond its linear term.
const SIN_TAYLOR: [f64; 8] = [
    -1.0 / 6.0,
    1.0 / 120.0,
    -1.0 / 5040.0,
    1.0 / 362_880.0,
    -1.0 / 39_916_800.0,
    1.0 / 6_227_020_800.0,
    -1.0 / 1_307_674_368_000.0,
    1.0 / 355_687_428_096_000.0,
];

/// (−1)ⁿ/(2n)! for n = 2..=8: the cosine series beyond 1 − r²/2.
const COS_TAYLOR: [f64; 7] = [
    1.0 / 24.0,
    -1.0 / 720.0,
    1.0 / 40_320.0,
    -1.0 / 3_628_800.0,
    1.0 / 479_001_600.0,
    -1.0 / 87_178_291_200.0,
    1.0 / 20_922_789_888_000.0,
];

/// Horner evaluation of Σ cₖ zᵏ.
#[inline(always)]
fn horner(coefficients: &[f64], z: f64) -> f64 {
    coefficients.iter().rev().fold(0.0, |acc, &c| acc * z + c)
}

/// (sin x, cos x) for x in radians; see the module docs for the accuracy.
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    // Round to the nearest integer by adding and removing 1.5·2⁵² (exact for |x| < 2⁵⁰;
    // `f64::round` is a libm call on baseline x86-64). The quadrant k mod 4 is then the
    // low bits of the shifted sum's mantissa, for negative k too.
    let shifted = x * FRAC_2_PI + ROUNDING_SHIFT;
    let quadrant = shifted.to_bits() & 3;
    let k = shifted - ROUNDING_SHIFT;
    let r = ((x - k * PIO2_HI) - k * PIO2_MID) - k * PIO2_LO;
    let z = r * r;
    // sin r = r + r³ Σ…, the tail evaluated as r·z·P(z) so the leading term stays exact.
    let sin_r = r + r * z * horner(&SIN_TAYLOR, z);
    let cos_r = (1.0 - 0.5 * z) + z * z * horner(&COS_TAYLOR, z);
    // Quadrant q: (sin, cos) = (s, c), (c, −s), (−s, −c), (−c, s); selected without
    // branches so that loops over many arguments vectorize.
    let odd = quadrant & 1 == 1;
    let (sin_abs, cos_abs) = if odd { (cos_r, sin_r) } else { (sin_r, cos_r) };
    let sin_sign = (quadrant & 2) << 62;
    let cos_sign = ((quadrant + 1) & 2) << 62;
    (
        f64::from_bits(sin_abs.to_bits() ^ sin_sign),
        f64::from_bits(cos_abs.to_bits() ^ cos_sign),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    #[test]
    fn matches_libm_over_the_range_the_references_use_and_beyond() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        let mut worst: f64 = 0.0;
        for k in 0..1_000_000 {
            let bound = if k % 2 == 0 { 40.0 } else { 1e5 };
            let x: f64 = rng.random_range(-bound..bound);
            let (s, c) = sin_cos(x);
            let (s_ref, c_ref) = x.sin_cos();
            worst = worst.max((s - s_ref).abs()).max((c - c_ref).abs());
        }
        eprintln!("worst difference from libm {worst:e}");
        assert!(worst <= 2.5e-16, "worst difference from libm {worst:e}");
    }

    #[test]
    fn exact_at_quadrant_points_and_odd_even() {
        assert_eq!(sin_cos(0.0), (0.0, 1.0));
        for k in -8..=8 {
            let x = k as f64 * std::f64::consts::FRAC_PI_2;
            let (s, c) = sin_cos(x);
            let (s_ref, c_ref) = x.sin_cos();
            assert!(
                (s - s_ref).abs() < 1e-16 && (c - c_ref).abs() < 1e-16,
                "x = {x}"
            );
        }
        for x in [0.3, 1.1, 2.9, 17.5] {
            let (s, c) = sin_cos(x);
            let (s_neg, c_neg) = sin_cos(-x);
            assert_eq!(s_neg, -s);
            assert_eq!(c_neg, c);
        }
    }
}

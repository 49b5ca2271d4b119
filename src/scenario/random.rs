//! The `random` scenario: a seeded, smooth, feasible random reference.

use super::trig;
use super::warp::{lift, time_warp};
use super::{held_after, start_position, RefPoint, Scenario};
use crate::simd::with_avx2;
use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use std::f64::consts::{FRAC_PI_2, PI};

/// Sinusoids per axis.
const TERMS: usize = 3;
/// Safety margin applied to every bound below.
const MARGIN: f64 = 0.95;
/// Times that [`RandomSmooth::positions`] evaluates together (one AVX2 vector of f64).
const LANES: usize = 4;

/// One sinusoid a (sin(ω s + φ) − sin φ), zero at s = 0. Amplitude m, frequency rad/s.
/// (Drawn per axis; evaluated from [`TermLanes`].)
#[derive(Clone, Copy, Debug, PartialEq)]
struct Term {
    amp: f64,
    omega: f64,
    phase: f64,
    /// a sin φ, the value at s = 0 (precomputed).
    offset: f64,
}

/// The envelope a `random` reference is drawn within (the `random_max_speed`,
/// `random_max_accel` and `random_max_frequency` keywords). The defaults are the ones
/// `random` has always used; a wider envelope asks for faster, harder references (the
/// thesis scenarios reach 2.4 m/s and 4.5 m/s² per horizontal axis, at up to 2.1 rad/s,
/// and stay gentle vertically). Speed and acceleration bound the two horizontal axes; the
/// vertical axis keeps at most the default bounds (a climb at 6 m/s² asks more thrust than
/// the airframe has). In the ±3 m horizontal range, speed needs frequency:
/// |v| ≤ 1.5 m × ω_max per axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RandomLimits {
    /// Speed bound per horizontal axis, m/s (vertical: the smaller of it and the default).
    pub max_speed: f64,
    /// Acceleration bound per horizontal axis, m/s² (vertical: as for the speed).
    pub max_accel: f64,
    /// Highest sinusoid frequency, rad/s (drawn uniformly from 0.3 rad/s up to it).
    pub max_frequency: f64,
}

impl Default for RandomLimits {
    fn default() -> Self {
        Self {
            max_speed: RandomSmooth::MAX_SPEED,
            max_accel: RandomSmooth::MAX_ACCEL,
            max_frequency: RandomSmooth::MAX_FREQUENCY,
        }
    }
}

impl RandomLimits {
    /// Refuses a bound that is not a finite positive number.
    pub fn validate(&self) -> crate::error::Result<()> {
        for (name, v, unit) in [
            ("random_max_speed", self.max_speed, "m/s"),
            ("random_max_accel", self.max_accel, "m/s²"),
            ("random_max_frequency", self.max_frequency, "rad/s"),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(crate::error::Error::InvalidParameter(format!(
                    "{name} must be a finite bound > 0 {unit}, got {v}"
                )));
            }
        }
        if self.max_frequency <= RandomSmooth::MIN_FREQUENCY {
            return Err(crate::error::Error::InvalidParameter(format!(
                "random_max_frequency must be above the lowest frequency, {} rad/s, got {}",
                RandomSmooth::MIN_FREQUENCY,
                self.max_frequency
            )));
        }
        Ok(())
    }
}

/// `random`: p(s) = p0 + Σₖ aₖ (sin(ωₖ s + φₖ) − sin φₖ) per axis (NED, m), three sinusoids
/// per axis with random amplitudes, frequencies and phases, through the warped time s(t)
/// ([`super::time_warp`]), so it starts at rest at p0 = (0, 0, −1). The vertical sinusoids
/// have φ = −π/2, i.e. altitude 1 + Σ aₖ(1 − cos ωₖ s): the reference never descends below
/// its 1 m start.
///
/// Feasible by construction, for all t: |x|, |y| ≤ 3 m; altitude in [1, 4] m; per-axis
/// |velocity| and |acceleration| within [`RandomLimits`] (by default
/// [`RandomSmooth::MAX_SPEED`] and [`RandomSmooth::MAX_ACCEL`]).
/// Amplitudes are scaled so that, per axis, 2Σ|a| fits the position range,
/// Σ|a|ω² ≤ the acceleration bound and 2Σ|a|ω ≤ it too (the bound on q'·s̈ in the warp
/// transient, where s̈ ≤ 1/τ = 2/s); then |v| ≤ Σ|a|ω ≤ 1.5 m/s. Since
/// |p̈| ≤ Σ|a|ω²·ṡ² + Σ|a|ω·s̈ is convex in e^(−t/τ), it is bounded by the larger endpoint.
///
/// Lasts 10 s; after that the reference holds the final point at rest. Same generator
/// state → identical trajectory.
#[derive(Clone, Debug, PartialEq)]
pub struct RandomSmooth {
    /// The nine terms, x axis first.
    terms: TermLanes,
}

impl RandomSmooth {
    /// Duration, s.
    pub const DURATION: f64 = 10.0;
    /// Default per-axis speed bound, m/s.
    pub const MAX_SPEED: f64 = 2.0;
    /// Default per-axis acceleration bound, m/s².
    pub const MAX_ACCEL: f64 = 3.0;
    /// Lowest sinusoid frequency, rad/s.
    pub const MIN_FREQUENCY: f64 = 0.3;
    /// Default highest sinusoid frequency, rad/s.
    pub const MAX_FREQUENCY: f64 = 1.6;
    /// Horizontal bound, m: |x|, |y| ≤ this.
    pub const MAX_HORIZONTAL: f64 = 3.0;
    /// Altitude range (−z), m.
    pub const ALTITUDE: (f64, f64) = (0.5, 4.0);

    /// Draws a reference from `rng` (9 terms × 3 numbers, plus one scale per axis) within
    /// the default limits.
    pub fn new(rng: &mut impl Rng) -> Self {
        Self::within(rng, &RandomLimits::default())
    }

    /// Draws a reference from `rng` within `limits` (the same draws from `rng` whatever the
    /// limits: only the amplitudes' scale depends on them).
    pub fn within(rng: &mut impl Rng, limits: &RandomLimits) -> Self {
        let p0 = start_position();
        let mut axes = [[Term {
            amp: 0.0,
            omega: 0.0,
            phase: 0.0,
            offset: 0.0,
        }; TERMS]; 3];
        for (axis, terms) in axes.iter_mut().enumerate() {
            for term in terms.iter_mut() {
                term.amp = rng.random_range(0.2..1.0);
                term.omega = rng.random_range(Self::MIN_FREQUENCY..limits.max_frequency);
                term.phase = rng.random_range(0.0..2.0 * PI);
            }
            // Position budget: half the excursion allowed on this axis.
            let half_range = if axis < 2 {
                Self::MAX_HORIZONTAL
            } else {
                Self::ALTITUDE.1 - (-p0.z)
            } / 2.0;
            let sum_a: f64 = terms.iter().map(|t| t.amp).sum();
            let sum_aw: f64 = terms.iter().map(|t| t.amp * t.omega).sum();
            let sum_aw2: f64 = terms.iter().map(|t| t.amp * t.omega * t.omega).sum();
            // The limits widen the horizontal axes; the vertical one keeps the defaults.
            let (max_speed, max_accel) = if axis < 2 {
                (limits.max_speed, limits.max_accel)
            } else {
                (
                    limits.max_speed.min(Self::MAX_SPEED),
                    limits.max_accel.min(Self::MAX_ACCEL),
                )
            };
            let limit = (half_range / sum_a)
                .min(max_speed / sum_aw)
                .min(max_accel / sum_aw2)
                .min(max_accel * super::WARP_TAU / sum_aw);
            let scale = MARGIN * limit * rng.random_range(0.5..1.0);
            for term in terms.iter_mut() {
                term.amp *= scale;
                if axis == 2 {
                    // z = −1 − Σ a(1 − cos ωs): climbs only.
                    term.amp = -term.amp;
                    term.phase = -FRAC_PI_2;
                }
                term.offset = term.amp * term.phase.sin();
            }
        }
        let terms = axes.as_flattened();
        let lanes = TermLanes {
            amp: std::array::from_fn(|j| terms[j].amp),
            omega: std::array::from_fn(|j| terms[j].omega),
            phase: std::array::from_fn(|j| terms[j].phase),
            offset: std::array::from_fn(|j| terms[j].offset),
        };
        Self { terms: lanes }
    }

    /// Draws a reference from a `ChaCha8Rng` seeded with `seed`.
    pub fn from_seed(seed: u64) -> Self {
        Self::new(&mut rand_chacha::ChaCha8Rng::seed_from_u64(seed))
    }

    fn at(&self, t: f64) -> RefPoint {
        let w = time_warp(t);
        let mut terms = [[0.0; 3 * TERMS]; 3];
        term_derivatives(&self.terms, w[0], &mut terms);
        let [values, rates, curvatures] = &terms;
        let mut q = start_position();
        let mut dq = Vector3::zeros();
        let mut ddq = Vector3::zeros();
        for i in 0..3 {
            for j in TERMS * i..TERMS * (i + 1) {
                q[i] += values[j];
                dq[i] += rates[j];
                ddq[i] += curvatures[j];
            }
        }
        lift(q, dq, ddq, w)
    }
}

with_avx2!(
    /// `out` = each term's value and its first two derivatives with respect to s at warped
    /// time `s`, for the nine terms laid out as in [`TermLanes`].
    term_derivatives => term_derivatives_at(lanes: &TermLanes, s: f64, out: &mut [[f64; 3 * TERMS]; 3])
);

/// a (sin(ω s + φ) − sin φ), a ω cos(ω s + φ) and −a ω² sin(ω s + φ) for every term, in one
/// loop over the terms that the compiler vectorizes.
#[inline(always)]
fn term_derivatives_at(lanes: &TermLanes, s: f64, out: &mut [[f64; 3 * TERMS]; 3]) {
    let [values, rates, curvatures] = out;
    for j in 0..3 * TERMS {
        let (amp, omega) = (lanes.amp[j], lanes.omega[j]);
        let (sn, cs) = trig::sin_cos(omega * s + lanes.phase[j]);
        let aw = amp * omega;
        values[j] = amp * sn - lanes.offset[j];
        rates[j] = aw * cs;
        curvatures[j] = -aw * omega * sn;
    }
}

with_avx2!(
    /// `values[LANES·j + k]` = term j's value at warped time `s[k]`, for the nine terms
    /// (x, y, z axes, three each) laid out as in [`TermLanes`].
    term_values => term_values_at(lanes: &TermLanes, s: &[f64; LANES], values: &mut [f64; 3 * TERMS * LANES])
);

/// The nine terms' parameters as arrays, axis-major (x terms, then y, then z).
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct TermLanes {
    /// Amplitudes a, m.
    amp: [f64; 3 * TERMS],
    /// Frequencies ω, rad per second of warped time.
    omega: [f64; 3 * TERMS],
    /// Phases φ, rad.
    phase: [f64; 3 * TERMS],
    /// a sin φ, each term's value at s = 0, m.
    offset: [f64; 3 * TERMS],
}

/// Every term's value at each of `LANES` warped times, with the operations of
/// [`term_derivatives_at`] in the same order, so each value equals its value there bit for
/// bit. The inner loop runs over the times with one term's parameters, which the compiler
/// turns into one vector per term.
#[inline(always)]
fn term_values_at(lanes: &TermLanes, s: &[f64; LANES], values: &mut [f64; 3 * TERMS * LANES]) {
    for (j, row) in values.chunks_exact_mut(LANES).enumerate() {
        let (amp, omega, phase, offset) = (
            lanes.amp[j],
            lanes.omega[j],
            lanes.phase[j],
            lanes.offset[j],
        );
        for (value, &s) in row.iter_mut().zip(s) {
            *value = amp * trig::sin_cos(omega * s + phase).0 - offset;
        }
    }
}

impl Scenario for RandomSmooth {
    fn name(&self) -> &str {
        "random"
    }
    fn duration(&self) -> f64 {
        Self::DURATION
    }
    fn reference(&self, t: f64) -> RefPoint {
        held_after(Self::DURATION, t, |t| self.at(t))
    }
    fn position(&self, t: f64) -> Vector3<f64> {
        let mut p = [Vector3::zeros()];
        self.positions(&[t], &mut p);
        p[0]
    }
    fn positions(&self, times: &[f64], out: &mut [Vector3<f64>]) {
        debug_assert_eq!(times.len(), out.len());
        for (times, out) in times.chunks(LANES).zip(out.chunks_mut(LANES)) {
            let mut s = [0.0; LANES];
            for (s, &t) in s.iter_mut().zip(times) {
                *s = time_warp(t.min(Self::DURATION))[0];
            }
            let mut values = [0.0; 3 * TERMS * LANES];
            term_values(&self.terms, &s, &mut values);
            // Summed per axis in the order `at` uses.
            for (k, p) in out.iter_mut().enumerate() {
                let mut q = start_position();
                for i in 0..3 {
                    for j in 0..TERMS {
                        q[i] += values[LANES * (TERMS * i + j) + k];
                    }
                }
                *p = q;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::testutil::*;

    #[test]
    fn derivatives_match_finite_differences() {
        for seed in 0..20 {
            let sc = RandomSmooth::from_seed(seed);
            check_derivatives(&sc, sample_times(RandomSmooth::DURATION));
        }
    }

    #[test]
    fn position_is_the_reference_position_bit_for_bit() {
        for seed in 0..20 {
            let sc = RandomSmooth::from_seed(seed);
            for i in 0..=1200 {
                let t = i as f64 * 0.01 + 0.003;
                assert_eq!(
                    sc.position(t),
                    sc.reference(t).position,
                    "seed {seed} t={t}"
                );
            }
        }
    }

    #[test]
    fn positions_are_the_reference_positions_bit_for_bit() {
        // Groups of one to nine times (a partial group of four included), past the end too.
        for seed in 0..20 {
            let sc = RandomSmooth::from_seed(seed);
            for count in 1..=9 {
                let times: Vec<f64> = (0..count)
                    .map(|k| 0.003 + 1.37 * (seed as f64) + 0.41 * k as f64)
                    .collect();
                let mut out = vec![Vector3::zeros(); count];
                sc.positions(&times, &mut out);
                for (p, &t) in out.iter().zip(&times) {
                    let expected = sc.reference(t).position;
                    assert_eq!(
                        p.map(f64::to_bits),
                        expected.map(f64::to_bits),
                        "seed {seed} t={t}"
                    );
                }
            }
        }
    }

    #[test]
    fn starts_at_rest_and_lasts_10_s() {
        for seed in 0..20 {
            let sc = RandomSmooth::from_seed(seed);
            check_starts_at_rest(&sc);
            assert_eq!(sc.duration(), 10.0);
            assert_eq!(sc.name(), "random");
        }
    }

    #[test]
    fn same_seed_same_trajectory_other_seed_differs() {
        let (a, b, c) = (
            RandomSmooth::from_seed(7),
            RandomSmooth::from_seed(7),
            RandomSmooth::from_seed(8),
        );
        let mut max_diff: f64 = 0.0;
        for i in 0..=100 {
            let t = i as f64 * 0.1;
            assert_eq!(a.reference(t), b.reference(t));
            max_diff = max_diff.max((a.reference(t).position - c.reference(t).position).norm());
        }
        assert!(max_diff > 1e-3, "seeds 7 and 8 gave the same reference");
    }

    /// The largest per-axis speed and acceleration over 300 seeded references within
    /// `limits`, each checked against the flight volume and the limits.
    fn check_feasible(limits: &RandomLimits) -> (f64, f64) {
        let (mut max_speed, mut max_accel): (f64, f64) = (0.0, 0.0);
        for seed in 0..300 {
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
            let sc = RandomSmooth::within(&mut rng, limits);
            for i in 0..=2000 {
                let t = i as f64 * 0.0055;
                let r = sc.reference(t);
                let alt = -r.position.z;
                assert!(r.position.x.abs() <= 3.0, "seed {seed} t={t}: {r:?}");
                assert!(r.position.y.abs() <= 3.0, "seed {seed} t={t}: {r:?}");
                assert!((0.5..=4.0).contains(&alt), "seed {seed} t={t}: {r:?}");
                assert!(
                    r.velocity.amax() <= limits.max_speed,
                    "seed {seed} t={t}: {r:?}"
                );
                assert!(
                    r.acceleration.amax() <= limits.max_accel,
                    "seed {seed} t={t}: {r:?}"
                );
                // The vertical axis keeps the default bounds.
                assert!(r.velocity.z.abs() <= 2.0, "seed {seed} t={t}: {r:?}");
                assert!(r.acceleration.z.abs() <= 3.0, "seed {seed} t={t}: {r:?}");
                max_speed = max_speed.max(r.velocity.amax());
                max_accel = max_accel.max(r.acceleration.amax());
            }
        }
        (max_speed, max_accel)
    }

    #[test]
    fn feasible_and_inside_flight_volume_over_many_seeds() {
        let (max_speed, _) = check_feasible(&RandomLimits::default());
        // not degenerate: the references do move
        assert!(max_speed > 0.3, "max speed {max_speed}");
    }

    #[test]
    fn wider_limits_give_faster_references_that_stay_within_them() {
        let (speed, accel) = check_feasible(&RandomLimits::default());
        let wide = RandomLimits {
            max_speed: 3.0,
            max_accel: 6.0,
            max_frequency: 3.0,
        };
        let (wide_speed, wide_accel) = check_feasible(&wide);
        // The thesis scenarios reach 2.4 m/s and 4.5 m/s² per axis: the wide envelope covers
        // them, the default one does not.
        assert!(speed < 2.0 && accel < 3.0, "{speed} {accel}");
        assert!(
            wide_speed > 2.4 && wide_accel > 4.5,
            "{wide_speed} {wide_accel}"
        );
        // Same draws from the generator: the default limits reproduce `new`.
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        assert_eq!(
            RandomSmooth::within(&mut rng, &RandomLimits::default()),
            RandomSmooth::from_seed(3)
        );
    }

    #[test]
    fn limits_that_are_not_finite_positive_bounds_are_refused() {
        for (speed, accel, frequency) in [
            (0.0, 3.0, 1.6),
            (2.0, -1.0, 1.6),
            (f64::NAN, 3.0, 1.6),
            (2.0, f64::INFINITY, 1.6),
            (2.0, 3.0, 0.3),
            (2.0, 3.0, f64::NAN),
        ] {
            let limits = RandomLimits {
                max_speed: speed,
                max_accel: accel,
                max_frequency: frequency,
            };
            let err = limits.validate().unwrap_err().to_string();
            assert!(err.contains("random_max_"), "{err}");
        }
        assert!(RandomLimits::default().validate().is_ok());
    }
}

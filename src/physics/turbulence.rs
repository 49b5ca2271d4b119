//! Dryden turbulence, MIL-F-8785C low-altitude form (h < 1000 ft), generated at the physics
//! rate (DESIGN §8, `PlantEffects::turbulence`).
//!
//! With airspeed V, scale lengths L and intensities σ from [`dryden_scales`], the gust
//! components in the wind-aligned axes ([`wind_axes`]) are white noise shaped by
//!
//! - H_u(s) = σ_u √(2L_u/(πV)) / (1 + (L_u/V) s), so R_u(τ) = σ_u² e^{−Vτ/L_u};
//! - H_v(s) = σ_v √(L_v/(πV)) (1 + √3 (L_v/V) s) / (1 + (L_v/V) s)², so
//!   R_v(τ) = σ_v² (1 − Vτ/(2L_v)) e^{−Vτ/L_v}; H_w likewise with L_w, σ_w.
//!
//! **Discretization (exact for any step h).** Each filter runs on a *unit-variance* state and
//! its output is scaled by σ, so a change of σ between steps does not disturb the state.
//! With T = L/V, k = h/T, a = e^{−k} and n, n₁, n₂ independent standard normals:
//!
//! - u: x ← a x + √(1 − a²) n (exact AR(1) sample of the Ornstein–Uhlenbeck process
//!   T ẋ = −x + √(2T) ξ); output σ_u x.
//! - v, w: the cascade T ẋ₁ = −x₁ + √(2T) ξ, T ẋ₂ = −x₂ + x₁, whose output
//!   y = x₂ + √3 (x₁ − x₂) = (1 + √3 T s) x₂ has the transfer function of H_v. Its stationary
//!   covariance is P = [[1, ½], [½, ½]] and Var y = 2, so the output is σ y / √2. One step
//!   is x ← Φ x + L_Q (n₁, n₂) with Φ = e^{Ah} = a [[1, 0], [k, 1]] and L_Q the Cholesky
//!   factor of the exact noise covariance Q = ∫₀^h e^{As} B Bᵀ e^{Aᵀs} ds, i.e.
//!   Q₁₁ = γ(1, 2k), Q₁₂ = γ(2, 2k)/2, Q₂₂ = γ(3, 2k)/4 (γ the lower incomplete gamma
//!   function), which solves the discrete Lyapunov equation P = Φ P Φᵀ + Q exactly.
//!
//! The stationary distribution is therefore preserved exactly for any h, T and σ (also when
//! they vary from step to step, as the altitude and airspeed do), and the sampled
//! autocorrelation equals R(τ) at every multiple of h.

use std::f64::consts::SQRT_2;

use nalgebra::{Matrix3, Vector3};
use rand::Rng;
use rand_distr::StandardNormal;

/// Lowest airspeed, m/s, used for the frozen-turbulence (Taylor) time scales T = L/V: a
/// hovering vehicle in still air still sees turbulence evolve on the time scale L / 1 m/s.
pub const MIN_AIRSPEED: f64 = 1.0;

const FT: f64 = 0.3048;
/// MIL-F-8785C low-altitude model altitude range, ft.
const MIN_ALTITUDE_FT: f64 = 10.0;
const MAX_ALTITUDE_FT: f64 = 1000.0;
/// Horizontal steady wind below which the gust axes point north, m/s.
const CALM_WIND: f64 = 0.1;

/// Dryden scale lengths (m) and intensities (m/s), order (u, v, w).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DrydenScales {
    /// L_u, L_v, L_w, m.
    pub length: [f64; 3],
    /// σ_u, σ_v, σ_w, m/s.
    pub sigma: [f64; 3],
}

/// MIL-F-8785C low-altitude scales at altitude `altitude_m` (m above the ground; clamped to
/// [10, 1000] ft, NaN taken as 10 ft) for the vertical intensity `intensity` σ_w (m/s, ≥ 0):
/// with h in ft, L_w = h, L_u = L_v = h / (0.177 + 0.000823 h)^1.2 (converted to m),
/// σ_u = σ_v = σ_w / (0.177 + 0.000823 h)^0.4.
pub fn dryden_scales(altitude_m: f64, intensity: f64) -> DrydenScales {
    let h = if altitude_m.is_nan() {
        MIN_ALTITUDE_FT
    } else {
        (altitude_m / FT).clamp(MIN_ALTITUDE_FT, MAX_ALTITUDE_FT)
    };
    let d = 0.177 + 0.000823 * h;
    let l_uv = h / d.powf(1.2) * FT;
    let s_uv = intensity / d.powf(0.4);
    DrydenScales {
        length: [l_uv, l_uv, h * FT],
        sigma: [s_uv, s_uv, intensity],
    }
}

/// Frozen-turbulence airspeed of a hovering vehicle, m/s: the steady wind speed
/// max(|wind|, [`MIN_AIRSPEED`]) (`steady_wind_world` NED, m/s; NaN gives the minimum).
pub fn turbulence_airspeed(steady_wind_world: &[f64; 3]) -> f64 {
    Vector3::from(*steady_wind_world).norm().max(MIN_AIRSPEED)
}

/// Rotation from the gust axes (u, v, w) to world NED: columns u along the horizontal
/// steady-wind direction (north when the horizontal wind is below 0.1 m/s), v horizontal to
/// its right (u rotated +90° about down), w down. Right-handed, so gust_world = R · gust.
pub fn wind_axes(steady_wind_world: &[f64; 3]) -> Matrix3<f64> {
    let (n, e) = (steady_wind_world[0], steady_wind_world[1]);
    let speed = n.hypot(e);
    let (c, s) = if speed >= CALM_WIND {
        (n / speed, e / speed)
    } else {
        (1.0, 0.0)
    };
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

/// Lower incomplete gamma function γ(n, x) for n = 1, 2, 3 and x ≥ 0, accurate for small x
/// (power series) and large x (closed form (n−1)! (1 − e^{−x} Σ_{j<n} x^j/j!)).
fn lower_gamma(n: u32, x: f64) -> f64 {
    if x <= 2.0 {
        // γ(n, x) = x^n e^{−x} Σ_j x^j / (n (n+1) … (n+j)).
        let (mut term, mut sum) = (1.0 / n as f64, 0.0);
        for j in 1..60 {
            sum += term;
            term *= x / (n + j) as f64;
            if term < 1e-17 * sum {
                break;
            }
        }
        x.powi(n as i32) * (-x).exp() * sum
    } else {
        let (mut partial, mut t, mut fact) = (0.0, 1.0, 1.0);
        for j in 0..n {
            partial += t;
            t *= x / (j + 1) as f64;
            if j > 0 {
                fact *= j as f64;
            }
        }
        fact * (1.0 - (-x).exp() * partial)
    }
}

/// Cholesky factor (l11, l21, l22) of the one-step noise covariance Q of the unit-variance
/// second-order cascade for k = h/T.
fn cascade_noise(k: f64) -> (f64, f64, f64) {
    let x = 2.0 * k;
    let (q11, q12, q22) = (
        lower_gamma(1, x),
        lower_gamma(2, x) / 2.0,
        lower_gamma(3, x) / 4.0,
    );
    if q11 <= 0.0 {
        return (0.0, 0.0, 0.0);
    }
    let l11 = q11.sqrt();
    let l21 = q12 / l11;
    (l11, l21, (q22 - l21 * l21).max(0.0).sqrt())
}

/// The coefficients of one filter step (see the module documentation for the exact
/// discretization).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DrydenStep {
    u_decay: f64,
    u_noise: f64,
    /// Per cascade (v, w): k = V h / L, a = e^(−k), and the noise factor (l11, l21, l22).
    cascade: [[f64; 5]; 2],
}

impl DrydenStep {
    /// Coefficients of one step of `h` seconds at `scales` and `airspeed` (m/s, raised to
    /// [`MIN_AIRSPEED`]); h ≤ 0 or NaN leaves the state unchanged but for no noise.
    pub fn new(h: f64, scales: &DrydenScales, airspeed: f64) -> Self {
        let h = if h.is_nan() { 0.0 } else { h.max(0.0) };
        let v_air = airspeed.max(MIN_AIRSPEED);
        let k = h * v_air / scales.length[0];
        let cascade = std::array::from_fn(|i| {
            let k = h * v_air / scales.length[i + 1];
            let (l11, l21, l22) = cascade_noise(k);
            [k, (-k).exp(), l11, l21, l22]
        });
        Self {
            u_decay: (-k).exp(),
            u_noise: (-(-2.0 * k).exp_m1()).sqrt(),
            cascade,
        }
    }
}

/// State of the three Dryden shaping filters (unit variance; see the module documentation).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct DrydenGust {
    u: f64,
    v: [f64; 2],
    w: [f64; 2],
}

impl DrydenGust {
    /// Zero filter state: the gust starts at zero and becomes stationary after a few T.
    pub fn new() -> Self {
        Self::default()
    }

    /// Draws the filter state from its stationary distribution, so the gust is statistically
    /// steady from the first step. The state is normalized, so the distribution does not
    /// depend on `scales` or `airspeed` (kept for a uniform call signature). Draws five
    /// standard normals.
    pub fn reset<R: Rng + ?Sized>(&mut self, rng: &mut R, _scales: &DrydenScales, _airspeed: f64) {
        self.u = rng.sample(StandardNormal);
        for x in [&mut self.v, &mut self.w] {
            let (n1, n2): (f64, f64) = (rng.sample(StandardNormal), rng.sample(StandardNormal));
            // Cholesky factor of P = [[1, ½], [½, ½]] is [[1, 0], [½, ½]].
            *x = [n1, 0.5 * (n1 + n2)];
        }
    }

    /// Advances the filters by `h` seconds (h ≤ 0 or NaN: no change of state) at airspeed
    /// `airspeed` (m/s, raised to [`MIN_AIRSPEED`]) and returns the gust (u, v, w), m/s, in the
    /// wind axes of [`wind_axes`] (u longitudinal, v lateral, w down). Always draws five
    /// standard normals, whatever the intensity; σ = 0 gives exactly zero.
    pub fn step<R: Rng + ?Sized>(
        &mut self,
        rng: &mut R,
        h: f64,
        scales: &DrydenScales,
        airspeed: f64,
    ) -> Vector3<f64> {
        self.step_with(rng, &DrydenStep::new(h, scales, airspeed), scales)
    }

    /// [`DrydenGust::step`] with the step's coefficients computed beforehand (they depend
    /// only on h, the scale lengths and the airspeed, so a caller may reuse them).
    pub fn step_with<R: Rng + ?Sized>(
        &mut self,
        rng: &mut R,
        c: &DrydenStep,
        scales: &DrydenScales,
    ) -> Vector3<f64> {
        let n: [f64; 5] = std::array::from_fn(|_| rng.sample(StandardNormal));
        self.u = c.u_decay * self.u + c.u_noise * n[0];
        for (x, stage, n1, n2) in [
            (&mut self.v, &c.cascade[0], n[1], n[2]),
            (&mut self.w, &c.cascade[1], n[3], n[4]),
        ] {
            let [k, a, l11, l21, l22] = *stage;
            *x = [
                a * x[0] + l11 * n1,
                a * (k * x[0] + x[1]) + l21 * n1 + l22 * n2,
            ];
        }
        self.output(scales)
    }

    /// The current gust (u, v, w), m/s, wind axes, for intensities `scales.sigma`.
    pub fn output(&self, scales: &DrydenScales) -> Vector3<f64> {
        let shaped = |x: &[f64; 2]| (x[1] + 3f64.sqrt() * (x[0] - x[1])) / SQRT_2;
        Vector3::new(
            scales.sigma[0] * self.u,
            scales.sigma[1] * shaped(&self.v),
            scales.sigma[2] * shaped(&self.w),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    const LAGS: [f64; 4] = [0.25, 0.5, 1.0, 2.0];

    /// Normalized autocorrelations of the spec's transfer functions, x = Vτ/L.
    fn reference_rho(component: usize, x: f64) -> f64 {
        if component == 0 {
            (-x).exp()
        } else {
            (1.0 - x / 2.0) * (-x).exp()
        }
    }

    /// Runs `n` steps from a stationary reset and returns, per component, the relative
    /// variance error and the autocorrelation errors at `LAGS` · T (T = L/V).
    fn statistics(seed: u64, alt: f64, sigma_w: f64, v: f64, h: f64, n: usize) -> [[f64; 5]; 3] {
        let scales = dryden_scales(alt, sigma_w);
        let lags: [[usize; 4]; 3] = std::array::from_fn(|c| {
            LAGS.map(|f| (f * scales.length[c] / v / h).round().max(1.0) as usize)
        });
        let ring = lags.iter().flatten().max().unwrap() + 1;
        let mut buf = vec![Vector3::zeros(); ring];
        let (mut sq, mut prod) = ([0.0; 3], [[0.0; 4]; 3]);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut gust = DrydenGust::new();
        gust.reset(&mut rng, &scales, v);
        for t in 0..n {
            let g = gust.step(&mut rng, h, &scales, v);
            buf[t % ring] = g;
            for c in 0..3 {
                sq[c] += g[c] * g[c];
                for (i, &lag) in lags[c].iter().enumerate() {
                    if t >= lag {
                        prod[c][i] += g[c] * buf[(t - lag) % ring][c];
                    }
                }
            }
        }
        std::array::from_fn(|c| {
            let var = sq[c] / n as f64;
            let mut out = [var / scales.sigma[c].powi(2) - 1.0, 0.0, 0.0, 0.0, 0.0];
            for (i, &lag) in lags[c].iter().enumerate() {
                let rho = prod[c][i] / (n - lag) as f64 / var;
                let x = lag as f64 * h * v / scales.length[c];
                out[i + 1] = rho - reference_rho(c, x);
            }
            out
        })
    }

    /// Prints every component's errors; asserts ±5 % variance, ±0.05 ρ for `asserted`.
    fn check(errors: [[f64; 5]; 3], asserted: &[usize]) {
        for (c, e) in errors.iter().enumerate() {
            println!(
                "component {c}: variance {:+.4}, ρ errors {:+.4?}",
                e[0],
                &e[1..]
            );
        }
        for &c in asserted {
            let e = errors[c];
            assert!(
                e[0].abs() < 0.05 && e[1..].iter().all(|r| r.abs() < 0.05),
                "{c}: {e:?}"
            );
        }
    }

    #[test]
    fn stationary_statistics_fine_step() {
        check(statistics(1, 2.0, 1.5, 20.0, 0.005, 4_000_000), &[0, 1, 2]);
    }

    #[test]
    fn stationary_statistics_hover_airspeed() {
        // V = 2 m/s: T_w = 1.5 s is well resolved by 10⁴ s; T_u = T_v = 11.5 s is not, so
        // u and v are printed but only w is asserted here.
        check(statistics(2, 2.0, 1.0, 2.0, 0.005, 2_000_000), &[2]);
    }

    #[test]
    fn stationary_statistics_coarse_step() {
        // h = 0.1 s is 0.66 T_w: an Euler discretization would be far off.
        check(statistics(3, 2.0, 0.8, 20.0, 0.1, 1_000_000), &[0, 1, 2]);
    }

    #[test]
    fn reset_draws_stationary_state() {
        let scales = dryden_scales(5.0, 1.0);
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        let (n, mut sq0, mut sq1) = (200_000, Vector3::zeros(), Vector3::zeros());
        for _ in 0..n {
            let mut gust = DrydenGust::new();
            gust.reset(&mut rng, &scales, 3.0);
            let g0 = gust.output(&scales);
            let g1 = gust.step(&mut rng, 0.3, &scales, 3.0);
            sq0 += g0.component_mul(&g0);
            sq1 += g1.component_mul(&g1);
        }
        for c in 0..3 {
            for sq in [sq0[c], sq1[c]] {
                let rel = sq / n as f64 / scales.sigma[c].powi(2) - 1.0;
                assert!(rel.abs() < 0.02, "component {c}: {rel}");
            }
        }
    }

    #[test]
    fn scales_hand_values() {
        let close = |a: f64, b: f64| (a - b).abs() < 1e-9 * b.max(1.0);
        // 2 m is below 10 ft: clamped to h = 10 ft.
        let s = dryden_scales(2.0, 1.0);
        assert!(close(s.length[0], 23.054800611602) && s.length[0] == s.length[1]);
        assert!(close(s.length[2], 3.048));
        assert!(close(s.sigma[0], 1.962978167331) && s.sigma[0] == s.sigma[1]);
        assert_eq!(s.sigma[2], 1.0);
        let s = dryden_scales(100.0, 0.5);
        assert!(close(s.length[0], 262.794137166) && close(s.length[2], 100.0));
        assert!(close(s.sigma[0], 0.689988567659) && s.sigma[2] == 0.5);
        // At and above 1000 ft the model is isotropic.
        let s = dryden_scales(500.0, 2.0);
        assert!(s.length.iter().all(|&l| close(l, 304.8)));
        assert!(s.sigma.iter().all(|&x| close(x, 2.0)));
        assert_eq!(dryden_scales(f64::NAN, 1.0), dryden_scales(0.0, 1.0));
    }

    #[test]
    fn deterministic_per_seed_and_zero_intensity() {
        let run = |seed: u64, sigma: f64| {
            let scales = dryden_scales(3.0, sigma);
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let mut gust = DrydenGust::new();
            gust.reset(&mut rng, &scales, 2.0);
            (0..500)
                .map(|_| gust.step(&mut rng, 0.01, &scales, 2.0))
                .collect::<Vec<_>>()
        };
        assert_eq!(run(7, 1.0), run(7, 1.0));
        assert_ne!(run(7, 1.0), run(8, 1.0));
        assert!(run(7, 0.0).iter().all(|g| *g == Vector3::zeros()));
    }

    #[test]
    fn incomplete_gamma_matches_quadrature() {
        for n in 1..=3 {
            for x in [1e-4, 0.01, 0.3, 1.0, 1.99, 2.01, 5.0, 40.0] {
                // Composite Simpson of t^(n−1) e^{−t} over [0, x].
                let m = 20_000;
                let f = |t: f64| t.powi(n - 1) * (-t).exp();
                let dt = x / m as f64;
                let weight = |i: usize| {
                    if i == 0 || i == m {
                        1.0
                    } else {
                        [2.0, 4.0][i % 2]
                    }
                };
                let s: f64 = (0..=m).map(|i| weight(i) * f(i as f64 * dt)).sum();
                let want = s * dt / 3.0;
                let got = lower_gamma(n as u32, x);
                assert!(
                    (got - want).abs() < 1e-10 * want,
                    "γ({n}, {x}) = {got} vs {want}"
                );
            }
        }
    }

    #[test]
    fn wind_axes_and_airspeed() {
        assert_eq!(wind_axes(&[0.05, 0.05, 3.0]), Matrix3::identity());
        let r = wind_axes(&[0.0, 4.0, 1.0]); // wind toward east
        assert!((r.column(0) - Vector3::new(0.0, 1.0, 0.0)).norm() < 1e-15);
        assert!((r.column(1) - Vector3::new(-1.0, 0.0, 0.0)).norm() < 1e-15);
        let r = wind_axes(&[3.0, -4.0, 0.0]);
        assert!((r * Vector3::x() - Vector3::new(0.6, -0.8, 0.0)).norm() < 1e-15);
        assert!((r.transpose() * r - Matrix3::identity()).norm() < 1e-15);
        assert!((r.determinant() - 1.0).abs() < 1e-15);
        assert_eq!(r * Vector3::z(), Vector3::z());
        assert_eq!(turbulence_airspeed(&[0.0; 3]), MIN_AIRSPEED);
        assert_eq!(turbulence_airspeed(&[3.0, 0.0, 4.0]), 5.0);
    }
}

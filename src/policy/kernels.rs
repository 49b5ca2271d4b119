//! The two inner loops of an MLP forward pass: an affine map y = b + Wᵀx and an activation
//! applied in place. Both are written so that the compiler vectorizes them over the
//! outputs with no reordering of any sum: each output accumulates its products in input
//! order, with a separate multiply and add (no fused multiply-add). The AVX2 build of the
//! same code, chosen at run time where the CPU has it, therefore gives the same bits as
//! the baseline build, and one machine gives the same floats whatever the batch size.

use crate::simd::with_avx2;

/// Outputs accumulated in registers at a time (8 AVX2 registers of 8 floats; 16 SSE2
/// registers of 4 in the baseline build).
pub(crate) const BLOCK: usize = 64;

/// Packs input-major weights (`weights[i·n + j]` multiplies input i into output j, n
/// outputs) so that each block of [`BLOCK`] outputs has its weights contiguous, input by
/// input, and the outputs past the last full block follow, input by input: the order in
/// which [`affine`] reads them, one sequential stream per layer.
pub(crate) fn pack(weights: &[f32], inputs: usize, outputs: usize) -> Vec<f32> {
    let full = outputs - outputs % BLOCK;
    let mut packed = Vec::with_capacity(weights.len());
    for start in (0..full).step_by(BLOCK) {
        for i in 0..inputs {
            packed.extend_from_slice(&weights[i * outputs + start..i * outputs + start + BLOCK]);
        }
    }
    for i in 0..inputs {
        packed.extend_from_slice(&weights[i * outputs + full..(i + 1) * outputs]);
    }
    packed
}

with_avx2!(
    /// y = b + Σ_i x_i w_i, where w_i is the column of input i, from weights laid out by
    /// [`pack`] (`x.len() · y.len()` values); `bias.len()` must be `y.len()`.
    affine => affine_blocked(packed: &[f32], bias: &[f32], x: &[f32], y: &mut [f32])
);

/// The affine map in blocks of [`BLOCK`] outputs held in a local array (registers), each
/// block running over every input; the outputs past the last full block run one by one.
#[inline(always)]
fn affine_blocked(packed: &[f32], bias: &[f32], x: &[f32], y: &mut [f32]) {
    debug_assert_eq!(packed.len(), x.len() * y.len());
    debug_assert_eq!(bias.len(), y.len());
    let (n, m) = (y.len(), x.len());
    let full = n - n % BLOCK;
    for (block, weights) in packed[..full * m].chunks_exact(BLOCK * m).enumerate() {
        let start = block * BLOCK;
        let mut acc = [0.0f32; BLOCK];
        acc.copy_from_slice(&bias[start..start + BLOCK]);
        for (&xi, column) in x.iter().zip(weights.chunks_exact(BLOCK)) {
            for (a, &w) in acc.iter_mut().zip(column) {
                *a += w * xi;
            }
        }
        y[start..].iter_mut().zip(&acc).for_each(|(o, a)| *o = *a);
    }
    affine_tail(&packed[full * m..], &bias[full..], x, &mut y[full..]);
}

/// The outputs past the last full block, one by one in input order.
#[inline(always)]
fn affine_tail(packed_tail: &[f32], bias_tail: &[f32], x: &[f32], tail: &mut [f32]) {
    if tail.is_empty() {
        return;
    }
    tail.copy_from_slice(bias_tail);
    for (&xi, column) in x.iter().zip(packed_tail.chunks_exact(tail.len())) {
        for (a, &w) in tail.iter_mut().zip(column) {
            *a += w * xi;
        }
    }
}

/// Observations the batch kernel takes at a time: each weight it loads serves all of them.
pub(crate) const ROWS: usize = 4;
/// Outputs per row the batch kernel holds in registers (4 rows × 16 = 8 AVX2 registers,
/// leaving the others to the weights and inputs: 4 × 32 spills to the stack).
const SUB: usize = 16;

with_avx2!(
    /// [`affine`] for [`ROWS`] inputs at once: `x` holds them row by row (`ROWS · m`
    /// values), `y` receives theirs (`ROWS · n`, n = `bias.len()`). Each output is the same
    /// sum in the same order as [`affine`]'s for its row, so the results are equal bit for
    /// bit; the weights are read once for all the rows instead of once per row.
    affine_rows => affine_rows_blocked(packed: &[f32], bias: &[f32], x: &[f32], y: &mut [f32])
);

#[inline(always)]
fn affine_rows_blocked(packed: &[f32], bias: &[f32], x: &[f32], y: &mut [f32]) {
    debug_assert_eq!(x.len() % ROWS, 0);
    debug_assert_eq!(y.len(), ROWS * bias.len());
    let (n, m) = (bias.len(), x.len() / ROWS);
    let full = n - n % BLOCK;
    for (block, weights) in packed[..full * m].chunks_exact(BLOCK * m).enumerate() {
        for part in 0..BLOCK / SUB {
            let start = block * BLOCK + part * SUB;
            let mut acc = [[0.0f32; SUB]; ROWS];
            for row in acc.iter_mut() {
                row.copy_from_slice(&bias[start..start + SUB]);
            }
            for (i, column) in weights.chunks_exact(BLOCK).enumerate() {
                let w = &column[part * SUB..(part + 1) * SUB];
                for (r, row) in acc.iter_mut().enumerate() {
                    let xi = x[r * m + i];
                    for (a, &wk) in row.iter_mut().zip(w) {
                        *a += wk * xi;
                    }
                }
            }
            for (r, row) in acc.iter().enumerate() {
                y[r * n + start..r * n + start + SUB].copy_from_slice(row);
            }
        }
    }
    for r in 0..ROWS {
        let (xr, yr) = (&x[r * m..(r + 1) * m], &mut y[r * n + full..(r + 1) * n]);
        affine_tail(&packed[full * m..], &bias[full..], xr, yr);
    }
}

with_avx2!(
    /// tanh applied in place.
    tanh_in_place => tanh_slice(values: &mut [f32])
);

#[inline(always)]
fn tanh_slice(values: &mut [f32]) {
    for v in values.iter_mut() {
        *v = tanh_f32(*v);
    }
}

/// max(x, 0) applied in place.
pub(crate) fn relu_in_place(values: &mut [f32]) {
    for v in values.iter_mut() {
        *v = v.max(0.0);
    }
}

/// tanh(x) in single precision without branches (so that loops over it vectorize), to
/// within 2e-7 of the exact value for every finite x (a unit test holds it to f64's tanh).
///
/// |x| < 1/8: the odd Taylor polynomial to x⁹ (truncation below 1e-12). Otherwise
/// tanh|x| = (1 − e)/(1 + e) with e = exp(−2|x|), |x| capped at 9, where tanh is 1 to
/// single precision. The sign is copied from x.
#[inline(always)]
pub(crate) fn tanh_f32(x: f32) -> f32 {
    let a = x.abs().min(9.0);
    let a2 = a * a;
    let series = a
        * (1.0
            + a2 * (-1.0 / 3.0 + a2 * (2.0 / 15.0 + a2 * (-17.0 / 315.0 + a2 * (62.0 / 2835.0)))));
    let e = exp_nonpositive(-2.0 * a);
    let closed = (1.0 - e) / (1.0 + e);
    let t = if a < 0.125 { series } else { closed };
    t.copysign(x)
}

/// exp(y) for y in [−18, 0] without branches: y = k ln2 + r with k = round(y / ln2) and
/// |r| ≤ ln2/2 (ln 2 split in two parts so that k ln2 is exact enough), e^r by its Taylor
/// polynomial to r⁷ (truncation below 6e-9, relative), and 2^k from its exponent bits.
#[inline(always)]
fn exp_nonpositive(y: f32) -> f32 {
    const LOG2_E: f32 = std::f32::consts::LOG2_E;
    const LN2_HI: f32 = 0.693_359_4;
    const LN2_LO: f32 = -2.121_944_4e-4;
    // Adding and taking away 1.5·2²³ rounds to the nearest integer.
    const ROUND: f32 = 12_582_912.0;
    let k = (y * LOG2_E + ROUND) - ROUND;
    let r = (y - k * LN2_HI) - k * LN2_LO;
    let p = 1.0
        + r * (1.0
            + r * (0.5
                + r * (1.0 / 6.0
                    + r * (1.0 / 24.0
                        + r * (1.0 / 120.0 + r * (1.0 / 720.0 + r * (1.0 / 5040.0)))))));
    let scale = f32::from_bits((((k as i32) + 127) << 23) as u32);
    p * scale
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tanh_matches_the_exact_function() {
        let mut worst = 0.0f64;
        let mut x = -20.0f64;
        while x <= 20.0 {
            let approx = tanh_f32(x as f32) as f64;
            let exact = (x as f32 as f64).tanh();
            worst = worst.max((approx - exact).abs());
            x += 1.0e-4;
        }
        for x in [
            0.0f32, 1e-30, -1e-30, 1e-6, 0.125, -0.125, 0.12499999, 9.0, 1e30, -1e30,
        ] {
            worst = worst.max((tanh_f32(x) as f64 - (x as f64).tanh()).abs());
        }
        assert!(worst < 2e-7, "largest error {worst:e}");
        assert_eq!(tanh_f32(-0.0).to_bits(), (-0.0f32).to_bits());
    }

    #[test]
    fn exp_matches_the_exact_function() {
        let mut worst = 0.0f64;
        let mut y = -18.0f64;
        while y <= 0.0 {
            let exact = (y as f32 as f64).exp();
            worst = worst.max(((exp_nonpositive(y as f32) as f64) - exact).abs() / exact);
            y += 1.0e-4;
        }
        assert!(worst < 4e-7, "largest relative error {worst:e}");
    }

    /// Reference affine map in f64 with the weights' layout spelt out.
    fn affine_f64(weights: &[f32], bias: &[f32], x: &[f32], n: usize) -> Vec<f64> {
        (0..n)
            .map(|j| {
                bias[j] as f64
                    + x.iter()
                        .enumerate()
                        .map(|(i, &xi)| weights[i * n + j] as f64 * xi as f64)
                        .sum::<f64>()
            })
            .collect()
    }

    #[test]
    fn affine_matches_a_plain_sum_and_a_sequential_one_bit_for_bit() {
        for (inputs, outputs) in [(34, 256), (256, 256), (256, 4), (7, 70), (3, 1), (5, 128)] {
            let weights: Vec<f32> = (0..inputs * outputs)
                .map(|k| ((k * 7919 % 1000) as f32 / 1000.0 - 0.5) * 0.3)
                .collect();
            let bias: Vec<f32> = (0..outputs).map(|j| (j as f32 * 0.37).sin()).collect();
            let x: Vec<f32> = (0..inputs).map(|i| (i as f32 * 1.3).cos() * 2.0).collect();
            let packed = pack(&weights, inputs, outputs);
            let mut y = vec![0.0f32; outputs];
            affine(&packed, &bias, &x, &mut y);
            let exact = affine_f64(&weights, &bias, &x, outputs);
            for (a, e) in y.iter().zip(&exact) {
                assert!((*a as f64 - e).abs() < 1e-5 * (1.0 + e.abs()), "{a} vs {e}");
            }
            let mut baseline = vec![0.0f32; outputs];
            affine_blocked(&packed, &bias, &x, &mut baseline);
            assert_eq!(y, baseline);
            // Output by output in input order, as the kernels promise.
            let sequential: Vec<f32> = (0..outputs)
                .map(|j| {
                    x.iter()
                        .enumerate()
                        .fold(bias[j], |acc, (i, &xi)| acc + weights[i * outputs + j] * xi)
                })
                .collect();
            assert_eq!(y, sequential);
            // Four rows at once: each row's outputs equal the single-row kernel's.
            let xs: Vec<f32> = (0..ROWS * inputs)
                .map(|k| ((k * 13 % 97) as f32 / 97.0 - 0.5) * 3.0)
                .collect();
            let mut ys = vec![0.0f32; ROWS * outputs];
            affine_rows(&packed, &bias, &xs, &mut ys);
            for r in 0..ROWS {
                let mut one = vec![0.0f32; outputs];
                affine(&packed, &bias, &xs[r * inputs..(r + 1) * inputs], &mut one);
                assert_eq!(&ys[r * outputs..(r + 1) * outputs], &one[..], "row {r}");
            }
        }
    }
}

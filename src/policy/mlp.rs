//! A dense multilayer perceptron policy in single precision: the input clipped to a box,
//! affine layers with an activation after every layer but the last, and the output
//! clipped to the action box. Observations and actions are the environment's (for
//! rotorgym's tasks, the observation of `env::observation` and actions in [−1, 1]⁴).

use rayon::prelude::*;

use super::kernels::{affine, affine_rows, pack, relu_in_place, tanh_in_place, ROWS};
use crate::error::{Error, Result};

/// The activation after each hidden layer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Activation {
    /// tanh (Stable-Baselines3's and CleanRL's default for PPO).
    Tanh,
    /// max(x, 0).
    Relu,
}

impl Activation {
    /// Parses `"tanh"` or `"relu"`.
    pub fn parse(name: &str) -> Result<Self> {
        match name {
            "tanh" => Ok(Self::Tanh),
            "relu" => Ok(Self::Relu),
            other => Err(Error::InvalidParameter(format!(
                "unknown activation {other:?}: expected \"tanh\" or \"relu\""
            ))),
        }
    }

    fn apply(self, values: &mut [f32]) {
        match self {
            Self::Tanh => tanh_in_place(values),
            Self::Relu => relu_in_place(values),
        }
    }
}

/// One affine layer y = b + Wᵀx.
#[derive(Debug, Clone, PartialEq)]
pub struct DenseLayer {
    inputs: usize,
    outputs: usize,
    /// The weights as given, input-major (`weights[i · outputs + j]`).
    weights: Vec<f32>,
    /// The weights in the order the kernel reads them (`kernels::pack`).
    packed: Vec<f32>,
    bias: Vec<f32>,
}

impl DenseLayer {
    /// A layer from its input-major weights (`inputs · outputs` values; `weights[i ·
    /// outputs + j]` multiplies input i into output j, the layout of a numpy `(inputs,
    /// outputs)` array for `x @ W` and the transpose of a PyTorch `Linear.weight`) and its
    /// bias (`outputs` values); every value must be finite.
    pub fn new(inputs: usize, outputs: usize, weights: Vec<f32>, bias: Vec<f32>) -> Result<Self> {
        if inputs == 0 || outputs == 0 {
            return Err(Error::InvalidParameter(format!(
                "a dense layer needs at least one input and one output, got {inputs} x {outputs}"
            )));
        }
        if weights.len() != inputs * outputs {
            return Err(Error::InvalidParameter(format!(
                "a {inputs} x {outputs} layer needs {} weights, got {}",
                inputs * outputs,
                weights.len()
            )));
        }
        if bias.len() != outputs {
            return Err(Error::InvalidParameter(format!(
                "a layer with {outputs} outputs needs {outputs} biases, got {}",
                bias.len()
            )));
        }
        if !weights.iter().chain(&bias).all(|v| v.is_finite()) {
            return Err(Error::InvalidParameter(
                "layer weights and biases must be finite".into(),
            ));
        }
        Ok(Self {
            inputs,
            outputs,
            packed: pack(&weights, inputs, outputs),
            weights,
            bias,
        })
    }

    /// The weights, input-major: `weights()[i · outputs + j]` multiplies input i into
    /// output j.
    pub fn weights(&self) -> &[f32] {
        &self.weights
    }

    /// The bias, one value per output.
    pub fn bias(&self) -> &[f32] {
        &self.bias
    }

    /// Number of inputs.
    pub fn inputs(&self) -> usize {
        self.inputs
    }

    /// Number of outputs.
    pub fn outputs(&self) -> usize {
        self.outputs
    }
}

/// A box [low, high] per component; `low ≤ high`, infinite ends allowed.
#[derive(Debug, Clone, PartialEq)]
struct Bounds {
    low: Vec<f32>,
    high: Vec<f32>,
}

impl Bounds {
    fn new(what: &str, dim: usize, low: Vec<f32>, high: Vec<f32>) -> Result<Self> {
        if low.len() != dim || high.len() != dim {
            return Err(Error::InvalidParameter(format!(
                "{what} bounds need {dim} values each, got {} and {}",
                low.len(),
                high.len()
            )));
        }
        if let Some(i) = (0..dim).find(|&i| low[i].is_nan() || high[i].is_nan() || low[i] > high[i])
        {
            return Err(Error::InvalidParameter(format!(
                "{what} bounds of component {i} are [{}, {}]: the lower bound must not exceed the upper",
                low[i], high[i]
            )));
        }
        Ok(Self { low, high })
    }

    fn unbounded(dim: usize) -> Self {
        Self {
            low: vec![f32::NEG_INFINITY; dim],
            high: vec![f32::INFINITY; dim],
        }
    }

    fn clip_into(&self, values: &[f32], out: &mut [f32]) {
        for (((o, &v), &lo), &hi) in out.iter_mut().zip(values).zip(&self.low).zip(&self.high) {
            *o = v.max(lo).min(hi);
        }
    }
}

/// Working memory of one forward pass (two activations of the widest layer).
#[derive(Debug, Clone)]
pub struct MlpScratch {
    front: Vec<f32>,
    back: Vec<f32>,
}

/// A dense MLP policy: clip(obs, input box) → layers (activation between them) → clip to
/// the output box.
#[derive(Debug, Clone, PartialEq)]
pub struct MlpPolicy {
    layers: Vec<DenseLayer>,
    hidden_activation: Activation,
    input: Bounds,
    output: Bounds,
}

/// Rows per parallel task of a batch: large enough that a task outweighs its scheduling.
const ROWS_PER_TASK: usize = 32;

impl MlpPolicy {
    /// A policy from its layers (each layer's inputs equal to the previous one's outputs),
    /// the activation after every hidden layer, an optional input box (the observation is
    /// clipped to it first; `None` for none) and an optional output box (`None`: unclipped).
    pub fn new(
        layers: Vec<DenseLayer>,
        hidden_activation: Activation,
        input_bounds: Option<(Vec<f32>, Vec<f32>)>,
        output_bounds: Option<(Vec<f32>, Vec<f32>)>,
    ) -> Result<Self> {
        let (first, last) = match (layers.first(), layers.last()) {
            (Some(f), Some(l)) => (f.inputs, l.outputs),
            _ => {
                return Err(Error::InvalidParameter(
                    "an MLP policy needs at least one layer".into(),
                ))
            }
        };
        if let Some(k) = (1..layers.len()).find(|&k| layers[k].inputs != layers[k - 1].outputs) {
            return Err(Error::InvalidParameter(format!(
                "layer {k} takes {} inputs but layer {} gives {} outputs",
                layers[k].inputs,
                k - 1,
                layers[k - 1].outputs
            )));
        }
        let input = match input_bounds {
            Some((lo, hi)) => Bounds::new("input", first, lo, hi)?,
            None => Bounds::unbounded(first),
        };
        let output = match output_bounds {
            Some((lo, hi)) => Bounds::new("output", last, lo, hi)?,
            None => Bounds::unbounded(last),
        };
        Ok(Self {
            layers,
            hidden_activation,
            input,
            output,
        })
    }

    /// Length of an observation.
    pub fn input_dim(&self) -> usize {
        self.layers[0].inputs
    }

    /// Length of an action.
    pub fn output_dim(&self) -> usize {
        self.layers[self.layers.len() - 1].outputs
    }

    /// Number of layers.
    pub fn depth(&self) -> usize {
        self.layers.len()
    }

    /// The layers, first to last.
    pub fn layers(&self) -> &[DenseLayer] {
        &self.layers
    }

    /// The activation after every layer but the last.
    pub fn hidden_activation(&self) -> Activation {
        self.hidden_activation
    }

    /// The box the observation is clipped to, `(low, high)` (infinite where unbounded).
    pub fn input_box(&self) -> (&[f32], &[f32]) {
        (&self.input.low, &self.input.high)
    }

    /// The box the action is clipped to, `(low, high)` (infinite where unbounded).
    pub fn output_box(&self) -> (&[f32], &[f32]) {
        (&self.output.low, &self.output.high)
    }

    /// Working memory for [`Self::act_into`].
    pub fn scratch(&self) -> MlpScratch {
        self.scratch_for(1)
    }

    /// Working memory for `rows` observations at a time.
    fn scratch_for(&self, rows: usize) -> MlpScratch {
        let widest = rows
            * self
                .layers
                .iter()
                .map(|l| l.inputs.max(l.outputs))
                .max()
                .unwrap_or(0);
        MlpScratch {
            front: vec![0.0; widest],
            back: vec![0.0; widest],
        }
    }

    fn check_observation(&self, obs: &[f32], row: Option<usize>) -> Result<()> {
        let at = row.map(|r| format!(" (row {r})")).unwrap_or_default();
        if obs.len() != self.input_dim() {
            return Err(Error::InvalidObservation(format!(
                "expected {} values{at}, got {}",
                self.input_dim(),
                obs.len()
            )));
        }
        if let Some(i) = obs.iter().position(|v| !v.is_finite()) {
            return Err(Error::InvalidObservation(format!(
                "component {i}{at} is {}: observations must be finite",
                obs[i]
            )));
        }
        Ok(())
    }

    /// The action for one observation, written to `action` (length [`Self::output_dim`]).
    /// A wrong length or a non-finite value is refused.
    pub fn act_into(
        &self,
        obs: &[f32],
        scratch: &mut MlpScratch,
        action: &mut [f32],
    ) -> Result<()> {
        self.check_observation(obs, None)?;
        if action.len() != self.output_dim() {
            return Err(Error::InvalidParameter(format!(
                "the action buffer needs {} values, got {}",
                self.output_dim(),
                action.len()
            )));
        }
        self.forward(obs, scratch, action);
        Ok(())
    }

    /// Forward pass of a checked observation.
    fn forward(&self, obs: &[f32], scratch: &mut MlpScratch, action: &mut [f32]) {
        let MlpScratch { front, back } = scratch;
        let n_in = self.input_dim();
        self.input.clip_into(obs, &mut front[..n_in]);
        let last = self.layers.len() - 1;
        for (k, layer) in self.layers.iter().enumerate() {
            let (x, y) = (&front[..layer.inputs], &mut back[..layer.outputs]);
            affine(&layer.packed, &layer.bias, x, y);
            if k < last {
                self.hidden_activation.apply(y);
            }
            std::mem::swap(front, back);
        }
        self.output.clip_into(&front[..self.output_dim()], action);
    }

    /// Forward pass of [`ROWS`] checked observations (row-major) at once, into their
    /// actions (row-major); each row's action equals [`Self::forward`]'s bit for bit.
    fn forward_rows(&self, obs: &[f32], scratch: &mut MlpScratch, actions: &mut [f32]) {
        let MlpScratch { front, back } = scratch;
        let (n_in, n_out) = (self.input_dim(), self.output_dim());
        for (row, clipped) in obs.chunks_exact(n_in).zip(front.chunks_exact_mut(n_in)) {
            self.input.clip_into(row, clipped);
        }
        let last = self.layers.len() - 1;
        for (k, layer) in self.layers.iter().enumerate() {
            let x = &front[..ROWS * layer.inputs];
            let y = &mut back[..ROWS * layer.outputs];
            affine_rows(&layer.packed, &layer.bias, x, y);
            if k < last {
                self.hidden_activation.apply(y);
            }
            std::mem::swap(front, back);
        }
        for (out, act) in front[..ROWS * n_out]
            .chunks_exact(n_out)
            .zip(actions.chunks_exact_mut(n_out))
        {
            self.output.clip_into(out, act);
        }
    }

    /// Actions for a batch of observations (row-major, `rows × input_dim`) into `actions`
    /// (`rows × output_dim`), rows in parallel on every core. Each row's action is the one
    /// [`Self::act_into`] gives for it, bit for bit. Every row is checked before any is
    /// computed.
    pub fn act_batch(&self, obs: &[f32], actions: &mut [f32]) -> Result<()> {
        let (n_in, n_out) = (self.input_dim(), self.output_dim());
        if obs.len() % n_in != 0 {
            return Err(Error::InvalidObservation(format!(
                "a batch of observations needs a multiple of {n_in} values, got {}",
                obs.len()
            )));
        }
        let rows = obs.len() / n_in;
        if actions.len() != rows * n_out {
            return Err(Error::InvalidParameter(format!(
                "the action buffer of {rows} rows needs {} values, got {}",
                rows * n_out,
                actions.len()
            )));
        }
        for (r, row) in obs.chunks_exact(n_in).enumerate() {
            self.check_observation(row, Some(r))?;
        }
        obs.par_chunks(n_in * ROWS_PER_TASK)
            .zip(actions.par_chunks_mut(n_out * ROWS_PER_TASK))
            .for_each_init(
                || self.scratch_for(ROWS),
                |scratch, (o, a)| {
                    let groups = o.chunks_exact(n_in * ROWS);
                    let (rest_o, rest_a) = (groups.remainder(), a.len() - a.len() % (n_out * ROWS));
                    for (rows, acts) in groups.zip(a.chunks_exact_mut(n_out * ROWS)) {
                        self.forward_rows(rows, scratch, acts);
                    }
                    for (row, act) in rest_o
                        .chunks_exact(n_in)
                        .zip(a[rest_a..].chunks_exact_mut(n_out))
                    {
                        self.forward(row, scratch, act);
                    }
                },
            );
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A deterministic 34-128-70-4 network with weights of a realistic size (full
    /// register blocks and a partial one), with its input-major weights.
    fn network(activation: Activation) -> (MlpPolicy, Vec<Vec<f32>>) {
        let sizes = [34usize, 128, 70, 4];
        let mut raw = Vec::new();
        let mut seed = 12345u64;
        let mut next = move || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 40) as f32 / (1u64 << 24) as f32) - 0.5
        };
        let layers = sizes
            .windows(2)
            .map(|w| {
                let weights: Vec<f32> = (0..w[0] * w[1]).map(|_| next() * 0.4).collect();
                let bias = (0..w[1]).map(|_| next() * 0.2).collect();
                raw.push(weights.clone());
                DenseLayer::new(w[0], w[1], weights, bias).unwrap()
            })
            .collect();
        let policy = MlpPolicy::new(
            layers,
            activation,
            Some((vec![-3.0; 34], vec![3.0; 34])),
            Some((vec![-1.0; 4], vec![1.0; 4])),
        )
        .unwrap();
        (policy, raw)
    }

    /// The same forward pass in f64 with the standard library's tanh.
    fn reference(policy: &MlpPolicy, raw: &[Vec<f32>], obs: &[f32]) -> Vec<f64> {
        let mut x: Vec<f64> = obs
            .iter()
            .zip(&policy.input.low)
            .zip(&policy.input.high)
            .map(|((&v, &lo), &hi)| v.clamp(lo, hi) as f64)
            .collect();
        for (k, l) in policy.layers.iter().enumerate() {
            let mut y: Vec<f64> = (0..l.outputs)
                .map(|j| {
                    l.bias[j] as f64
                        + (0..l.inputs)
                            .map(|i| raw[k][i * l.outputs + j] as f64 * x[i])
                            .sum::<f64>()
                })
                .collect();
            if k + 1 < policy.layers.len() {
                for v in &mut y {
                    *v = match policy.hidden_activation {
                        Activation::Tanh => v.tanh(),
                        Activation::Relu => v.max(0.0),
                    };
                }
            }
            x = y;
        }
        x.iter().map(|v| v.clamp(-1.0, 1.0)).collect()
    }

    fn observation(k: usize) -> Vec<f32> {
        (0..34)
            .map(|i| ((i * 31 + k * 17) as f32 * 0.61).sin() * 4.0)
            .collect()
    }

    #[test]
    fn forward_matches_a_double_precision_reference() {
        for activation in [Activation::Tanh, Activation::Relu] {
            let (policy, raw) = network(activation);
            let mut scratch = policy.scratch();
            for k in 0..50 {
                let obs = observation(k);
                let mut action = [0.0f32; 4];
                policy.act_into(&obs, &mut scratch, &mut action).unwrap();
                for (a, e) in action.iter().zip(reference(&policy, &raw, &obs)) {
                    assert!((*a as f64 - e).abs() < 2e-5, "{a} vs {e}");
                }
            }
        }
    }

    #[test]
    fn batch_rows_equal_single_calls_bit_for_bit() {
        let (policy, _) = network(Activation::Tanh);
        // 103 rows: tasks of 32, groups of 4 rows and 3 left over one by one.
        let rows = 103;
        let obs: Vec<f32> = (0..rows).flat_map(observation).collect();
        let mut batch = vec![0.0f32; rows * 4];
        policy.act_batch(&obs, &mut batch).unwrap();
        let mut scratch = policy.scratch();
        for r in 0..rows {
            let mut one = [0.0f32; 4];
            policy
                .act_into(&obs[34 * r..34 * (r + 1)], &mut scratch, &mut one)
                .unwrap();
            assert_eq!(
                one.map(f32::to_bits),
                [0, 1, 2, 3].map(|c| batch[4 * r + c].to_bits())
            );
        }
    }

    #[test]
    fn bad_input_is_refused_with_the_reason() {
        let (policy, _) = network(Activation::Tanh);
        let mut scratch = policy.scratch();
        let mut action = [0.0f32; 4];
        let err = policy
            .act_into(&[0.0; 33], &mut scratch, &mut action)
            .unwrap_err();
        assert!(err.to_string().contains("expected 34 values"), "{err}");
        let mut obs = observation(0);
        obs[5] = f32::NAN;
        let err = policy
            .act_into(&obs, &mut scratch, &mut action)
            .unwrap_err();
        assert!(err.to_string().contains("component 5"), "{err}");
        let mut batch = vec![0.0f32; 8];
        let two: Vec<f32> = observation(0).into_iter().chain(obs).collect();
        let err = policy.act_batch(&two, &mut batch).unwrap_err();
        assert!(err.to_string().contains("row 1"), "{err}");
        assert!(MlpPolicy::new(vec![], Activation::Tanh, None, None).is_err());
        let l0 = DenseLayer::new(2, 3, vec![0.0; 6], vec![0.0; 3]).unwrap();
        let l1 = DenseLayer::new(2, 1, vec![0.0; 2], vec![0.0; 1]).unwrap();
        let err = MlpPolicy::new(vec![l0, l1], Activation::Tanh, None, None).unwrap_err();
        assert!(err.to_string().contains("layer 1 takes 2 inputs"), "{err}");
        assert!(DenseLayer::new(2, 1, vec![0.0, f32::INFINITY], vec![0.0]).is_err());
        let l = DenseLayer::new(1, 1, vec![1.0], vec![0.0]).unwrap();
        let err = MlpPolicy::new(
            vec![l],
            Activation::Tanh,
            None,
            Some((vec![1.0], vec![-1.0])),
        )
        .unwrap_err();
        assert!(err.to_string().contains("must not exceed"), "{err}");
        assert!(Activation::parse("gelu").is_err());
    }
}

//! An [`MlpPolicy`] as self-contained C99: one header and one source file (with the
//! observation builder of `observation`), float32 throughout, the parameters in `static const` arrays (flash on a microcontroller), two
//! activation buffers of the widest layer on the stack, no allocation and no state, and
//! `tanhf` from `<math.h>` the only library call. The function computes what
//! [`MlpPolicy::act_into`] computes; the sums run input by input, so they round differently
//! from rotorgym's blocked kernels, within single precision.

use std::fmt::Write;

use super::observation;
use crate::policy::{Activation, MlpPolicy};

/// Name of the exported function: `void rotorgym_policy(const float *obs, float *action)`.
pub const C_FUNCTION: &str = "rotorgym_policy";

/// The two files of an exported policy and what they occupy.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CSources {
    /// `rotorgym_policy.h`: the dimensions and the declaration.
    pub header: String,
    /// `rotorgym_policy.c`: the parameters and the function.
    pub source: String,
    /// Bytes of `static const` parameters (weights, biases and the two boxes, float32).
    pub parameter_bytes: usize,
    /// Bytes of activation buffers on the stack during a call (two of the widest layer).
    pub stack_bytes: usize,
}

/// The clip and the affine layer the function calls.
const HELPERS: &str = "static float clip(float v, float low, float high)\n{\n    \
         return v < low ? low : (v > high ? high : v);\n}\n\n\
         /* y = b + x W for an (inputs x outputs) input-major W. */\n\
         static void dense(const float *w, const float *bias, int inputs, int outputs,\n                  \
         const float *x, float *y)\n{\n    \
         for (int j = 0; j < outputs; ++j) {\n        y[j] = bias[j];\n    }\n    \
         for (int i = 0; i < inputs; ++i) {\n        const float xi = x[i];\n        \
         const float *row = w + i * outputs;\n        \
         for (int j = 0; j < outputs; ++j) {\n            y[j] += xi * row[j];\n        }\n    }\n}\n\n";

/// A float32 as a C literal that reads back to the same bits (infinities from `<math.h>`).
fn literal(v: f32) -> String {
    if v == f32::INFINITY {
        "INFINITY".into()
    } else if v == f32::NEG_INFINITY {
        "-INFINITY".into()
    } else {
        format!("{v:e}f")
    }
}

/// `static const float NAME[len] = { ... };`, eight values a line.
fn array(out: &mut String, name: &str, values: &[f32]) {
    let _ = writeln!(out, "static const float {name}[{}] = {{", values.len());
    for row in values.chunks(8) {
        let items: Vec<String> = row.iter().map(|&v| literal(v)).collect();
        let _ = writeln!(out, "    {},", items.join(", "));
    }
    out.push_str("};\n\n");
}

fn header(policy: &MlpPolicy, shape: &str) -> String {
    format!(
        "/* A rotorgym MLP policy ({shape}), exported by rotorgym {version}: float32, no\n \
         * allocation, no state. The observation is rotorgym's (see its documentation for the\n \
         * layout the policy was trained on); the action is clipped to its box. */\n\
         #ifndef ROTORGYM_POLICY_H\n\
         #define ROTORGYM_POLICY_H\n\n\
         #define ROTORGYM_POLICY_OBS_DIM {obs}\n\
         #define ROTORGYM_POLICY_ACTION_DIM {act}\n\n\
         #ifdef __cplusplus\nextern \"C\" {{\n#endif\n\n\
         /* action[ROTORGYM_POLICY_ACTION_DIM] for obs[ROTORGYM_POLICY_OBS_DIM]. */\n\
         void {C_FUNCTION}(const float *obs, float *action);\n\n\
         {observation}\n\
         #ifdef __cplusplus\n}}\n#endif\n\n\
         #endif /* ROTORGYM_POLICY_H */\n",
        version = env!("CARGO_PKG_VERSION"),
        obs = policy.input_dim(),
        act = policy.output_dim(),
        observation = observation::declarations(),
    )
}

/// The function's body: clip, the layers ping-ponging between two buffers, clip.
fn body(policy: &MlpPolicy, out: &mut String) {
    let last = policy.depth() - 1;
    let activation = match policy.hidden_activation() {
        Activation::Tanh => "tanhf(v)",
        Activation::Relu => "(v > 0.0f ? v : 0.0f)",
    };
    let _ = writeln!(
        out,
        "void {C_FUNCTION}(const float *obs, float *action)\n{{\n    \
         float a[WIDEST], b[WIDEST];\n    \
         for (int i = 0; i < {}; ++i) {{\n        \
         a[i] = clip(obs[i], OBS_LOW[i], OBS_HIGH[i]);\n    }}",
        policy.input_dim()
    );
    for (k, layer) in policy.layers().iter().enumerate() {
        let (x, y) = if k % 2 == 0 { ("a", "b") } else { ("b", "a") };
        let _ = writeln!(
            out,
            "    dense(W{k}, B{k}, {}, {}, {x}, {y});",
            layer.inputs(),
            layer.outputs()
        );
        if k < last {
            let _ = writeln!(
                out,
                "    for (int j = 0; j < {}; ++j) {{\n        \
                 const float v = {y}[j];\n        {y}[j] = {activation};\n    }}",
                layer.outputs()
            );
        }
    }
    let result = if last % 2 == 0 { "b" } else { "a" };
    let _ = writeln!(
        out,
        "    for (int j = 0; j < {}; ++j) {{\n        \
         action[j] = clip({result}[j], ACTION_LOW[j], ACTION_HIGH[j]);\n    }}\n}}",
        policy.output_dim()
    );
}

/// `policy` as C99 sources.
pub fn c_sources(policy: &MlpPolicy) -> CSources {
    let widths: Vec<String> = std::iter::once(policy.input_dim())
        .chain(policy.layers().iter().map(|l| l.outputs()))
        .map(|w| w.to_string())
        .collect();
    let activation = match policy.hidden_activation() {
        Activation::Tanh => "tanh",
        Activation::Relu => "relu",
    };
    let shape = format!("{}, {activation}", widths.join(" -> "));
    let widest = policy
        .layers()
        .iter()
        .map(|l| l.inputs().max(l.outputs()))
        .max()
        .unwrap_or(0);
    let mut source = format!(
        "/* A rotorgym MLP policy ({shape}), exported by rotorgym {}. */\n\
         #include \"rotorgym_policy.h\"\n\n#include <math.h>\n\n#define WIDEST {widest}\n\n",
        env!("CARGO_PKG_VERSION")
    );
    let (in_lo, in_hi) = policy.input_box();
    let (out_lo, out_hi) = policy.output_box();
    array(&mut source, "OBS_LOW", in_lo);
    array(&mut source, "OBS_HIGH", in_hi);
    let mut parameters = 2 * (in_lo.len() + out_lo.len());
    for (k, layer) in policy.layers().iter().enumerate() {
        let _ = writeln!(
            source,
            "/* Layer {k}: {} inputs, {} outputs; W{k}[i * {} + j] weighs input i into output j. */",
            layer.inputs(),
            layer.outputs(),
            layer.outputs()
        );
        array(&mut source, &format!("W{k}"), layer.weights());
        array(&mut source, &format!("B{k}"), layer.bias());
        parameters += layer.weights().len() + layer.bias().len();
    }
    array(&mut source, "ACTION_LOW", out_lo);
    array(&mut source, "ACTION_HIGH", out_hi);
    source.push_str(HELPERS);
    body(policy, &mut source);
    source.push('\n');
    observation::definitions(&mut source);
    CSources {
        header: header(policy, &shape),
        source,
        parameter_bytes: 4 * parameters,
        stack_bytes: 2 * 4 * widest,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::policy::DenseLayer;

    #[test]
    fn literals_read_back_to_the_same_bits() {
        for v in [
            0.1f32,
            -1.0 / 3.0,
            1e-38,
            3.4e38,
            f32::MIN_POSITIVE,
            7.0,
            -0.0,
        ] {
            let text = literal(v);
            let back: f32 = text.trim_end_matches('f').parse().unwrap();
            assert_eq!(back.to_bits(), v.to_bits(), "{text}");
        }
        assert_eq!(literal(f32::NEG_INFINITY), "-INFINITY");
    }

    #[test]
    fn sizes_count_every_parameter_and_the_two_buffers() {
        let layer =
            |i: usize, o: usize| DenseLayer::new(i, o, vec![0.5; i * o], vec![0.0; o]).unwrap();
        let policy = MlpPolicy::new(
            vec![layer(34, 64), layer(64, 64), layer(64, 4)],
            Activation::Tanh,
            None,
            Some((vec![-1.0; 4], vec![1.0; 4])),
        )
        .unwrap();
        let c = c_sources(&policy);
        // 6,660 weights and biases, and 2 × (34 + 4) bounds.
        assert_eq!(c.parameter_bytes, 4 * (6_660 + 76));
        assert_eq!(c.stack_bytes, 2 * 4 * 64);
        assert!(c.source.contains("static const float W2[256]"));
        assert!(c.header.contains("#define ROTORGYM_POLICY_OBS_DIM 34"));
        assert!(
            c.source.contains("-INFINITY"),
            "an unbounded input box is written as infinities"
        );
    }
}

//! An [`MlpPolicy`] as an ONNX model (opset 13): input `obs` float32 `[batch, obs_dim]`,
//! output `action` float32 `[batch, action_dim]`, both clips inside the graph
//! (`Max`/`Min` against the boxes; an infinite bound leaves its component alone), each layer
//! a `MatMul` by the input-major weights and an `Add` of the bias, `Tanh` or `Relu` between
//! layers. Field numbers are `onnx.proto`'s.

use super::protobuf::Message;
use crate::policy::{Activation, MlpPolicy};

/// Name of the model's input.
pub const ONNX_INPUT: &str = "obs";
/// Name of the model's output.
pub const ONNX_OUTPUT: &str = "action";
/// The default-domain operator set the model is written against.
pub const ONNX_OPSET: u64 = 13;
/// The ONNX IR version written (that of ONNX 1.10, opset 13's era).
const IR_VERSION: u64 = 8;
/// `TensorProto.DataType.FLOAT`.
const FLOAT: u64 = 1;

/// A float32 initializer `name` of shape `dims`.
fn tensor(name: &str, dims: &[usize], values: &[f32]) -> Message {
    let raw: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
    dims.iter()
        .fold(Message::new(), |m, &d| m.int(1, d as u64))
        .int(2, FLOAT)
        .string(8, name)
        .bytes(9, &raw)
}

/// A float32 graph input or output `[batch, width]`, the batch dimension symbolic.
fn value_info(name: &str, width: usize) -> Message {
    let shape = Message::new()
        .message(1, &Message::new().string(2, "batch"))
        .message(1, &Message::new().int(1, width as u64));
    let tensor_type = Message::new().int(1, FLOAT).message(2, &shape);
    Message::new()
        .string(1, name)
        .message(2, &Message::new().message(1, &tensor_type))
}

/// A node `op(inputs) -> output`.
fn node(op: &str, inputs: &[&str], output: &str) -> Message {
    inputs
        .iter()
        .fold(Message::new(), |m, i| m.string(1, i))
        .string(2, output)
        .string(3, output)
        .string(4, op)
}

/// The serialized ONNX model (`ModelProto`) of `policy`.
pub fn onnx_model(policy: &MlpPolicy) -> Vec<u8> {
    let (obs_dim, act_dim) = (policy.input_dim(), policy.output_dim());
    let (in_lo, in_hi) = policy.input_box();
    let (out_lo, out_hi) = policy.output_box();
    let mut initializers = vec![
        tensor("obs_low", &[obs_dim], in_lo),
        tensor("obs_high", &[obs_dim], in_hi),
    ];
    let mut nodes = vec![
        node("Max", &[ONNX_INPUT, "obs_low"], "obs_above_low"),
        node("Min", &["obs_above_low", "obs_high"], "x0"),
    ];
    let hidden_op = match policy.hidden_activation() {
        Activation::Tanh => "Tanh",
        Activation::Relu => "Relu",
    };
    let last = policy.depth() - 1;
    for (k, layer) in policy.layers().iter().enumerate() {
        let (w, b) = (format!("w{k}"), format!("b{k}"));
        initializers.push(tensor(
            &w,
            &[layer.inputs(), layer.outputs()],
            layer.weights(),
        ));
        initializers.push(tensor(&b, &[layer.outputs()], layer.bias()));
        let (x, product, sum) = (format!("x{k}"), format!("xw{k}"), format!("z{k}"));
        nodes.push(node("MatMul", &[&x, &w], &product));
        nodes.push(node("Add", &[&product, &b], &sum));
        if k < last {
            nodes.push(node(hidden_op, &[&sum], &format!("x{}", k + 1)));
        }
    }
    initializers.push(tensor("action_low", &[act_dim], out_lo));
    initializers.push(tensor("action_high", &[act_dim], out_hi));
    let out = format!("z{last}");
    nodes.push(node("Max", &[&out, "action_low"], "action_above_low"));
    nodes.push(node(
        "Min",
        &["action_above_low", "action_high"],
        ONNX_OUTPUT,
    ));

    let graph = nodes.iter().fold(Message::new(), |g, n| g.message(1, n));
    let graph = initializers
        .iter()
        .fold(graph.string(2, "rotorgym_policy"), |g, t| g.message(5, t))
        .message(11, &value_info(ONNX_INPUT, obs_dim))
        .message(12, &value_info(ONNX_OUTPUT, act_dim));
    Message::new()
        .int(1, IR_VERSION)
        .string(2, "rotorgym")
        .string(3, env!("CARGO_PKG_VERSION"))
        .message(7, &graph)
        .message(8, &Message::new().int(2, ONNX_OPSET))
        .into_bytes()
}

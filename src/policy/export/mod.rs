//! A trained [`MlpPolicy`](super::MlpPolicy) written for use outside rotorgym: as
//! self-contained C99 for a flight controller (`c`) and as an ONNX model for inference
//! runtimes (`onnx`). Both compute what [`MlpPolicy::act_into`](super::MlpPolicy::act_into)
//! computes: the observation clipped to the input box, the layers with the hidden
//! activation between them, the action clipped to the output box.

mod c;
mod onnx;
mod protobuf;

pub use c::{c_sources, CSources, C_FUNCTION};
pub use onnx::{onnx_model, ONNX_INPUT, ONNX_OPSET, ONNX_OUTPUT};

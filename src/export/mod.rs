//! What runs outside rotorgym: a trained [`MlpPolicy`](crate::policy::MlpPolicy) as
//! self-contained C99 for a flight controller (`c`), with the function that builds the
//! environment's observation from a flight controller's state estimate (`observation`),
//! and as an ONNX model for inference runtimes (`onnx`). The policy's code computes what
//! [`MlpPolicy::act_into`](crate::policy::MlpPolicy::act_into) computes: the observation
//! clipped to the input box, the layers with the hidden activation between them, the
//! action clipped to the output box; the observation's what
//! [`write_observation`](crate::env::observation::write_observation) writes.

mod c;
mod observation;
mod onnx;
mod protobuf;

pub use c::{c_sources, CSources, C_FUNCTION};
pub use onnx::{onnx_model, ONNX_INPUT, ONNX_OPSET, ONNX_OUTPUT};

//! Learned policies evaluated natively: a dense multilayer perceptron (`mlp`), for a
//! student distilled from an expert or a policy trained elsewhere, at a cost per
//! observation far below an expert's solve; `export` writes one as C99 or ONNX for use
//! outside rotorgym (on a flight controller, in an inference runtime).

pub mod export;
mod kernels;
mod mlp;

pub use mlp::{Activation, DenseLayer, MlpPolicy, MlpScratch};

//! Learned policies evaluated natively: a dense multilayer perceptron (`mlp`), for a
//! student distilled from an expert or a policy trained elsewhere, at a cost per
//! observation far below an expert's solve.

mod kernels;
mod mlp;

pub use mlp::{Activation, DenseLayer, MlpPolicy, MlpScratch};

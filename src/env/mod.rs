//! Gymnasium-style environments in Rust: configuration, observation, reward, termination,
//! and the reset/step of a single environment. No Python here.

pub mod batch;
pub mod batch_output;
pub mod config;
pub mod episode;
pub mod observation;
pub mod overrides;
pub mod plant;
pub mod randomize;
pub mod recording;
pub mod reward;
mod single;
pub mod task;
pub mod termination;

pub use batch::BatchEnv;
pub use batch_output::{BatchBuffers, BatchOutput, SpareSets, BATCH_FIELDS};
pub use config::{EnvConfig, SensorNoise, MAX_OBSERVATION_DELAY};
pub use episode::{action_to_thrust, thrust_to_action, Episode, Snapshot, StepReport};
pub use observation::OBS_DIM;
pub use overrides::ParamValue;
pub use recording::EnvRecording;
pub use single::Env;
pub use task::Task;

//! The crate's error type. Every variant says what is wrong in words a user can act on.

/// Errors raised by rotorgym.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum Error {
    /// A physical or configuration parameter is out of its valid range.
    #[error("invalid parameter: {0}")]
    InvalidParameter(String),
    /// An action is malformed (wrong length, NaN or infinite).
    #[error("invalid action: {0}")]
    InvalidAction(String),
    /// A state vector is malformed (wrong length or non-finite).
    #[error("invalid state: {0}")]
    InvalidState(String),
    /// An observation handed to a policy is malformed (wrong length, NaN or infinite).
    #[error("invalid observation: {0}")]
    InvalidObservation(String),
    /// The scenario name is not one of the known scenarios.
    #[error("unknown scenario {0:?}: expected one of smooth, helix, lines, spiral, random")]
    UnknownScenario(String),
    /// `step` was called before the first `reset`.
    #[error("step() called before reset(): call reset() first")]
    NotReset,
    /// `step` was called after the episode terminated or was truncated.
    #[error("step() called after the episode ended (terminated or truncated): call reset() first")]
    EpisodeEnded,
    /// A numerical routine (Riccati equation, QP) failed.
    #[error("numerical failure: {0}")]
    Numerical(String),
    /// Writing or streaming a recording failed (rerun logging).
    #[error("recording failed: {0}")]
    Recording(String),
}

/// Result alias using [`Error`].
pub type Result<T> = std::result::Result<T, Error>;

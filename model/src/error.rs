//! The crate's error type; every message names the file, field or value involved.

use std::path::PathBuf;

/// Errors from model construction, training, checkpoints and inference.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    /// A configuration value is invalid.
    #[error("invalid config: {field} = {value}: {reason}")]
    InvalidConfig {
        /// Field name.
        field: &'static str,
        /// Offending value.
        value: String,
        /// Why it is rejected.
        reason: &'static str,
    },
    /// Input data has the wrong shape for the model.
    #[error("shape mismatch in {what}: expected {expected}, got {got}")]
    Shape {
        /// Which buffer or input.
        what: String,
        /// Expected size.
        expected: usize,
        /// Actual size.
        got: usize,
    },
    /// A checkpoint's model config does not match the data or the requested run.
    #[error("{path}: checkpoint {field} = {checkpoint} but data/config has {other}")]
    Mismatch {
        /// Checkpoint file.
        path: PathBuf,
        /// Mismatched field.
        field: String,
        /// Value in the checkpoint.
        checkpoint: String,
        /// Value in the data or the new config.
        other: String,
    },
    /// The periodic evaluation hook failed.
    #[error("evaluation at iteration {iteration} failed: {message}")]
    Eval {
        /// The iteration whose evaluation failed.
        iteration: u64,
        /// What the evaluator reported.
        message: String,
    },
    /// A NaN or infinite value stopped training.
    #[error("non-finite {what} at step {step} (last good checkpoint kept)")]
    NonFinite {
        /// `loss` or `gradient`.
        what: &'static str,
        /// Global gradient step.
        step: u64,
    },
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// File concerned.
        path: PathBuf,
        /// Underlying error.
        source: std::io::Error,
    },
    /// A checkpoint file is malformed.
    #[error("{path}: bad checkpoint: {reason}")]
    Checkpoint {
        /// Checkpoint file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// A prompt layout could not be registered.
    #[error("prompt layout registry: {message}")]
    Registry {
        /// Why (an id already taken).
        message: String,
    },
    /// No training task has any trajectory to sample from.
    #[error("no training data: {0}")]
    NoData(String),
}

impl ModelError {
    /// Wraps an I/O error with its path.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Self::Io {
            path: path.into(),
            source,
        }
    }
}

/// Result alias for this crate.
pub type Result<T, E = ModelError> = std::result::Result<T, E>;

//! Dataset errors: each names the file, field or value at fault.

use std::path::PathBuf;

use thiserror::Error;

/// Something went wrong writing, reading or generating a dataset.
#[derive(Debug, Error)]
pub enum DataError {
    /// A file-system operation failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file or directory involved.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// A file's content does not match the checksum recorded in the manifest.
    #[error("{}: sha256 is {actual}, the manifest records {expected} (file corrupted or replaced)", path.display())]
    Checksum {
        /// The file.
        path: PathBuf,
        /// Recorded checksum.
        expected: String,
        /// Checksum of the bytes on disk.
        actual: String,
    },
    /// A file is not what it should be (missing array, wrong shape or dtype, bad zip).
    #[error("{}: {message}", path.display())]
    Malformed {
        /// The file.
        path: PathBuf,
        /// What is wrong, naming the field.
        message: String,
    },
    /// The output directory exists and is not a dataset: refusing to overwrite it.
    #[error("{}: exists and is not an mpdt dataset (no manifest.json); refusing to overwrite", path.display())]
    NotADataset {
        /// The directory.
        path: PathBuf,
    },
    /// The problem cannot provide what was asked.
    #[error(transparent)]
    Problem(#[from] physics_envs::ProblemError),
    /// An environment refused an action.
    #[error(transparent)]
    Env(#[from] physics_envs::EnvError),
    /// A learner state could not be encoded or read back (it names the file).
    #[error(transparent)]
    Model(#[from] model::ModelError),
    /// A generation request that cannot be served.
    #[error("{0}")]
    Invalid(String),
}

impl DataError {
    /// Wraps an I/O error with the path it happened on.
    pub fn io(path: impl Into<PathBuf>) -> impl FnOnce(std::io::Error) -> Self {
        let path = path.into();
        move |source| DataError::Io { path, source }
    }

    /// A malformed-file error for `path`.
    pub fn malformed(path: impl Into<PathBuf>, message: impl Into<String>) -> Self {
        DataError::Malformed {
            path: path.into(),
            message: message.into(),
        }
    }
}

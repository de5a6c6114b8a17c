//! Errors of the evaluation layer: each names the task, episode, file, line or field at fault.

use std::path::PathBuf;

use physics_envs::{EnvError, ProblemError};
use thiserror::Error;

/// An evaluation, a score computation or a report could not be completed.
#[derive(Debug, Error)]
pub enum EvalError {
    /// The problem could not build an environment.
    #[error(transparent)]
    Problem(#[from] ProblemError),
    /// An environment refused a step (for instance a non-finite action from the policy).
    #[error("task {task}, episode {episode}, step {step}: {source}")]
    Env {
        /// Task index.
        task: usize,
        /// Episode number within the task.
        episode: usize,
        /// Steps already taken in the episode.
        step: usize,
        /// The environment's complaint.
        source: EnvError,
    },
    /// The policy returned the wrong number of action entries.
    #[error(
        "policy returned {got} action entries for {contexts} contexts of action length {act_dim}"
    )]
    PolicyOutput {
        /// Entries returned.
        got: usize,
        /// Contexts passed in.
        contexts: usize,
        /// Action length of the problem.
        act_dim: usize,
    },
    /// The policy itself failed (the adapter wraps its own error as text).
    #[error("policy failed: {0}")]
    Policy(String),
    /// An episode ran past the problem's episode length: the environment has no time limit.
    #[error("task {task}, episode {episode} is still running after {limit} steps (episode_len)")]
    EpisodeOverrun {
        /// Task index.
        task: usize,
        /// Episode number within the task.
        episode: usize,
        /// The problem's episode length.
        limit: usize,
    },
    /// An evaluation input is inconsistent; the message names the field and value.
    #[error("invalid evaluation input: {0}")]
    Input(String),
    /// Every episode of a task faulted, so the task has no usable return.
    #[error("task {task}: all {episodes} episodes ended in a physics fault")]
    AllEpisodesFaulted {
        /// Task index.
        task: usize,
        /// Episodes run.
        episodes: usize,
    },
    /// R_expert = R_random for a task, so its normalised score is undefined.
    #[error("task {task}: normalised score undefined, R_random = R_expert = {value}")]
    UndefinedScore {
        /// Task index.
        task: usize,
        /// The common reference value.
        value: f32,
    },
    /// Reading or writing a file failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// A JSON file or line could not be parsed or written.
    #[error("{}{}: {source}", path.display(), line.map(|l| format!(" line {l}")).unwrap_or_default())]
    Json {
        /// The file.
        path: PathBuf,
        /// 1-based line for JSON-lines files.
        line: Option<usize>,
        /// The parser's message, which names the field.
        source: serde_json::Error,
    },
    /// Stored numbers disagree with each other (a hand-edited or corrupt file).
    #[error("{}: field {field}: {message}", path.display())]
    Inconsistent {
        /// The file.
        path: PathBuf,
        /// The field at fault.
        field: String,
        /// What disagrees, with the values.
        message: String,
    },
    /// Drawing a plot failed.
    #[error("plot {}: {message}", path.display())]
    Plot {
        /// The output file.
        path: PathBuf,
        /// The backend's message.
        message: String,
    },
}

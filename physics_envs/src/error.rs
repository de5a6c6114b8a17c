//! Errors of the environment layer: each names the problem, field or value at fault.

use thiserror::Error;

/// An environment refused a call.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum EnvError {
    /// The action vector has the wrong length.
    #[error("action has {got} entries, the environment expects {expected}")]
    ActionDim {
        /// Entries the environment expects.
        expected: usize,
        /// Entries given.
        got: usize,
    },
    /// A NaN or infinite action entry: stepping on it would poison the episode.
    #[error("action[{index}] = {value} is not finite")]
    NonFiniteAction {
        /// Position in the action vector.
        index: usize,
        /// The offending value.
        value: f32,
    },
    /// `step` was called before `reset`, or after the episode ended.
    #[error("step called on an episode that is not running (call reset first)")]
    NotRunning,
}

/// A problem or one of its assets could not be provided.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ProblemError {
    /// The id is not registered ([`crate::problem_ids`]).
    #[error("unknown problem '{id}' (known: {known})")]
    Unknown {
        /// The id asked for.
        id: String,
        /// The known ids, comma separated.
        known: String,
    },
    /// A registration was refused (the id is taken).
    #[error("problem registry: {0}")]
    Registry(String),
    /// An asset file is malformed.
    #[error("asset {file}: {message}")]
    Asset {
        /// The asset's path under `assets/`.
        file: String,
        /// What is wrong, naming the field.
        message: String,
    },
    /// A task index outside the problem's task list.
    #[error("problem '{problem}' has {count} tasks, task {index} does not exist")]
    TaskIndex {
        /// The problem id.
        problem: String,
        /// Number of tasks.
        count: usize,
        /// The index asked for.
        index: usize,
    },
    /// A reward variant the problem does not define.
    #[error("problem '{problem}' has no '{variant}' reward (available: {available})")]
    RewardVariant {
        /// The problem id.
        problem: String,
        /// The variant asked for.
        variant: String,
        /// The variants it has.
        available: String,
    },
    /// An episode-end rule the problem cannot follow.
    #[error(
        "problem '{problem}' cannot end episodes by '{end}': it has no success test (use time-limit)"
    )]
    EpisodeEnd {
        /// The problem id.
        problem: String,
        /// The rule asked for.
        end: String,
    },
}

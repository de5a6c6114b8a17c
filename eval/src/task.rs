//! What the caller knows about a task before evaluating it: the target return and the score
//! references, both read from the dataset manifest (eval does not depend on data_gen).

use serde::{Deserialize, Serialize};

use crate::ScoreRefs;

/// One task to evaluate.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EvalTask {
    /// Task index in the problem.
    pub index: usize,
    /// Return-to-go at t = 0: the highest return in the task's dataset (manifest `return_max`;
    /// `max_return_as_target_rtg: true` in the paper author's configs, mengsong16/prompt_dt).
    pub target_return: f32,
    /// R_random (manifest `random_return`) and R_expert (the expert manifest's `return_max`).
    pub refs: ScoreRefs,
}

impl EvalTask {
    /// A task whose target return is R_expert, the paper's setting on expert data.
    pub fn expert(index: usize, refs: ScoreRefs) -> Self {
        Self {
            index,
            target_return: refs.expert,
            refs,
        }
    }

    /// Overrides the target return (e.g. medium data, whose `return_max` is not R_expert).
    #[must_use]
    pub fn target_return(mut self, target: f32) -> Self {
        self.target_return = target;
        self
    }
}

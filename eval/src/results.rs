//! `results.json`: the scores of one evaluation (one checkpoint, one split).
//!
//! Required keys: `split`, `normalized_score_mean`, `per_task[].{index, param, return_mean,
//! normalized_score, success_rate}`; the rest (`return_std`, `normalized_score_std`, `episodes`,
//! `faults`, …) are extras. The normalised score of a task is that of its mean return, and the
//! split's score is the mean over tasks: with equal episodes per task this equals the
//! minimalist-prompt code's mean over all episodes of all test tasks, the score being linear in R
//! (`compute_episode_length_normalized_score` in mengsong16/prompt_dt). Episodes that ended in a physics fault are left out of every statistic and
//! counted in `faults`.

use std::path::Path;

use physics_envs::Split;
use serde::{Deserialize, Serialize};

use crate::io::{load_json, save_json};
use crate::{EvalError, EvalTask, MeanStd, RolloutOutput, TaskOutcome, normalized_score};

/// The scores of one task.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TaskResult {
    /// Task index.
    pub index: usize,
    /// Task parameter c.
    pub param: Vec<f32>,
    /// Mean return over the usable (non-faulted) episodes.
    pub return_mean: f32,
    /// Population std of those returns.
    pub return_std: f32,
    /// `normalized_score(return_mean, refs)`.
    pub normalized_score: f32,
    /// Fraction of usable episodes in which the success test held at some step.
    pub success_rate: f32,
    /// Mean episode length over usable episodes.
    pub length_mean: f32,
    /// Episodes run.
    pub episodes: usize,
    /// Episodes ended by a physics fault (excluded from the statistics above).
    pub faults: usize,
    /// RTG at t = 0.
    pub target_return: f32,
    /// R_random of the score.
    pub random_return: f32,
    /// R_expert of the score.
    pub expert_return: f32,
}

impl TaskResult {
    /// Scores one task's episodes against its references.
    pub fn new(outcome: &TaskOutcome, task: &EvalTask) -> Result<Self, EvalError> {
        let usable: Vec<_> = outcome
            .episodes
            .iter()
            .filter(|e| e.fault.is_none())
            .collect();
        let returns: Vec<f32> = usable.iter().map(|e| e.ret).collect();
        let lengths: Vec<f32> = usable.iter().map(|e| e.length as f32).collect();
        let successes: Vec<f32> = usable
            .iter()
            .map(|e| f32::from(u8::from(e.success)))
            .collect();
        let (Some(ret), Some(len), Some(success)) = (
            MeanStd::of(&returns),
            MeanStd::of(&lengths),
            MeanStd::of(&successes),
        ) else {
            return Err(EvalError::AllEpisodesFaulted {
                task: outcome.index,
                episodes: outcome.episodes.len(),
            });
        };
        let score = normalized_score(ret.mean, task.refs).ok_or(EvalError::UndefinedScore {
            task: task.index,
            value: task.refs.expert,
        })?;
        Ok(Self {
            index: outcome.index,
            param: outcome.param.clone(),
            return_mean: ret.mean,
            return_std: ret.std,
            normalized_score: score,
            success_rate: success.mean,
            length_mean: len.mean,
            episodes: outcome.episodes.len(),
            faults: outcome.episodes.len() - usable.len(),
            target_return: outcome.target_return,
            random_return: task.refs.random,
            expert_return: task.refs.expert,
        })
    }
}

/// The scores of one evaluation of one split.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EvalResults {
    /// The split evaluated.
    pub split: Split,
    /// Mean over tasks of the per-task normalised score: the paper's "mean normalized score".
    pub normalized_score_mean: f32,
    /// Population std over tasks of the per-task normalised score.
    pub normalized_score_std: f32,
    /// Mean over tasks of the success rate.
    pub success_rate_mean: f32,
    /// Faulted episodes over all tasks.
    pub faults: usize,
    /// Per task, in evaluation order.
    pub per_task: Vec<TaskResult>,
}

impl EvalResults {
    /// Scores a rollout. `tasks` are the inputs given to [`crate::rollout()`]; every outcome must
    /// have its task there, and all tasks must be of one split.
    pub fn new(output: &RolloutOutput, tasks: &[EvalTask]) -> Result<Self, EvalError> {
        let first = output
            .tasks
            .first()
            .ok_or_else(|| EvalError::Input("rollout output has no tasks".into()))?;
        let per_task = output
            .tasks
            .iter()
            .map(|outcome| {
                if outcome.split != first.split {
                    return Err(EvalError::Input(format!(
                        "task {} is {} but task {} is {}: one split per results file",
                        outcome.index, outcome.split, first.index, first.split
                    )));
                }
                let task = tasks
                    .iter()
                    .find(|t| t.index == outcome.index)
                    .ok_or_else(|| {
                        EvalError::Input(format!("no score references for task {}", outcome.index))
                    })?;
                TaskResult::new(outcome, task)
            })
            .collect::<Result<Vec<_>, _>>()?;
        let scores: Vec<f32> = per_task.iter().map(|t| t.normalized_score).collect();
        let success: Vec<f32> = per_task.iter().map(|t| t.success_rate).collect();
        let summary =
            |v: &[f32]| MeanStd::of(v).expect("one result per output task, and there is one");
        let score = summary(&scores);
        Ok(Self {
            split: first.split,
            normalized_score_mean: score.mean,
            normalized_score_std: score.std,
            success_rate_mean: summary(&success).mean,
            faults: per_task.iter().map(|t| t.faults).sum(),
            per_task,
        })
    }

    /// Writes `path` (conventionally `<run>/results.json`) atomically.
    pub fn save(&self, path: &Path) -> Result<(), EvalError> {
        save_json(path, self)
    }

    /// Reads a file written by [`Self::save`].
    pub fn load(path: &Path) -> Result<Self, EvalError> {
        load_json(path)
    }
}

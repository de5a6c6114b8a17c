//! `manifest.json`: what a dataset directory holds and where it came from.

use std::path::Path;

use physics_envs::{EpisodeEnd, ProblemSpec, RewardVariant, Split};
use serde::{Deserialize, Serialize};

use crate::DataError;

/// Manifest format version; bumped when fields change meaning (3: episodes end by
/// `episode_end`, R_expert is `return_max`).
pub const FORMAT_VERSION: u32 = 3;

/// One task's entry in the manifest.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TaskRecord {
    /// Task index in the problem.
    pub index: usize,
    /// Task parameter c.
    pub param: Vec<f32>,
    /// Train or test.
    pub split: Split,
    /// The task's `.npz`, relative to the dataset directory.
    pub file: String,
    /// sha256 of `file`, hex.
    pub sha256: String,
    /// Episodes in `file`.
    pub episodes: usize,
    /// Transitions in `file`.
    pub transitions: usize,
    /// Mean episode return in `file`.
    pub return_mean: f32,
    /// Standard deviation of the episode returns in `file`.
    pub return_std: f32,
    /// Largest episode return in `file`. For the expert quality it is both R_expert of the
    /// normalised score and the target return-to-go of evaluation, as the minimalist-prompt
    /// author computes them (mengsong16/prompt_dt, `task_prompt_dt/prompt_utils.py`: the
    /// largest return among the stored expert trajectories; `max_return_as_target_rtg`).
    pub return_max: f32,
    /// Mean return of uniform-random-action episodes (100 by default) under the same episode
    /// end as the data: R_random of the normalised score (the author's `random_return`). For
    /// SAC data (`generator = "sac-learner-stream"`) the mean of the learner's random window,
    /// its uniform-random warm-up.
    pub random_return: f32,
    /// Fraction of episodes in `file` in which the success test held at some step.
    pub success_rate: f32,
    /// The prompt set's `.npz` (separate episodes, for Trajectory-DT).
    pub prompt_file: String,
    /// sha256 of `prompt_file`, hex.
    pub prompt_sha256: String,
    /// Episodes in `prompt_file`.
    pub prompt_episodes: usize,
}

/// The whole manifest.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    /// [`FORMAT_VERSION`] of the writer.
    pub format_version: u32,
    /// Problem id.
    pub problem: String,
    /// Data quality: `expert`, `medium` or `random`.
    pub quality: String,
    /// Reward variant the rewards were computed with.
    pub reward: RewardVariant,
    /// The policy that produced the data.
    pub generator: String,
    /// The seed that fixes every episode.
    pub seed: u64,
    /// Version of the crate that wrote it.
    pub crate_version: String,
    /// Observation length.
    pub obs_dim: usize,
    /// Action length.
    pub act_dim: usize,
    /// Task-parameter length.
    pub task_dim: usize,
    /// Episode time limit.
    pub episode_len: usize,
    /// How every episode of the dataset, of its R_random and of its evaluation ends.
    pub episode_end: EpisodeEnd,
    /// Episodes requested per task.
    pub episodes_per_task: usize,
    /// Episodes dropped and re-run because the simulator faulted, over all tasks.
    pub faulted_episodes: usize,
    /// Per-task records, in task-index order.
    pub tasks: Vec<TaskRecord>,
    /// Wall time of the generation, seconds, where the generator records it (SAC learner
    /// streams: all runs of a resumed generation up to their last checkpoint, then this one).
    /// Absent in older manifests and in deterministic generators' manifests, whose bytes a
    /// seed fixes.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wall_seconds: Option<f64>,
    /// The problem's physics revision the data were simulated with
    /// (`physics_envs::revision`); absent in manifests written before it was recorded.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub physics_revision: Option<String>,
    /// The git commit of the build that wrote it ([`crate::BUILD_COMMIT`]); absent in
    /// manifests written before it was recorded.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub build_commit: Option<String>,
}

impl Manifest {
    /// The record of task `index`.
    pub fn task(&self, index: usize) -> Option<&TaskRecord> {
        self.tasks.iter().find(|t| t.index == index)
    }

    /// Checks that the data were simulated with the physics `spec` simulates now, so that
    /// training and evaluation never mix data of an older simulator with the current one.
    /// Data of a manifest that predates the record cannot be checked and pass, with a warning
    /// on stderr.
    pub fn check_physics(&self, spec: &ProblemSpec, dir: &Path) -> Result<(), DataError> {
        match &self.physics_revision {
            Some(r) if *r == spec.physics_revision => Ok(()),
            Some(r) => Err(DataError::Invalid(format!(
                "{}: simulated with physics revision {r}, this build simulates {}; regenerate \
                 the data with this build (`mpdt gen --env {} --quality {} ...`, or delete the \
                 study's data/ directory and run `mpdt reproduce` again)",
                dir.display(),
                spec.physics_revision,
                self.problem,
                self.quality
            ))),
            None => {
                eprintln!(
                    "warning: {}: the manifest records no physics revision (written before \
                     revisions were recorded); it cannot be checked against this build's {}",
                    dir.display(),
                    spec.physics_revision
                );
                Ok(())
            }
        }
    }
}

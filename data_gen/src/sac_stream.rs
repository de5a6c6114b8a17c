//! A single-task SAC learner's episode stream and the random / medium / expert slices of it.
//!
//! The paper's locomotion datasets are slices of one SAC learner's replay stream per task
//! (env_facts.md §1.9, §2.9 and pitfall 12: MACAW's `buffers_*_sub_task_0.hdf5`): its first
//! trajectories are random data, its last are expert data. [`learn_task`] runs
//! [`model::sac::Sac`] on one task and keeps every complete episode in order; [`quality_slice`]
//! picks `n` consecutive episodes of a quality:
//!
//! - random: the first `n` (the learner's uniform-random warm-up when `n` episodes fit in
//!   `learning_starts`);
//! - expert: the last `n`;
//! - medium: the window of `n` consecutive episodes whose mean return is closest to half-way
//!   between the random and the expert windows' means (the earliest such window on a tie).
//!   A window mean rather than one episode keeps a single lucky episode from deciding it.

use std::ops::Range;

use indicatif::ProgressBar;
use model::sac::{Sac, SacConfig};
use physics_envs::seeding::derive_seed;
use physics_envs::{Env, EnvOptions, Problem};

use crate::{DataError, Episode, Quality};

/// What one task's learner run produced.
#[derive(Debug, Clone, PartialEq)]
pub struct LearnerStream {
    /// Complete, fault-free episodes in the order the learner played them.
    pub episodes: Vec<Episode>,
    /// Environment steps taken, faulted episodes included.
    pub env_steps: u64,
    /// Episodes dropped because the simulator faulted (their transitions never reach replay).
    pub faulted: usize,
}

/// One task's learner between two episodes: the agent, what it has played and where its loop
/// is. [`TaskLearner::run`] plays whole episodes and an episode's reset depends on its index
/// alone, so a copy taken between two runs (a checkpoint, [`crate::sac_checkpoint`]) continues
/// exactly as the original would.
#[derive(Debug, Clone)]
pub struct TaskLearner {
    /// The task index.
    pub task: usize,
    /// The seed of the episodes' resets: episode `e` resets with `derive_seed(seed, [task, e])`.
    pub seed: u64,
    /// The agent.
    pub learner: Sac,
    /// What it has played so far.
    pub stream: LearnerStream,
    /// Episodes started so far, faulted ones included: the next episode's `e`.
    pub episodes_started: u64,
}

impl TaskLearner {
    /// A fresh learner for task `task` of an environment with these dimensions.
    pub fn new(task: usize, sac: SacConfig, obs_dim: usize, act_dim: usize, seed: u64) -> Self {
        Self {
            task,
            seed,
            learner: Sac::new(sac, obs_dim, act_dim),
            stream: LearnerStream {
                episodes: Vec::new(),
                env_steps: 0,
                faulted: 0,
            },
            episodes_started: 0,
        }
    }

    /// Plays episodes in `env` (task `self.task`'s) until at least `steps` environment steps in
    /// all, finishing the episode running at the budget. After each episode `after(self, n)`
    /// is called with its step count `n`; an error from it stops the run.
    pub fn run(
        &mut self,
        env: &mut dyn Env,
        steps: u64,
        mut after: impl FnMut(&Self, u64) -> Result<(), DataError>,
    ) -> Result<(), DataError> {
        while self.stream.env_steps < steps {
            let start = self.stream.env_steps;
            self.play_episode(env)?;
            after(self, self.stream.env_steps - start)?;
        }
        Ok(())
    }

    /// One episode: every transition reaches the learner, a complete one the stream.
    fn play_episode(&mut self, env: &mut dyn Env) -> Result<(), DataError> {
        let path = [self.task as u64, self.episodes_started];
        let mut obs = env.reset(derive_seed(self.seed, &path));
        self.episodes_started += 1;
        let stream = &mut self.stream;
        let mut episode = Episode::default();
        loop {
            let action = self.learner.act(&obs);
            let step = env.step(&action)?;
            stream.env_steps += 1;
            if step.fault.is_some() {
                stream.faulted += 1;
                return Ok(());
            }
            // truncation keeps the real next observation and bootstraps (`done` = terminated)
            self.learner
                .observe(&obs, &action, step.reward, &step.obs, step.terminated);
            episode.observations.extend_from_slice(&obs);
            episode.actions.extend_from_slice(&action);
            episode.rewards.push(step.reward);
            episode.success |= step.success;
            episode.terminated = step.terminated;
            if step.done() {
                stream.episodes.push(episode);
                return Ok(());
            }
            obs = step.obs;
        }
    }
}

/// Trains SAC on task `task` for at least `steps` environment steps (the episode running at
/// the budget is finished), recording every episode; `bar` advances by each episode's steps.
/// Episode `e` resets with `derive_seed(seed, [task, e])`; the learner is seeded by `sac.seed`.
pub fn learn_task(
    problem: &dyn Problem,
    task: usize,
    options: EnvOptions,
    sac: SacConfig,
    steps: u64,
    seed: u64,
    bar: &ProgressBar,
) -> Result<LearnerStream, DataError> {
    let mut env = problem.make_env(task, options)?;
    let mut learner = TaskLearner::new(task, sac, env.obs_dim(), env.act_dim(), seed);
    learner.run(env.as_mut(), steps, |_, n| {
        bar.inc(n);
        Ok(())
    })?;
    Ok(learner.stream)
}

/// The `n` consecutive episodes of `quality` in a stream of `returns` (see the module doc).
pub fn quality_slice(
    returns: &[f32],
    quality: Quality,
    n: usize,
) -> Result<Range<usize>, DataError> {
    let len = returns.len();
    if n == 0 || n > len {
        return Err(DataError::Invalid(format!(
            "cannot take {n} episodes of a learner stream of {len}"
        )));
    }
    let mean = |r: Range<usize>| returns[r].iter().map(|&v| v as f64).sum::<f64>() / n as f64;
    Ok(match quality {
        Quality::Random => 0..n,
        Quality::Expert => len - n..len,
        Quality::Medium => {
            let half_way = 0.5 * (mean(0..n) + mean(len - n..len));
            let start = (0..=len - n)
                .min_by(|&a, &b| {
                    let da = (mean(a..a + n) - half_way).abs();
                    let db = (mean(b..b + n) - half_way).abs();
                    da.total_cmp(&db).then(a.cmp(&b))
                })
                .unwrap_or(0);
            start..start + n
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn medium_is_the_window_half_way_between_first_and_last() {
        // a learning curve: flat at 0, a ramp to 100, flat at 100
        let returns: Vec<f32> = (0..30)
            .map(|i| ((i as f32 - 10.0) * 10.0).clamp(0.0, 100.0))
            .collect();
        assert_eq!(quality_slice(&returns, Quality::Random, 3).unwrap(), 0..3);
        assert_eq!(quality_slice(&returns, Quality::Expert, 3).unwrap(), 27..30);
        // windows around episode 15 (return 50) average 50
        assert_eq!(quality_slice(&returns, Quality::Medium, 3).unwrap(), 14..17);
        assert!(quality_slice(&returns, Quality::Medium, 31).is_err());
    }
}

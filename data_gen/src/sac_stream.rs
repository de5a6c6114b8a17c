//! SAC learners' per-task episode streams and the random / medium / expert slices of them.
//!
//! The paper's locomotion datasets are slices of one SAC learner's replay stream per task
//! (MACAW's `buffers_*_sub_task_0.hdf5`, eric-mitchell/macaw, as the paper author's
//! `gen_macaw.py` in mengsong16/prompt_dt slices them): its first
//! trajectories are random data, its last are expert data. A [`GroupLearner`] runs
//! [`model::sac::Sac`] on one task, or goal-conditioned on several (the task parameter appended
//! to the observation), and keeps every complete episode of each task in order;
//! [`quality_slice`] picks `n` consecutive episodes of a quality from one task's stream:
//!
//! - random: the first `n` (the learner's uniform-random warm-up when `n` episodes fit in
//!   `learning_starts`);
//! - expert: the last `n`;
//! - medium: the window of `n` consecutive episodes whose mean return is closest to half-way
//!   between the random and the expert windows' means (the earliest such window on a tie).
//!   A window mean rather than one episode keeps a single lucky episode from deciding it.

use std::ops::Range;

use indicatif::ProgressBar;
use model::sac::{Sac, SacConfig, SacMetrics};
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

/// The learner's updates during one episode, averaged (CleanRL's `losses/*` scalars).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EpisodeLosses {
    /// Gradient updates in the episode.
    pub updates: u64,
    /// Their means: of the actor and temperature losses over the updates that had them; α is
    /// the value after the last update.
    pub mean: SacMetrics,
}

/// Sums of [`SacMetrics`] over an episode.
#[derive(Debug, Default)]
struct LossSums {
    n: u64,
    q: [f64; 4],
    actor: (f64, u64),
    alpha_loss: (f64, u64),
    alpha: f64,
}

impl LossSums {
    fn add(&mut self, m: &SacMetrics) {
        self.n += 1;
        for (s, v) in self
            .q
            .iter_mut()
            .zip([m.qf1_loss, m.qf2_loss, m.qf1_values, m.qf2_values])
        {
            *s += v;
        }
        if let Some(a) = m.actor_loss {
            self.actor = (self.actor.0 + a, self.actor.1 + 1);
        }
        if let Some(a) = m.alpha_loss {
            self.alpha_loss = (self.alpha_loss.0 + a, self.alpha_loss.1 + 1);
        }
        self.alpha = m.alpha;
    }

    fn mean(&self) -> Option<EpisodeLosses> {
        let n = self.n as f64;
        let avg = |(s, k): (f64, u64)| (k > 0).then(|| s / k as f64);
        (self.n > 0).then(|| EpisodeLosses {
            updates: self.n,
            mean: SacMetrics {
                qf1_loss: self.q[0] / n,
                qf2_loss: self.q[1] / n,
                qf1_values: self.q[2] / n,
                qf2_values: self.q[3] / n,
                actor_loss: avg(self.actor),
                alpha_loss: avg(self.alpha_loss),
                alpha: self.alpha,
            },
        })
    }
}

/// What one episode of a [`GroupLearner`] was: its outcome and the learner's updates during it.
#[derive(Debug, Clone, PartialEq)]
pub struct EpisodeLog {
    /// The task.
    pub task: usize,
    /// The episode's index among the task's episodes (faulted ones included).
    pub episode: u64,
    /// Environment steps of the episode.
    pub length: u64,
    /// Its return under the reward the learner learns from.
    pub episode_return: f64,
    /// Whether the success flag was set at any step.
    pub success: bool,
    /// Whether the simulator faulted (the episode is not in the stream).
    pub faulted: bool,
    /// The learner's environment steps over all its tasks after the episode.
    pub learner_steps: u64,
    /// The updates' means; `None` in the uniform-random warm-up.
    pub losses: Option<EpisodeLosses>,
}

/// One task a [`GroupLearner`] plays, and what it has played on it.
#[derive(Debug, Clone)]
pub struct PlayedTask {
    /// The task index.
    pub task: usize,
    /// Appended to every observation the learner sees on this task: empty for a single-task
    /// learner, the task parameter for a goal-conditioned one. The stream keeps the raw
    /// observations.
    pub condition: Vec<f32>,
    /// What the learner has played on this task so far.
    pub stream: LearnerStream,
    /// Episodes started on this task so far, faulted ones included: the next episode's `e`.
    pub episodes_started: u64,
}

/// One SAC learner and the tasks it plays, between two episodes: a single-task learner (one
/// task, no conditioning) or a goal-conditioned one over several tasks. Each round plays one
/// episode of every task still under its budget, in task order, so the tasks' streams grow
/// together. An episode's reset depends on its task and index alone, so a copy taken between
/// two episodes (a checkpoint, [`crate::sac_checkpoint`]) continues exactly as the original.
#[derive(Debug, Clone)]
pub struct GroupLearner {
    /// The seed of the episodes' resets: episode `e` of task `t` resets with
    /// `derive_seed(seed, [t, e])`.
    pub seed: u64,
    /// The agent.
    pub learner: Sac,
    /// The tasks, in playing order.
    pub tasks: Vec<PlayedTask>,
    /// Index into `tasks` of the next episode's task (where a round stopped).
    pub next: usize,
}

impl GroupLearner {
    /// A fresh learner for `tasks` (index and conditioning each) of an environment with these
    /// dimensions; the agent's input is the observation followed by the conditioning, which
    /// must have the same length for every task.
    pub fn new(
        tasks: Vec<(usize, Vec<f32>)>,
        sac: SacConfig,
        obs_dim: usize,
        act_dim: usize,
        seed: u64,
    ) -> Self {
        let cond = tasks.first().map_or(0, |(_, c)| c.len());
        assert!(
            tasks.iter().all(|(_, c)| c.len() == cond),
            "every task's conditioning has the same length"
        );
        Self {
            seed,
            learner: Sac::new(sac, obs_dim + cond, act_dim),
            tasks: tasks
                .into_iter()
                .map(|(task, condition)| PlayedTask {
                    task,
                    condition,
                    stream: LearnerStream {
                        episodes: Vec::new(),
                        env_steps: 0,
                        faulted: 0,
                    },
                    episodes_started: 0,
                })
                .collect(),
            next: 0,
        }
    }

    /// Environment steps over all tasks.
    pub fn env_steps(&self) -> u64 {
        self.tasks.iter().map(|t| t.stream.env_steps).sum()
    }

    /// Plays rounds in `envs` (`envs[i]` is `tasks[i]`'s environment) until every task has at
    /// least `steps` environment steps, finishing the episode running at the budget. After each
    /// episode `after(self, log)` is called with what it was; an error from it stops the run.
    pub fn run(
        &mut self,
        envs: &mut [Box<dyn Env>],
        steps: u64,
        mut after: impl FnMut(&Self, &EpisodeLog) -> Result<(), DataError>,
    ) -> Result<(), DataError> {
        assert_eq!(envs.len(), self.tasks.len(), "one environment per task");
        while self.tasks.iter().any(|t| t.stream.env_steps < steps) {
            let i = self.next;
            self.next = (i + 1) % self.tasks.len();
            if self.tasks[i].stream.env_steps >= steps {
                continue;
            }
            let mut log = self.play_episode(i, envs[i].as_mut())?;
            log.learner_steps = self.env_steps();
            after(self, &log)?;
        }
        Ok(())
    }

    /// One episode of `tasks[i]`: every transition reaches the learner, a complete one the
    /// stream. Returns its log (`learner_steps` is filled in by the caller).
    fn play_episode(&mut self, i: usize, env: &mut dyn Env) -> Result<EpisodeLog, DataError> {
        let played = &mut self.tasks[i];
        let (task, index) = (played.task, played.episodes_started);
        // the log of the episode so far; a faulted step counts in its length, not its return
        let log = |episode: &Episode, faulted: bool, sums: &LossSums| EpisodeLog {
            task,
            episode: index,
            length: episode.rewards.len() as u64 + u64::from(faulted),
            episode_return: episode.rewards.iter().fold(0.0, |a, &r| a + f64::from(r)),
            success: episode.success,
            faulted,
            learner_steps: 0,
            losses: sums.mean(),
        };
        let mut sums = LossSums::default();
        let mut obs = env.reset(derive_seed(self.seed, &[task as u64, index]));
        played.episodes_started += 1;
        let condition = &played.condition;
        let input = |obs: &[f32]| -> Vec<f32> { obs.iter().chain(condition).copied().collect() };
        let stream = &mut played.stream;
        let mut episode = Episode::default();
        let mut x = input(&obs);
        loop {
            let action = self.learner.act(&x);
            let step = env.step(&action)?;
            stream.env_steps += 1;
            if step.fault.is_some() {
                stream.faulted += 1;
                return Ok(log(&episode, true, &sums));
            }
            let next_x = input(&step.obs);
            // truncation keeps the real next observation and bootstraps (`done` = terminated)
            if let Some(m) =
                self.learner
                    .observe(&x, &action, step.reward, &next_x, step.terminated)
            {
                sums.add(&m);
            }
            episode.observations.extend_from_slice(&obs);
            episode.actions.extend_from_slice(&action);
            episode.rewards.push(step.reward);
            episode.success |= step.success;
            episode.terminated = step.terminated;
            if step.done() {
                let done = log(&episode, false, &sums);
                stream.episodes.push(episode);
                return Ok(done);
            }
            obs = step.obs;
            x = next_x;
        }
    }
}

/// Trains a single-task SAC learner on task `task` for at least `steps` environment steps
/// (the episode running at the budget is finished), recording every episode; `bar` advances by
/// each episode's steps. Episode `e` resets with `derive_seed(seed, [task, e])`; the learner is
/// seeded by `sac.seed`.
pub fn learn_task(
    problem: &dyn Problem,
    task: usize,
    options: EnvOptions,
    sac: SacConfig,
    steps: u64,
    seed: u64,
    bar: &ProgressBar,
) -> Result<LearnerStream, DataError> {
    let mut envs = vec![problem.make_env(task, options)?];
    let (o, a) = (envs[0].obs_dim(), envs[0].act_dim());
    let mut learner = GroupLearner::new(vec![(task, Vec::new())], sac, o, a, seed);
    learner.run(&mut envs, steps, |_, log| {
        bar.inc(log.length);
        Ok(())
    })?;
    Ok(learner.tasks.remove(0).stream)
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

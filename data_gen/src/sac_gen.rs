//! `mpdt gen` for the locomotion problems: one SAC learner per task, its episode stream sliced
//! into random / medium / expert datasets (rule: [`crate::sac_stream`]).
//!
//! The output root holds `ROOT/streams/` (the learners' streams and checkpoints, resumable:
//! [`crate::sac_streams`]) and `ROOT/{random,medium,expert}/`, datasets in the usual format
//! (manifest.json, task_NN.npz, ...). Each quality's window holds `prompt_episodes`
//! prompt-set episodes followed by `episodes` main episodes, so the prompt set is disjoint
//! from the main data. R_random of a task is the mean return of its random window, which must
//! lie inside the learner's uniform-random warm-up (checked).
//!
//! Delayed reward ([`RewardVariant::Delayed`]): the learner is a standard SAC agent and learns
//! from the dense per-step reward, as the original Decision Transformer paper's data came from
//! standard RL agents; its streams hold those dense rewards, and the datasets written from them
//! carry each episode's return at its last step ([`delay_rewards`], the same sum the delayed
//! evaluation environment gives).

use std::path::{Path, PathBuf};
use std::time::Instant;

use model::sac::SacConfig;
use physics_envs::delayed_reward::delay_rewards;
use physics_envs::seeding::derive_seed;
use physics_envs::{DataSource, EnvOptions, ProblemSpec, RewardVariant};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::dataset::Staging;
use crate::generate::{TaskEpisodes, manifest, write_task};
use crate::sac_rollouts::{RolloutPlan, RolloutSizes, write_rollouts};
use crate::sac_stream::{GroupLearner, LearnerStream, quality_slice};
use crate::sac_streams::{Advance, SacProgress, Streams};
use crate::{DataError, Episode, GenConfig, GenReport, Quality};

/// How the tasks are shared among SAC learners.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SacMode {
    /// One single-task learner per task (the references' per-task SAC runs).
    PerTask,
    /// `learners` goal-conditioned learners, each over every `learners`-th task (task `t` goes
    /// to learner `t mod learners`), with the task parameter appended to the observation.
    /// The learners' count is a setting, not the thread count, so the data do not depend on
    /// the machine.
    MultiTask {
        /// Number of learners.
        learners: usize,
    },
}

/// Seed-path tag of multi-task learners (`derive_seed(seed, [MULTI_TASK_TAG, g])`), apart
/// from the per-task learners' `derive_seed(seed, [task])`.
const MULTI_TASK_TAG: u64 = 1 << 32;

/// Whether a problem's medium and expert data come from SAC learners (its task file's
/// `[paper] data = "sac"`: the locomotion problems; the others have scripted experts).
pub fn learns_with_sac(spec: &ProblemSpec) -> bool {
    spec.paper.data == DataSource::Sac
}

/// Environment steps per task of the default preset in multi-task mode (`mpdt gen
/// --sac-mode multi-task`, [`SacGenConfig::multi_task`]).
pub const MULTI_TASK_STEPS: u64 = 25_000;

/// Settings of a SAC data generation run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SacGenConfig {
    /// Problem id (`cheetah-vel` or `ant-dir`).
    pub problem: String,
    /// How tasks are shared among learners.
    pub mode: SacMode,
    /// Every learner's settings; the seed is replaced by the learner's own
    /// ([`Self::learner_seed`]).
    pub sac: SacConfig,
    /// Environment steps each task is played for.
    pub steps_per_task: u64,
    /// Main episodes per task in each quality's dataset.
    pub episodes: usize,
    /// Prompt-set episodes per task in each quality's dataset.
    pub prompt_episodes: usize,
    /// The seed that fixes every learner and episode.
    pub seed: u64,
    /// Reward variant; `None` takes the problem's default.
    pub reward: Option<RewardVariant>,
    /// Each task's learner is checkpointed at the end of the first episode after every this
    /// many environment steps (10 000). Not part of the recorded settings (`config.json`): it
    /// does not change the data.
    #[serde(skip, default = "default_checkpoint_every")]
    pub checkpoint_every: u64,
    /// Paper-size datasets rolled out from the learners' policy snapshots
    /// ([`crate::sac_rollouts`]); `None` writes the stream windows themselves. Not part of the
    /// recorded settings of the streams, which it does not change.
    #[serde(skip)]
    pub rollouts: Option<RolloutSizes>,
}

fn default_checkpoint_every() -> u64 {
    10_000
}

impl SacGenConfig {
    /// The default preset: CleanRL's SAC (256×256, batch 256, 5000 warm-up steps = 25
    /// episodes of 200) for 100 000 steps per task (500 episodes), 20 + 5 episodes per quality.
    pub fn new(problem: &str) -> Self {
        Self {
            problem: problem.to_string(),
            mode: SacMode::PerTask,
            sac: SacConfig::default(),
            steps_per_task: 100_000,
            episodes: 20,
            prompt_episodes: 5,
            seed: 0,
            reward: None,
            checkpoint_every: default_checkpoint_every(),
            rollouts: None,
        }
    }

    /// A seconds-long preset for tests: 32×32 networks, 6 episodes per task (the first 3 of
    /// them random), 2 + 1 episodes per quality. Its "expert" is barely trained.
    pub fn quick(problem: &str) -> Self {
        Self {
            sac: SacConfig::default()
                .hidden(vec![32, 32])
                .batch_size(32)
                .buffer_size(10_000)
                .learning_starts(600),
            steps_per_task: 1200,
            episodes: 2,
            prompt_episodes: 1,
            ..Self::new(problem)
        }
    }

    /// The task groups, one per learner, each in playing order, for a problem of `tasks` tasks.
    pub fn groups(&self, tasks: usize) -> Vec<Vec<usize>> {
        match self.mode {
            SacMode::PerTask => (0..tasks).map(|t| vec![t]).collect(),
            SacMode::MultiTask { learners } => (0..learners)
                .map(|g| (g..tasks).step_by(learners).collect())
                .collect(),
        }
    }

    /// The seed of learner `g` of [`Self::groups`].
    pub fn learner_seed(&self, g: usize) -> u64 {
        match self.mode {
            SacMode::PerTask => derive_seed(self.seed, &[g as u64]),
            SacMode::MultiTask { .. } => derive_seed(self.seed, &[MULTI_TASK_TAG, g as u64]),
        }
    }

    /// The names [`Self::preset`] takes for its preset.
    pub const PRESETS: [&str; 2] = ["default", "quick"];

    /// The names [`Self::preset`] takes for its mode.
    pub const MODES: [&str; 2] = ["multi-task", "per-task"];

    /// A named preset (`default`: [`Self::new`], in multi-task mode with [`MULTI_TASK_STEPS`]
    /// and the paper's dataset sizes rolled out from its snapshots; `quick`: [`Self::quick`],
    /// stream windows) in `mode` (`multi-task` with `learners` learners, or `per-task`, which
    /// writes stream windows): what `mpdt gen` and `mpdt reproduce` build.
    pub fn preset(
        problem: &str,
        preset: &str,
        mode: &str,
        learners: usize,
    ) -> Result<Self, DataError> {
        let base = match preset {
            "default" => Self::new(problem),
            "quick" => Self::quick(problem),
            other => {
                return Err(DataError::Invalid(format!(
                    "unknown SAC preset '{other}' (known: {})",
                    Self::PRESETS.join(", ")
                )));
            }
        };
        match mode {
            "per-task" => Ok(base),
            "multi-task" if preset == "default" => {
                let sizes =
                    RolloutSizes::paper(problem, crate::generate::RANDOM_REFERENCE_EPISODES)?;
                Ok(base
                    .steps_per_task(MULTI_TASK_STEPS)
                    .multi_task(learners)?
                    .rollouts(Some(sizes)))
            }
            "multi-task" => base.multi_task(learners),
            other => Err(DataError::Invalid(format!(
                "unknown SAC mode '{other}' (known: {})",
                Self::MODES.join(", ")
            ))),
        }
    }

    /// Turns these settings into multi-task mode with `learners` goal-conditioned learners:
    /// each learner's warm-up becomes the random windows of all its tasks (`prompt_episodes +
    /// episodes` uniform episodes per task, played round-robin like the rest).
    pub fn multi_task(self, learners: usize) -> Result<Self, DataError> {
        let spec = physics_envs::problem(&self.problem)?.spec().clone();
        if learners == 0 || learners > spec.tasks.len() {
            return Err(DataError::Invalid(format!(
                "--learners {learners}: must be 1 to {} ({} has that many tasks)",
                spec.tasks.len(),
                self.problem
            )));
        }
        let per_learner = spec.tasks.len().div_ceil(learners);
        let window = (self.episodes + self.prompt_episodes) * spec.episode_len;
        let sac = self
            .sac
            .clone()
            .learning_starts((window * per_learner) as u64);
        Ok(Self {
            mode: SacMode::MultiTask { learners },
            sac,
            ..self
        })
    }

    /// Learner `g`'s settings (its own seed, [`Self::learner_seed`]).
    pub fn learner_sac(&self, g: usize) -> SacConfig {
        self.sac.clone().seed(self.learner_seed(g))
    }

    /// A fresh learner `g` over `tasks` of a problem with this `spec`: conditioned on each
    /// task's parameter in multi-task mode, unconditioned in per-task mode.
    pub fn new_learner(&self, g: usize, tasks: &[usize], spec: &ProblemSpec) -> GroupLearner {
        let conditioned = matches!(self.mode, SacMode::MultiTask { .. });
        let played = tasks
            .iter()
            .map(|&t| {
                let c = if conditioned {
                    spec.tasks[t].param.clone()
                } else {
                    Vec::new()
                };
                (t, c)
            })
            .collect();
        GroupLearner::new(
            played,
            self.learner_sac(g),
            spec.obs_dim,
            spec.act_dim,
            self.seed,
        )
    }

    /// Sets the seed.
    #[must_use]
    pub fn seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }

    /// Sets the training steps per task.
    #[must_use]
    pub fn steps_per_task(mut self, steps: u64) -> Self {
        self.steps_per_task = steps;
        self
    }

    /// Sets the reward variant.
    #[must_use]
    pub fn reward(mut self, reward: RewardVariant) -> Self {
        self.reward = Some(reward);
        self
    }

    /// Sets the rollout datasets' sizes (`None`: the stream windows).
    #[must_use]
    pub fn rollouts(mut self, sizes: Option<RolloutSizes>) -> Self {
        self.rollouts = sizes;
        self
    }

    /// Sets the checkpoint interval in environment steps per task.
    #[must_use]
    pub fn checkpoint_every(mut self, steps: u64) -> Self {
        self.checkpoint_every = steps;
        self
    }
}

/// Trains (or resumes, [`crate::sac_streams`]) every task's learner, tasks in parallel, then
/// writes `ROOT/{quality}` for each of `qualities`: rollouts of the learners' snapshots when
/// `cfg.rollouts` is set, else the stream windows.
pub fn generate_sac(
    cfg: &SacGenConfig,
    qualities: &[Quality],
    root: &Path,
    progress: &SacProgress,
) -> Result<Vec<GenReport>, DataError> {
    let start = Instant::now();
    if cfg.rollouts.is_some() && cfg.mode == SacMode::PerTask {
        return Err(DataError::Invalid(
            "per-task learners keep no policy snapshots (one per episode of every task would \
             take gigabytes): rollout datasets need multi-task mode; per-task mode writes the \
             stream windows"
                .into(),
        ));
    }
    let store = Streams::open(cfg, root)?;
    let spec = store.spec().clone();
    let reward = store.reward();
    let window = cfg.episodes + cfg.prompt_episodes;
    let budget = cfg.steps_per_task;
    let groups = store.config().groups(spec.tasks.len());
    progress.tasks.set_length(spec.tasks.len() as u64);
    progress.steps.set_length(budget * spec.tasks.len() as u64);
    let advanced: Vec<Advance> = groups
        .par_iter()
        .enumerate()
        .map(|(g, tasks)| {
            let advance = store.advance(g, tasks, budget, progress)?;
            progress.tasks.inc(tasks.len() as u64);
            Ok(advance)
        })
        .collect::<Result<_, DataError>>()?;
    // steps simulated by this run (resumed steps cost none); faults over the whole streams
    let env_steps: u64 = advanced.iter().map(|a| a.env_steps).sum();
    let mut by_task: Vec<(usize, LearnerStream)> = advanced
        .into_iter()
        .flat_map(|a| a.finished.expect("advanced to the budget"))
        .collect();
    by_task.sort_by_key(|(t, _)| *t);
    let streams: Vec<LearnerStream> = by_task.into_iter().map(|(_, s)| s).collect();
    let faults: usize = streams.iter().map(|s| s.faulted).sum();
    if let Some(sizes) = cfg.rollouts {
        let plan = RolloutPlan::new(&streams, &groups, window)?;
        return write_rollouts(
            store.problem(),
            &plan,
            store.dir(),
            sizes,
            cfg.seed,
            reward,
            qualities,
            root,
            &progress.steps,
            &|| store.record_wall_time(),
        );
    }

    let mut reports = Vec::new();
    for &quality in qualities {
        let out: PathBuf = root.join(quality.to_string());
        let staging = Staging::new(&out)?;
        let mut records = Vec::with_capacity(spec.tasks.len());
        for (task, stream) in spec.tasks.iter().zip(&streams) {
            let returns: Vec<f32> = stream.episodes.iter().map(Episode::ret).collect();
            let slice = |q| quality_slice(&returns, q, window);
            let random = &returns[slice(Quality::Random)?];
            let mut chosen = stream.episodes[slice(quality)?].to_vec();
            if reward == RewardVariant::Delayed {
                chosen
                    .iter_mut()
                    .for_each(|e| delay_rewards(&mut e.rewards));
            }
            let (prompts, main) = chosen.split_at(cfg.prompt_episodes);
            records.push(write_task(
                &staging,
                &spec,
                TaskEpisodes {
                    task,
                    main,
                    prompts,
                    random_return: random.iter().sum::<f32>() / random.len() as f32,
                },
            )?);
        }
        let gen_cfg = GenConfig::new(&cfg.problem, quality)
            .episodes(cfg.episodes)
            .seed(cfg.seed);
        let mut manifest = manifest(
            &spec,
            &gen_cfg,
            EnvOptions::default().reward(reward),
            "sac-learner-stream",
            faults,
            records,
        );
        manifest.wall_seconds = Some(store.record_wall_time()?);
        let dir = staging.commit(&manifest)?;
        reports.push(GenReport {
            manifest,
            dir,
            env_steps: env_steps as usize,
            resumed_tasks: 0,
            solved_rate: None,
            seconds: start.elapsed().as_secs_f64(),
        });
    }
    Ok(reports)
}

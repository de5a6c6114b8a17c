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
use physics_envs::RewardVariant;
use physics_envs::delayed_reward::delay_rewards;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::dataset::Staging;
use crate::generate::{TaskEpisodes, manifest, write_task};
use crate::sac_stream::{LearnerStream, quality_slice};
use crate::sac_streams::{Advance, SacProgress, Streams};
use crate::{DataError, Episode, GenConfig, GenReport, Quality};

/// Settings of a SAC data generation run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SacGenConfig {
    /// Problem id (`cheetah-vel` or `ant-dir`).
    pub problem: String,
    /// Every task's learner; its seed is replaced by `derive_seed(seed, [task])`.
    pub sac: SacConfig,
    /// Environment steps each task's learner trains for.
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
            sac: SacConfig::default(),
            steps_per_task: 100_000,
            episodes: 20,
            prompt_episodes: 5,
            seed: 0,
            reward: None,
            checkpoint_every: default_checkpoint_every(),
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

    /// Sets the checkpoint interval in environment steps per task.
    #[must_use]
    pub fn checkpoint_every(mut self, steps: u64) -> Self {
        self.checkpoint_every = steps;
        self
    }
}

/// Trains (or resumes, [`crate::sac_streams`]) every task's learner, tasks in parallel, then
/// writes `ROOT/{quality}` for each of `qualities`.
pub fn generate_sac(
    cfg: &SacGenConfig,
    qualities: &[Quality],
    root: &Path,
    progress: &SacProgress,
) -> Result<Vec<GenReport>, DataError> {
    let start = Instant::now();
    let store = Streams::open(cfg, root)?;
    let spec = store.spec().clone();
    let reward = store.reward();
    let window = cfg.episodes + cfg.prompt_episodes;
    let budget = cfg.steps_per_task;
    progress.tasks.set_length(spec.tasks.len() as u64);
    progress.steps.set_length(budget * spec.tasks.len() as u64);
    let advanced: Vec<Advance> = spec
        .tasks
        .par_iter()
        .map(|t| {
            let advance = store.advance(t.index, budget, progress)?;
            progress.tasks.inc(1);
            Ok(advance)
        })
        .collect::<Result<_, DataError>>()?;
    // steps simulated by this run (resumed steps cost none); faults over the whole streams
    let env_steps: u64 = advanced.iter().map(|a| a.env_steps).sum();
    let streams: Vec<LearnerStream> = advanced
        .into_iter()
        .map(|a| a.finished.expect("advanced to the budget"))
        .collect();
    let faults: usize = streams.iter().map(|s| s.faulted).sum();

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
            let full_returns: Vec<f32> = main.iter().map(Episode::ret).collect();
            records.push(write_task(
                &staging,
                &spec,
                TaskEpisodes {
                    task,
                    main,
                    full_returns: &full_returns,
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
            reward,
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
            solved_rate: None,
            seconds: start.elapsed().as_secs_f64(),
        });
    }
    Ok(reports)
}

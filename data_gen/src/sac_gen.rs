//! `mpdt gen` for the locomotion problems: one SAC learner per task, its episode stream sliced
//! into random / medium / expert datasets (rule: [`crate::sac_stream`]).
//!
//! Layout of the output root:
//!
//! ```text
//! ROOT/streams/config.json     the SacGenConfig the streams were made with
//! ROOT/streams/task_NN.npz     task NN's whole learner stream (D4RL arrays), once finished
//! ROOT/streams/task_NN.json    its step and fault counts
//! ROOT/{random,medium,expert}/ datasets in the usual format (manifest.json, task_NN.npz, ...)
//! ```
//!
//! Resuming: a re-run with the same settings loads the finished tasks' streams and trains only
//! the rest; different settings are refused. Each quality's window holds `prompt_episodes`
//! prompt-set episodes followed by `episodes` main episodes, so the prompt set is disjoint
//! from the main data. R_random of a task is the mean return of its random window, which must
//! lie inside the learner's uniform-random warm-up (checked).
//!
//! Delayed reward ([`RewardVariant::Delayed`]): the learner is a standard SAC agent and learns
//! from the dense per-step reward, as the original Decision Transformer paper's data came from
//! standard RL agents; its streams hold those dense rewards, and the datasets written from them
//! carry each episode's return at its last step ([`delay_rewards`], the same sum the delayed
//! evaluation environment gives).

use std::fs;
use std::path::{Path, PathBuf};
use std::time::Instant;

use indicatif::ProgressBar;
use model::sac::SacConfig;
use physics_envs::delayed_reward::delay_rewards;
use physics_envs::seeding::derive_seed;
use physics_envs::{EnvOptions, Problem, RewardVariant, problem};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::dataset::{Staging, write_atomic};
use crate::generate::{TaskEpisodes, manifest, write_task};
use crate::sac_stream::{LearnerStream, learn_task, quality_slice};
use crate::{DataError, Episode, GenConfig, GenReport, Quality, TaskArrays, npz};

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
}

/// Step and fault counts of a finished stream (`task_NN.json`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
struct StreamMeta {
    env_steps: u64,
    faulted: usize,
}

/// Task `task`'s stream: loaded from `dir` if finished earlier, else trained and saved; the
/// flag says whether it was trained in this run.
fn stream_for(
    problem: &dyn Problem,
    cfg: &SacGenConfig,
    options: EnvOptions,
    dir: &Path,
    task: usize,
    bar: &ProgressBar,
) -> Result<(LearnerStream, bool), DataError> {
    let spec = problem.spec();
    let data_path = dir.join(format!("task_{task:02}.npz"));
    let meta_path = dir.join(format!("task_{task:02}.json"));
    if data_path.exists() && meta_path.exists() {
        let text = fs::read_to_string(&meta_path).map_err(DataError::io(&meta_path))?;
        let meta: StreamMeta = serde_json::from_str(&text)
            .map_err(|e| DataError::malformed(&meta_path, e.to_string()))?;
        let bytes = fs::read(&data_path).map_err(DataError::io(&data_path))?;
        let arrays = npz::decode(&bytes, &data_path)?;
        let data = TaskArrays::from_arrays(arrays, spec.obs_dim, spec.act_dim, &data_path)?;
        bar.inc(cfg.steps_per_task);
        let stream = LearnerStream {
            episodes: data.episodes(),
            env_steps: meta.env_steps,
            faulted: meta.faulted,
        };
        return Ok((stream, false));
    }
    let sac = cfg.sac.clone().seed(derive_seed(cfg.seed, &[task as u64]));
    let stream = learn_task(
        problem,
        task,
        options,
        sac,
        cfg.steps_per_task,
        cfg.seed,
        bar,
    )?;
    let arrays = TaskArrays::from_episodes(&stream.episodes, spec.obs_dim, spec.act_dim);
    write_atomic(&data_path, &npz::encode(&arrays.to_arrays(), &data_path)?)?;
    let meta = StreamMeta {
        env_steps: stream.env_steps,
        faulted: stream.faulted,
    };
    let json = serde_json::to_vec_pretty(&meta).expect("stream meta serialises");
    write_atomic(&meta_path, &json)?;
    Ok((stream, true))
}

/// Trains (or resumes) every task's learner, then writes `ROOT/{quality}` for each of
/// `qualities`. `bar` counts environment steps over all tasks.
pub fn generate_sac(
    cfg: &SacGenConfig,
    qualities: &[Quality],
    root: &Path,
    bar: &ProgressBar,
) -> Result<Vec<GenReport>, DataError> {
    let start = Instant::now();
    let problem = problem(&cfg.problem)?;
    let spec = problem.spec().clone();
    let reward = cfg.reward.unwrap_or(spec.default_reward());
    spec.check_reward(reward)?;
    let window = cfg.episodes + cfg.prompt_episodes;
    if cfg.episodes == 0 || (window * spec.episode_len) as u64 > cfg.sac.learning_starts {
        return Err(DataError::Invalid(format!(
            "{} + {} episodes of {} steps must be at least 1 and fit in the {}-step random warm-up",
            cfg.prompt_episodes, cfg.episodes, spec.episode_len, cfg.sac.learning_starts
        )));
    }
    let resolved = SacGenConfig {
        reward: Some(reward),
        ..cfg.clone()
    };
    let streams_dir = root.join("streams");
    fs::create_dir_all(&streams_dir).map_err(DataError::io(&streams_dir))?;
    let config_path = streams_dir.join("config.json");
    let json = serde_json::to_vec_pretty(&resolved).expect("config serialises");
    match fs::read(&config_path) {
        Ok(old) if old != json => {
            return Err(DataError::Invalid(format!(
                "{} holds streams made with other settings; use another --out",
                root.display()
            )));
        }
        Ok(_) => {}
        Err(_) => write_atomic(&config_path, &json)?,
    }
    let options = EnvOptions::default().reward(reward.per_step());
    bar.set_length(cfg.steps_per_task * spec.tasks.len() as u64);
    let streams: Vec<(LearnerStream, bool)> = spec
        .tasks
        .par_iter()
        .map(|t| {
            stream_for(
                problem.as_ref(),
                &resolved,
                options,
                &streams_dir,
                t.index,
                bar,
            )
        })
        .collect::<Result<_, _>>()?;
    // steps simulated by this run (resumed tasks cost none); faults over the whole streams
    let env_steps: u64 = streams
        .iter()
        .filter(|(_, fresh)| *fresh)
        .map(|(s, _)| s.env_steps)
        .sum();
    let faults: usize = streams.iter().map(|(s, _)| s.faulted).sum();

    let mut reports = Vec::new();
    for &quality in qualities {
        let out: PathBuf = root.join(quality.to_string());
        let staging = Staging::new(&out)?;
        let mut records = Vec::with_capacity(spec.tasks.len());
        for (task, (stream, _)) in spec.tasks.iter().zip(&streams) {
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
        manifest.wall_seconds = Some(start.elapsed().as_secs_f64());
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

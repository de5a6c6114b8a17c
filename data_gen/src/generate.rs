//! The engine of `mpdt gen`: run a policy on every task and write the dataset.

use std::fmt;
use std::path::{Path, PathBuf};
use std::str::FromStr;
use std::time::Instant;

use indicatif::ProgressBar;
use physics_envs::seeding::derive_seed;
use physics_envs::tasks::maze_goal::Maze2d;
use physics_envs::tasks::ml10::MetaTask;
use physics_envs::{EnvOptions, EpisodeEnd, Problem, ProblemSpec, RewardVariant, Task, problem};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::dataset::Staging;
use crate::experts::metaworld::{MetaWorldExpert, ScriptedTask};
use crate::experts::waypoint::WaypointExpert;
use crate::manifest::FORMAT_VERSION;
use crate::policy::{Policy, UniformRandom};
use crate::rollout::run_episode;
use crate::{DataError, Episode, Manifest, TaskArrays, TaskRecord, npz};

/// Data quality, as in the paper's random / medium / expert datasets.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Quality {
    /// Uniform random actions.
    Random,
    /// A policy half-way between random and expert.
    Medium,
    /// The problem's expert.
    Expert,
}

impl fmt::Display for Quality {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Quality::Random => "random",
            Quality::Medium => "medium",
            Quality::Expert => "expert",
        })
    }
}

impl FromStr for Quality {
    type Err = DataError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "random" => Ok(Quality::Random),
            "medium" => Ok(Quality::Medium),
            "expert" => Ok(Quality::Expert),
            other => Err(DataError::Invalid(format!(
                "unknown quality '{other}' (known: random, medium, expert)"
            ))),
        }
    }
}

/// What to generate. Defaults follow the paper (Table "Number of trajectories per task").
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GenConfig {
    /// Problem id.
    pub problem: String,
    /// Data quality.
    pub quality: Quality,
    /// Episodes per task in the main data (paper: 100 for maze2d).
    pub episodes: usize,
    /// Episodes per task in the separate prompt set (paper: 5).
    pub prompt_episodes: usize,
    /// Uniform-random episodes per task for R_random (reference: 100).
    pub random_episodes: usize,
    /// The seed that fixes every episode.
    pub seed: u64,
    /// Reward variant; `None` takes the problem's default.
    pub reward: Option<RewardVariant>,
    /// Episode-end rule; `None` takes the problem's default.
    pub episode_end: Option<EpisodeEnd>,
}

impl GenConfig {
    /// The paper's sizes for `problem` at `quality`, seed 0.
    pub fn new(problem: &str, quality: Quality) -> Self {
        Self {
            problem: problem.to_string(),
            quality,
            episodes: 100,
            prompt_episodes: 5,
            random_episodes: 100,
            seed: 0,
            reward: None,
            episode_end: None,
        }
    }

    /// Sets the episodes per task.
    #[must_use]
    pub fn episodes(mut self, n: usize) -> Self {
        self.episodes = n;
        self
    }

    /// Sets the prompt-set size per task.
    #[must_use]
    pub fn prompt_episodes(mut self, n: usize) -> Self {
        self.prompt_episodes = n;
        self
    }

    /// Sets the number of random episodes behind R_random.
    #[must_use]
    pub fn random_episodes(mut self, n: usize) -> Self {
        self.random_episodes = n;
        self
    }

    /// Sets the seed.
    #[must_use]
    pub fn seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }

    /// Sets the reward variant.
    #[must_use]
    pub fn reward(mut self, reward: RewardVariant) -> Self {
        self.reward = Some(reward);
        self
    }

    /// Sets the episode-end rule.
    #[must_use]
    pub fn episode_end(mut self, end: EpisodeEnd) -> Self {
        self.episode_end = Some(end);
        self
    }
}

/// What [`generate`] did.
#[derive(Debug, Clone)]
pub struct GenReport {
    /// The manifest written.
    pub manifest: Manifest,
    /// Where.
    pub dir: PathBuf,
    /// Environment steps simulated, all kinds of episodes included.
    pub env_steps: usize,
    /// Fraction of main episodes that the expert solved, by its own report or by the task's
    /// success test (given for experts that report it only: maze2d).
    pub solved_rate: Option<f32>,
    /// Wall time, seconds.
    pub seconds: f64,
}

/// Builds a fresh policy for one episode of the task with this index (ML10's expert depends
/// on the task's meta-task).
type PolicyFactory = Box<dyn Fn(usize) -> Result<Box<dyn Policy>, DataError> + Sync>;

/// The policy that produces `quality` data for `problem`, its name for the manifest, and
/// whether it reports the task solved ([`Policy::solved`]; only the maze2d controller does).
fn policy_for(
    problem: &dyn Problem,
    quality: Quality,
) -> Result<(PolicyFactory, &'static str, bool), DataError> {
    let act_dim = problem.spec().act_dim;
    let id = problem.spec().id.as_str();
    match (id, quality) {
        (_, Quality::Random) => Ok((
            Box::new(move |_| Ok(Box::new(UniformRandom::new(act_dim, -1.0, 1.0)))),
            "uniform-random",
            false,
        )),
        ("maze2d", Quality::Expert) => {
            let layout = Maze2d::load()?.layout().clone();
            Ok((
                Box::new(move |_| Ok(Box::new(WaypointExpert::new(layout.clone())))),
                "d4rl-waypoint-controller",
                true,
            ))
        }
        ("maze2d", Quality::Medium) => Err(DataError::Invalid(
            "maze2d has no medium quality: the paper trains maze2d on the waypoint expert only (available: expert, random)".into(),
        )),
        ("ml1-reach" | "ml1-push" | "ml1-pick-place", Quality::Expert) => {
            let task = match id {
                "ml1-reach" => ScriptedTask::Reach,
                "ml1-push" => ScriptedTask::Push,
                _ => ScriptedTask::PickPlace,
            };
            Ok((
                Box::new(move |_| Ok(Box::new(MetaWorldExpert::new(task)))),
                "metaworld-scripted-policy",
                false,
            ))
        }
        ("ml10", Quality::Expert) => Ok((
            Box::new(|task| {
                let meta = MetaTask::of_task(task)
                    .ok_or_else(|| DataError::Invalid(format!("ml10 has no task {task}")))?;
                Ok(Box::new(MetaWorldExpert::new(ScriptedTask::for_meta_task(
                    meta,
                ))))
            }),
            "metaworld-scripted-policy",
            false,
        )),
        (id, q) => Err(DataError::Invalid(format!("no {q} generator for '{id}' yet"))),
    }
}

/// Kinds of episodes, the second element of every episode's seed path.
#[derive(Clone, Copy)]
enum Kind {
    Main = 0,
    Prompt = 1,
    RandomReference = 2,
}

/// Attempts per episode before a faulting simulator is reported as an error.
const MAX_ATTEMPTS: u64 = 10;

struct Job {
    task: usize,
    kind: Kind,
    episode: usize,
}

struct Outcome {
    episode: Episode,
    solved: bool,
    faults: usize,
}

fn run_job(
    problem: &dyn Problem,
    options: EnvOptions,
    factory: &PolicyFactory,
    random: &PolicyFactory,
    seed: u64,
    job: &Job,
) -> Result<Outcome, DataError> {
    let mut env = problem.make_env(job.task, options)?;
    let mut policy = match job.kind {
        Kind::RandomReference => random(job.task)?,
        Kind::Main | Kind::Prompt => factory(job.task)?,
    };
    for attempt in 0..MAX_ATTEMPTS {
        let path = [
            job.task as u64,
            job.kind as u64,
            job.episode as u64,
            attempt,
        ];
        let rollout = run_episode(
            env.as_mut(),
            policy.as_mut(),
            derive_seed(seed, &path),
            derive_seed(seed, &[path[0], path[1], path[2], path[3], 1]),
        )?;
        if !rollout.faulted {
            return Ok(Outcome {
                solved: rollout.solved_at.is_some() || rollout.episode.success,
                episode: rollout.episode,
                faults: attempt as usize,
            });
        }
    }
    Err(DataError::Invalid(format!(
        "task {} episode {}: the simulator faulted {MAX_ATTEMPTS} times in a row",
        job.task, job.episode
    )))
}

fn mean_std_max(values: &[f32]) -> (f32, f32, f32) {
    let n = values.len().max(1) as f64;
    let mean = values.iter().map(|&v| f64::from(v)).sum::<f64>() / n;
    let var = values
        .iter()
        .map(|&v| (f64::from(v) - mean).powi(2))
        .sum::<f64>()
        / n;
    let max = values.iter().copied().fold(f32::NEG_INFINITY, f32::max);
    (mean as f32, var.sqrt() as f32, max)
}

/// One task's episodes for [`write_task`].
pub(crate) struct TaskEpisodes<'a> {
    /// The task.
    pub task: &'a Task,
    /// Main data.
    pub main: &'a [Episode],
    /// The separate Trajectory-DT prompt set.
    pub prompts: &'a [Episode],
    /// R_random of the normalised score.
    pub random_return: f32,
}

/// Writes a task's main and prompt `.npz` into `staging` and returns its manifest record.
pub(crate) fn write_task(
    staging: &Staging,
    spec: &ProblemSpec,
    d: TaskEpisodes<'_>,
) -> Result<TaskRecord, DataError> {
    let write = |name: String, set: &[Episode]| -> Result<(String, String), DataError> {
        let arrays = TaskArrays::from_episodes(set, spec.obs_dim, spec.act_dim);
        let bytes = npz::encode(&arrays.to_arrays(), Path::new(&name))?;
        Ok((staging.write(&name, &bytes)?, name))
    };
    let (sha256, file) = write(format!("task_{:02}.npz", d.task.index), d.main)?;
    let (prompt_sha256, prompt_file) =
        write(format!("task_{:02}_prompt.npz", d.task.index), d.prompts)?;
    let returns: Vec<f32> = d.main.iter().map(Episode::ret).collect();
    let (return_mean, return_std, return_max) = mean_std_max(&returns);
    Ok(TaskRecord {
        index: d.task.index,
        param: d.task.param.clone(),
        split: d.task.split,
        file,
        sha256,
        episodes: d.main.len(),
        transitions: d.main.iter().map(Episode::len).sum(),
        return_mean,
        return_std,
        return_max,
        random_return: d.random_return,
        success_rate: d.main.iter().filter(|e| e.success).count() as f32 / d.main.len() as f32,
        prompt_file,
        prompt_sha256,
        prompt_episodes: d.prompts.len(),
    })
}

/// The manifest of a dataset generated for `cfg` by `generator`.
pub(crate) fn manifest(
    spec: &ProblemSpec,
    cfg: &GenConfig,
    options: EnvOptions,
    generator: &str,
    faulted_episodes: usize,
    tasks: Vec<TaskRecord>,
) -> Manifest {
    Manifest {
        format_version: FORMAT_VERSION,
        problem: spec.id.clone(),
        quality: cfg.quality.to_string(),
        reward: options.reward.unwrap_or(spec.default_reward()),
        generator: generator.to_string(),
        seed: cfg.seed,
        crate_version: env!("CARGO_PKG_VERSION").to_string(),
        obs_dim: spec.obs_dim,
        act_dim: spec.act_dim,
        task_dim: spec.task_dim,
        episode_len: spec.episode_len,
        episode_end: options.episode_end.unwrap_or(spec.episode_end),
        episodes_per_task: cfg.episodes,
        faulted_episodes,
        tasks,
        wall_seconds: None,
        physics_revision: Some(spec.physics_revision.clone()),
    }
}

/// Generates the dataset `cfg` describes into `out`, atomically: on any error, or if the
/// process dies, `out` is left as it was.
pub fn generate(cfg: &GenConfig, out: &Path, bar: &ProgressBar) -> Result<GenReport, DataError> {
    let start = Instant::now();
    let problem = problem(&cfg.problem)?;
    let spec = problem.spec().clone();
    let reward = cfg.reward.unwrap_or(spec.default_reward());
    spec.check_reward(reward)?;
    if cfg.episodes == 0 {
        return Err(DataError::Invalid("--episodes must be at least 1".into()));
    }
    if cfg.random_episodes == 0 {
        return Err(DataError::Invalid(
            "--random-episodes must be at least 1: their mean return is R_random of the score"
                .into(),
        ));
    }
    let end = cfg.episode_end.unwrap_or(spec.episode_end);
    spec.check_episode_end(end)?;
    let options = EnvOptions::default().reward(reward).episode_end(end);
    let (factory, generator, reports_solved) = policy_for(problem.as_ref(), cfg.quality)?;
    let (random, _, _) = policy_for(problem.as_ref(), Quality::Random)?;
    let staging = Staging::new(out)?;

    let mut jobs = Vec::new();
    for task in &spec.tasks {
        for (kind, count) in [
            (Kind::Main, cfg.episodes),
            (Kind::Prompt, cfg.prompt_episodes),
            (Kind::RandomReference, cfg.random_episodes),
        ] {
            jobs.extend((0..count).map(|episode| Job {
                task: task.index,
                kind,
                episode,
            }));
        }
    }
    bar.set_length(jobs.len() as u64);
    let outcomes: Vec<Outcome> = jobs
        .par_iter()
        .map(|job| {
            let r = run_job(problem.as_ref(), options, &factory, &random, cfg.seed, job);
            bar.inc(1);
            r
        })
        .collect::<Result<_, _>>()?;

    let mut records = Vec::with_capacity(spec.tasks.len());
    let (mut env_steps, mut faults, mut solved, mut main_total) = (0, 0, 0, 0);
    let mut rest = outcomes.as_slice();
    for task in &spec.tasks {
        let (main, tail) = rest.split_at(cfg.episodes);
        let (prompts, tail) = tail.split_at(cfg.prompt_episodes);
        let (randoms, tail) = tail.split_at(cfg.random_episodes);
        rest = tail;
        for o in main.iter().chain(prompts).chain(randoms) {
            env_steps += o.episode.len();
            faults += o.faults;
        }
        solved += main.iter().filter(|o| o.solved).count();
        main_total += main.len();
        let episodes = |set: &[Outcome]| set.iter().map(|o| o.episode.clone()).collect::<Vec<_>>();
        let random_returns: Vec<f32> = randoms.iter().map(|o| o.episode.ret()).collect();
        records.push(write_task(
            &staging,
            &spec,
            TaskEpisodes {
                task,
                main: &episodes(main),
                prompts: &episodes(prompts),
                random_return: mean_std_max(&random_returns).0,
            },
        )?);
    }
    let manifest = manifest(&spec, cfg, options, generator, faults, records);
    let dir = staging.commit(&manifest)?;
    Ok(GenReport {
        manifest,
        dir,
        env_steps,
        solved_rate: (cfg.quality == Quality::Expert && reports_solved)
            .then(|| solved as f32 / main_total as f32),
        seconds: start.elapsed().as_secs_f64(),
    })
}

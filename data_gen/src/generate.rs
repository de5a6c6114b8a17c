//! The engine of `mpdt gen`: run a policy on every task and write the dataset.

use std::fmt;
use std::path::{Path, PathBuf};
use std::str::FromStr;
use std::time::Instant;

use indicatif::ProgressBar;
use physics_envs::seeding::derive_seed;
use physics_envs::{
    DataSource, EnvOptions, EpisodeEnd, Problem, ProblemSpec, RewardVariant, Task, problem,
};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::dataset::Staging;
use crate::manifest::FORMAT_VERSION;
use crate::policy::{PolicyFactory, UniformRandom};
use crate::recipe::recipe;
use crate::rollout::run_episode;
use crate::{DataError, Episode, Manifest, TaskArrays, TaskRecord, npz};

/// Data quality, as in the paper's random / medium / expert datasets.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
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

/// Uniform-random episodes per task behind R_random (the reference's 100).
pub const RANDOM_REFERENCE_EPISODES: usize = 100;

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
            random_episodes: RANDOM_REFERENCE_EPISODES,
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
    /// Environment steps simulated by this run, all kinds of episodes included.
    pub env_steps: usize,
    /// Tasks read back from an earlier, interrupted run of the same command instead of being
    /// simulated (their steps are not in `env_steps`).
    pub resumed_tasks: usize,
    /// Fraction of main episodes that the expert solved, by its own report or by the task's
    /// success test (given for experts that report it only: maze2d).
    pub solved_rate: Option<f32>,
    /// Wall time, seconds.
    pub seconds: f64,
}

/// Where a generation's main and prompt episodes come from.
pub(crate) struct Source {
    /// The policy of each task's episodes.
    pub factory: PolicyFactory,
    /// Its name, for the manifest's `generator`.
    pub name: &'static str,
    /// Whether it reports the task solved ([`Policy::solved`]; only the maze2d controller does).
    pub reports_solved: bool,
    /// What else fixes its episodes (a SAC rollout's snapshots), part of the key under which a
    /// partial generation is resumed; empty for the fixed experts.
    pub provenance: serde_json::Value,
}

impl Source {
    fn fixed(factory: PolicyFactory, name: &'static str, reports_solved: bool) -> Self {
        Self {
            factory,
            name,
            reports_solved,
            provenance: serde_json::Value::Null,
        }
    }
}

/// The policy that produces `quality` data for `problem`: uniform random, or the scripted
/// expert of its [`crate::recipe`] (SAC data have their own engine, [`crate::generate_sac`]).
pub(crate) fn policy_for(problem: &dyn Problem, quality: Quality) -> Result<Source, DataError> {
    let spec = problem.spec();
    let (id, act_dim) = (spec.id.as_str(), spec.act_dim);
    if quality == Quality::Random {
        return Ok(Source::fixed(
            Box::new(move |_| Ok(Box::new(UniformRandom::new(act_dim, -1.0, 1.0)))),
            "uniform-random",
            false,
        ));
    }
    if spec.paper.data == DataSource::Sac {
        return Err(DataError::Invalid(format!(
            "{id}'s {quality} data come from SAC learners (mpdt gen --quality {quality} trains them)"
        )));
    }
    if quality == Quality::Medium {
        return Err(DataError::Invalid(format!(
            "{id} has no medium quality: its data come from a scripted expert (available: \
             expert, random)"
        )));
    }
    let expert = recipe(id).and_then(|r| r.expert).ok_or_else(|| {
        DataError::Invalid(format!(
            "no scripted expert for '{id}': register one with data_gen::recipe::register_recipe"
        ))
    })?;
    Ok(Source::fixed(
        (expert.build)(problem)?,
        expert.name,
        expert.reports_solved,
    ))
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

/// Task `task`'s episodes in the order its files are written from: main, prompt, then the
/// random-reference ones.
fn task_jobs(task: usize, cfg: &GenConfig) -> impl Iterator<Item = Job> {
    [
        (Kind::Main, cfg.episodes),
        (Kind::Prompt, cfg.prompt_episodes),
        (Kind::RandomReference, cfg.random_episodes),
    ]
    .into_iter()
    .flat_map(move |(kind, count)| {
        (0..count).map(move |episode| Job {
            task,
            kind,
            episode,
        })
    })
}

struct Outcome {
    episode: Episode,
    solved: bool,
    faults: usize,
}

/// Episodes simulated together before their tasks' files are written: a killed generation
/// loses at most this much work (about one task at the paper's 205 episodes per task).
const CHUNK_EPISODES: usize = 256;

/// A task whose files are written, with the counts the report sums: what a resumed
/// generation reads back instead of simulating the task again (`task_XX.done.json`).
#[derive(Debug, Serialize, Deserialize)]
struct FinishedTask {
    record: TaskRecord,
    env_steps: usize,
    faults: usize,
    solved: usize,
}

impl FinishedTask {
    fn file(task: usize) -> String {
        format!("task_{task:02}.done.json")
    }

    /// The finished task staged by an earlier run, if its record and both files (checked
    /// against the record's sha256) are there.
    fn staged(staging: &Staging, task: usize) -> Option<Self> {
        let done: Self = serde_json::from_slice(&staging.read(&Self::file(task))?).ok()?;
        let intact = |file: &str, sha: &str| {
            staging
                .read(file)
                .is_some_and(|b| crate::dataset::sha256_hex(&b) == sha)
        };
        let r = &done.record;
        (intact(&r.file, &r.sha256) && intact(&r.prompt_file, &r.prompt_sha256)).then_some(done)
    }

    /// Writes one task's files from its outcomes (main, prompt, then random-reference
    /// episodes), then its record: the record last, so a task counts as finished only whole.
    fn write(
        staging: &Staging,
        spec: &ProblemSpec,
        task: &Task,
        cfg: &GenConfig,
        outcomes: &[Outcome],
    ) -> Result<Self, DataError> {
        let (main, tail) = outcomes.split_at(cfg.episodes);
        let (prompts, randoms) = tail.split_at(cfg.prompt_episodes);
        let episodes = |set: &[Outcome]| set.iter().map(|o| o.episode.clone()).collect::<Vec<_>>();
        let random_returns: Vec<f32> = randoms.iter().map(|o| o.episode.ret()).collect();
        let record = write_task(
            staging,
            spec,
            TaskEpisodes {
                task,
                main: &episodes(main),
                prompts: &episodes(prompts),
                random_return: mean_std_max(&random_returns).0,
            },
        )?;
        let done = Self {
            record,
            env_steps: outcomes.iter().map(|o| o.episode.len()).sum(),
            faults: outcomes.iter().map(|o| o.faults).sum(),
            solved: main.iter().filter(|o| o.solved).count(),
        };
        let json = serde_json::to_vec(&done).expect("a task record serialises");
        staging.write(&Self::file(task.index), &json)?;
        Ok(done)
    }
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
        build_commit: Some(crate::BUILD_COMMIT.to_string()),
    }
}

/// Every setting that fixes a generation's files: a staged partial generation is resumed only
/// under the same.
fn generation(cfg: &GenConfig, spec: &ProblemSpec, source: &Source) -> String {
    let mut key = serde_json::json!({
        "config": cfg,
        "physics_revision": spec.physics_revision,
        "crate_version": env!("CARGO_PKG_VERSION"),
    });
    if !source.provenance.is_null() {
        key["source"] = source.provenance.clone();
    }
    serde_json::to_string_pretty(&key).expect("the generation settings serialise")
}

/// Generates the dataset `cfg` describes into `out`, atomically: on any error, or if the
/// process dies, `out` is left as it was. Resumable: finished tasks are staged in
/// `.NAME.mpdt-partial` beside `out`, and the same command run again simulates only the
/// others (episodes are seeded by task and index, so the files are the same either way).
///
/// ```
/// use data_gen::{Dataset, GenConfig, Quality, generate};
/// let dir = tempfile::tempdir()?;
/// let cfg = GenConfig::new("maze2d", Quality::Expert)
///     .episodes(1)
///     .prompt_episodes(1)
///     .random_episodes(1);
/// let report = generate(&cfg, &dir.path().join("maze"), &indicatif::ProgressBar::hidden())?;
/// let data = Dataset::open(&report.dir)?;
/// assert_eq!(data.manifest().tasks.len(), 26);
/// assert_eq!(data.task(0)?.episodes().len(), 1);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn generate(cfg: &GenConfig, out: &Path, bar: &ProgressBar) -> Result<GenReport, DataError> {
    let problem = problem(&cfg.problem)?;
    let source = policy_for(problem.as_ref(), cfg.quality)?;
    generate_from(problem.as_ref(), cfg, source, out, bar, None)
}

/// Gives a generation's wall time so far, seconds, for its manifest (a SAC generation's
/// learners and rollouts together).
pub(crate) type WallClock<'a> = &'a dyn Fn() -> Result<f64, DataError>;

/// [`generate`] with the main and prompt episodes from `source`; `wall` fills the manifest's
/// `wall_seconds`.
pub(crate) fn generate_from(
    problem: &dyn Problem,
    cfg: &GenConfig,
    source: Source,
    out: &Path,
    bar: &ProgressBar,
    wall: Option<WallClock<'_>>,
) -> Result<GenReport, DataError> {
    let start = Instant::now();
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
    let random = policy_for(problem, Quality::Random)?.factory;
    let (staging, _) = Staging::resumable(out, &generation(cfg, &spec, &source))?;

    let per_task = cfg.episodes + cfg.prompt_episodes + cfg.random_episodes;
    bar.set_length((spec.tasks.len() * per_task) as u64);
    let mut done: Vec<FinishedTask> = Vec::with_capacity(spec.tasks.len());
    let (mut env_steps, mut resumed_tasks) = (0, 0);
    for chunk in spec.tasks.chunks((CHUNK_EPISODES / per_task).max(1)) {
        let mut finished: Vec<Option<FinishedTask>> = chunk
            .iter()
            .map(|task| FinishedTask::staged(&staging, task.index))
            .collect();
        let reused = finished.iter().flatten().count();
        resumed_tasks += reused;
        bar.inc((reused * per_task) as u64);
        let jobs: Vec<Job> = chunk
            .iter()
            .zip(&finished)
            .filter(|(_, f)| f.is_none())
            .flat_map(|(task, _)| task_jobs(task.index, cfg))
            .collect();
        let outcomes: Vec<Outcome> = jobs
            .par_iter()
            .map(|job| {
                let r = run_job(problem, options, &source.factory, &random, cfg.seed, job);
                bar.inc(1);
                r
            })
            .collect::<Result<_, _>>()?;
        let mut rest = outcomes.as_slice();
        for (task, slot) in chunk.iter().zip(&mut finished) {
            if slot.is_some() {
                continue;
            }
            let (mine, tail) = rest.split_at(per_task);
            rest = tail;
            let task_done = FinishedTask::write(&staging, &spec, task, cfg, mine)?;
            env_steps += task_done.env_steps;
            *slot = Some(task_done);
        }
        done.extend(finished.into_iter().flatten());
    }
    let (mut faults, mut solved, mut main_total) = (0, 0, 0);
    let mut records = Vec::with_capacity(done.len());
    for d in done {
        staging.remove(&FinishedTask::file(d.record.index))?;
        faults += d.faults;
        solved += d.solved;
        main_total += d.record.episodes;
        records.push(d.record);
    }
    let mut manifest = manifest(&spec, cfg, options, source.name, faults, records);
    manifest.wall_seconds = wall.map(|w| w()).transpose()?;
    let dir = staging.commit(&manifest)?;
    Ok(GenReport {
        manifest,
        dir,
        env_steps,
        resumed_tasks,
        solved_rate: (cfg.quality == Quality::Expert && source.reports_solved)
            .then(|| solved as f32 / main_total as f32),
        seconds: start.elapsed().as_secs_f64(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experts::metaworld::{MetaWorldExpert, ScriptedTask};
    use crate::policy::Policy;
    use physics_envs::tasks::ml10::{MetaTask, Ml10, TASKS_PER_META_TASK};

    /// ML10's generator drives every task with its own meta-task's scripted expert.
    #[test]
    fn ml10_data_come_from_each_meta_task_s_expert() {
        let p = Ml10::load().unwrap();
        let source = policy_for(&p, Quality::Expert).unwrap();
        assert_eq!(source.name, "metaworld-scripted-policy");
        let factory = source.factory;
        for (m, meta) in MetaTask::ALL.into_iter().enumerate() {
            let task = m * TASKS_PER_META_TASK + 3;
            let mut env = p.make_env(task, EnvOptions::default()).unwrap();
            let mut obs = env.reset(0);
            let mut built = factory(task).unwrap();
            let mut expert = MetaWorldExpert::new(ScriptedTask::for_meta_task(meta));
            for _ in 0..30 {
                let state = env.privileged();
                let action = built.act(&obs, &state);
                assert_eq!(action, expert.act(&obs, &state), "{}", meta.id());
                obs = env.step(&action).unwrap().obs;
            }
        }
        assert!(factory(p.spec().tasks.len() * 2).is_err());
    }

    /// A killed generation resumes: finished tasks are read back, not simulated again; a task
    /// whose staged file was damaged is simulated again, and the result is byte for byte what
    /// one uninterrupted run writes.
    #[test]
    fn a_staged_partial_generation_is_resumed() {
        let root = tempfile::tempdir().unwrap();
        let cfg = GenConfig::new("maze2d", Quality::Expert)
            .episodes(2)
            .prompt_episodes(1)
            .random_episodes(1);
        let whole = root.path().join("whole");
        generate(&cfg, &whole, &ProgressBar::hidden()).unwrap();

        // What a run killed after three tasks leaves: tasks 0-2 staged, task 0 from other
        // episodes (seed 99, so its reuse shows), task 1's main file damaged.
        let p = problem("maze2d").unwrap();
        let spec = p.spec();
        let resumed = root.path().join("resumed");
        let source = policy_for(p.as_ref(), cfg.quality).unwrap();
        let (staging, again) =
            Staging::resumable(&resumed, &generation(&cfg, spec, &source)).unwrap();
        assert!(!again);
        let factory = source.factory;
        let random = policy_for(p.as_ref(), Quality::Random).unwrap().factory;
        for task in 0..3 {
            let seed = if task == 0 { 99 } else { cfg.seed };
            let outcomes: Vec<Outcome> = task_jobs(task, &cfg)
                .map(|job| {
                    run_job(
                        p.as_ref(),
                        EnvOptions::default(),
                        &factory,
                        &random,
                        seed,
                        &job,
                    )
                    .unwrap()
                })
                .collect();
            FinishedTask::write(&staging, spec, &spec.tasks[task], &cfg, &outcomes).unwrap();
        }
        staging.write("task_01.npz", b"half a file").unwrap();
        let reused = staging.read("task_00.npz").unwrap();
        drop(staging);

        let report = generate(&cfg, &resumed, &ProgressBar::hidden()).unwrap();
        assert_eq!(report.resumed_tasks, 2, "tasks 0 and 2; 1 was damaged");
        assert_eq!(
            report.manifest.build_commit.as_deref(),
            Some(crate::BUILD_COMMIT)
        );
        let file = |dir: &Path, name: &str| std::fs::read(dir.join(name)).unwrap();
        assert_eq!(file(&resumed, "task_00.npz"), reused);
        assert_ne!(file(&whole, "task_00.npz"), reused);
        for task in 1..spec.tasks.len() {
            for name in [
                format!("task_{task:02}.npz"),
                format!("task_{task:02}_prompt.npz"),
            ] {
                assert_eq!(file(&resumed, &name), file(&whole, &name), "{name}");
            }
        }
        let names: Vec<String> = std::fs::read_dir(&resumed)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        assert!(
            names
                .iter()
                .all(|n| n.ends_with(".npz") || n == crate::dataset::MANIFEST),
            "{names:?}"
        );
        assert!(!root.path().join(".resumed.mpdt-partial").exists());
    }
}

//! `ROOT/streams/`: the per-task learner streams of a SAC generation, finished or in progress.
//!
//! ```text
//! ROOT/streams/config.json                     the SacGenConfig the streams are made with
//! ROOT/streams/wall.json                       the generation's wall time so far, seconds
//! ROOT/streams/task_NN.checkpoint.safetensors  per-task mode: task NN's learner mid-run
//! ROOT/streams/learner_GG.checkpoint.safetensors  multi-task mode: learner GG mid-run
//! ROOT/streams/{task_NN,learner_GG}.metrics.jsonl  the learner's episodes and losses, one line
//!                                              each ([`crate::sac_log`])
//! ROOT/streams/actors/learner_GG/round_RRRR.safetensors  multi-task mode: learner GG's actor
//!                                              after round RRRR ([`crate::sac_rollouts`])
//! ROOT/streams/task_NN.npz                     task NN's whole stream (D4RL arrays), once finished
//! ROOT/streams/task_NN.json                    its step and fault counts and the npz's sha256
//! ```
//!
//! Resuming: opening a root with the same settings keeps what is there; a finished learner's
//! streams are loaded, an unfinished learner continues from its checkpoint
//! ([`crate::sac_checkpoint`], written every [`SacGenConfig::checkpoint_every`] of its steps, at
//! the end of an episode) and ends bit-identical to an uninterrupted run; different settings are
//! refused. A learner's finished streams replace its checkpoint. Every file is written
//! atomically. The wall time adds each run's time up to its last checkpoint or finished
//! learner, so a killed run's time counts too.

use std::fs;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Instant;

use indicatif::ProgressBar;
use physics_envs::{EnvOptions, Problem, ProblemSpec, RewardVariant, problem};
use serde::{Deserialize, Serialize};

use crate::dataset::{sha256_hex, write_atomic};
use crate::sac_gen::SacMode;
use crate::sac_log::SacLog;
use crate::sac_rollouts::{save_snapshot, snapshot_path};
use crate::sac_stream::{GroupLearner, LearnerStream};
use crate::{DataError, SacGenConfig, TaskArrays, npz, sac_checkpoint};

/// The progress of a SAC generation: tasks whose stream is ready, and environment steps over
/// all tasks (resumed steps count as done).
#[derive(Debug, Clone)]
pub struct SacProgress {
    /// Tasks finished (trained in this run or loaded).
    pub tasks: ProgressBar,
    /// Environment steps.
    pub steps: ProgressBar,
}

impl SacProgress {
    /// Bars that draw nothing (tests, libraries).
    pub fn hidden() -> Self {
        Self {
            tasks: ProgressBar::hidden(),
            steps: ProgressBar::hidden(),
        }
    }
}

/// Step and fault counts of a finished stream (`task_NN.json`), and the sha256 of its
/// `task_NN.npz`, verified when the stream is loaded.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct StreamMeta {
    env_steps: u64,
    faulted: usize,
    sha256: String,
}

/// `wall.json`.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
struct WallRecord {
    seconds: f64,
}

/// The generation's wall time: what earlier runs recorded plus this run's time so far.
#[derive(Debug)]
struct WallClock {
    path: PathBuf,
    before: f64,
    start: Instant,
    /// Serialises the writers (tasks finish on several threads).
    write: Mutex<()>,
}

impl WallClock {
    fn open(path: PathBuf) -> Result<Self, DataError> {
        let before = match fs::read(&path) {
            Ok(bytes) => {
                let r: WallRecord = serde_json::from_slice(&bytes)
                    .map_err(|e| DataError::malformed(&path, e.to_string()))?;
                r.seconds
            }
            Err(_) => 0.0,
        };
        Ok(Self {
            path,
            before,
            start: Instant::now(),
            write: Mutex::new(()),
        })
    }

    fn seconds(&self) -> f64 {
        self.before + self.start.elapsed().as_secs_f64()
    }

    fn save(&self) -> Result<(), DataError> {
        let _guard = self.write.lock().unwrap_or_else(|e| e.into_inner());
        let record = WallRecord {
            seconds: self.seconds(),
        };
        let json = serde_json::to_vec(&record).expect("wall time serialises");
        write_atomic(&self.path, &json)
    }
}

/// What [`Streams::advance`] did to one learner.
#[derive(Debug, Clone)]
pub struct Advance {
    /// Each of its tasks' whole stream (task index, stream), once all have reached the budget.
    pub finished: Option<Vec<(usize, LearnerStream)>>,
    /// Environment steps simulated by this call.
    pub env_steps: u64,
}

/// An opened `ROOT/streams/` (module doc).
pub struct Streams {
    problem: Box<dyn Problem>,
    cfg: SacGenConfig,
    reward: RewardVariant,
    dir: PathBuf,
    clock: WallClock,
}

impl Streams {
    /// Checks `cfg`, then opens (or starts) the streams of `root`; refuses a root whose
    /// streams were made with other settings.
    pub fn open(cfg: &SacGenConfig, root: &Path) -> Result<Self, DataError> {
        let problem = problem(&cfg.problem)?;
        let spec = problem.spec();
        let reward = cfg.reward.unwrap_or(spec.default_reward());
        spec.check_reward(reward)?;
        let window = cfg.episodes + cfg.prompt_episodes;
        let groups = cfg.groups(spec.tasks.len());
        if groups.iter().any(Vec::is_empty) {
            return Err(DataError::Invalid(format!(
                "{} learners for {} tasks leave a learner without a task",
                groups.len(),
                spec.tasks.len()
            )));
        }
        // every task's random window lies in its learner's warm-up (rounds play all its tasks)
        let per_learner = groups.iter().map(Vec::len).max().unwrap_or(1);
        let warm_up = (window * spec.episode_len * per_learner) as u64;
        if cfg.episodes == 0 || warm_up > cfg.sac.learning_starts {
            return Err(DataError::Invalid(format!(
                "{} + {} episodes of {} steps for each of a learner's {per_learner} tasks must \
                 be at least 1 and fit in the {}-step random warm-up",
                cfg.prompt_episodes, cfg.episodes, spec.episode_len, cfg.sac.learning_starts
            )));
        }
        let resolved = SacGenConfig {
            reward: Some(reward),
            ..cfg.clone()
        };
        let dir = root.join("streams");
        fs::create_dir_all(&dir).map_err(DataError::io(&dir))?;
        let config_path = dir.join("config.json");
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
        let clock = WallClock::open(dir.join("wall.json"))?;
        Ok(Self {
            problem,
            cfg: resolved,
            reward,
            dir,
            clock,
        })
    }

    /// The settings, with the reward variant resolved.
    pub fn config(&self) -> &SacGenConfig {
        &self.cfg
    }

    /// The problem's spec.
    pub fn spec(&self) -> &ProblemSpec {
        self.problem.spec()
    }

    /// The problem.
    pub fn problem(&self) -> &dyn Problem {
        self.problem.as_ref()
    }

    /// `ROOT/streams`.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The reward variant of the datasets.
    pub fn reward(&self) -> RewardVariant {
        self.reward
    }

    /// Records the generation's wall time so far (earlier runs included) in `wall.json` and
    /// returns it, seconds.
    pub fn record_wall_time(&self) -> Result<f64, DataError> {
        self.clock.save()?;
        Ok(self.clock.seconds())
    }

    fn path(&self, task: usize, ext: &str) -> PathBuf {
        self.dir.join(format!("task_{task:02}.{ext}"))
    }

    /// Advances learner `g` (over `tasks`) until each of its tasks has `steps` environment
    /// steps (at most the budget, `steps_per_task`, and at the end of an episode), from its
    /// checkpoint if it has one, and checkpoints it on the way and where it stops. Once every
    /// task has reached the budget the streams are saved as finished and returned.
    /// `progress.steps` advances with every episode.
    pub fn advance(
        &self,
        g: usize,
        tasks: &[usize],
        steps: u64,
        progress: &SacProgress,
    ) -> Result<Advance, DataError> {
        let spec = self.problem.spec();
        let budget = self.cfg.steps_per_task;
        let finished = |t: usize| self.path(t, "npz").exists() && self.path(t, "json").exists();
        let checkpoint = self.checkpoint_path(g, tasks);
        if tasks.iter().all(|&t| finished(t)) {
            let streams = tasks
                .iter()
                .map(|&t| Ok((t, self.load_finished(t)?)))
                .collect::<Result<Vec<_>, DataError>>()?;
            remove_if_present(&checkpoint)?;
            progress.steps.inc(budget * tasks.len() as u64);
            return Ok(Advance {
                finished: Some(streams),
                env_steps: 0,
            });
        }
        let (obs_dim, act_dim) = (spec.obs_dim, spec.act_dim);
        let mut learner = if checkpoint.exists() {
            let sac = self.cfg.learner_sac(g);
            sac_checkpoint::load(&checkpoint, tasks, &sac, obs_dim, act_dim)?
        } else {
            self.cfg.new_learner(g, tasks, spec)
        };
        let resumed = learner.env_steps();
        progress.steps.inc(resumed);
        let mut log = SacLog::open(&self.log_path(g, tasks), resumed)?;
        let mut saved = resumed;
        // SAC learns from the per-step reward; delayed datasets are written from it
        let options = EnvOptions::default().reward(self.reward.per_step());
        let mut envs = tasks
            .iter()
            .map(|&t| self.problem.make_env(t, options))
            .collect::<Result<Vec<_>, _>>()?;
        let target = steps.min(budget);
        let below_budget = |l: &GroupLearner| l.tasks.iter().any(|t| t.stream.env_steps < budget);
        // a goal-conditioned learner's actor after every round, for rollout datasets
        let last_task = tasks.last().copied();
        let snapshots = matches!(self.cfg.mode, SacMode::MultiTask { .. });
        learner.run(&mut envs, target, |l, episode| {
            progress.steps.inc(episode.length);
            log.append(episode)?;
            if snapshots && Some(episode.task) == last_task {
                let path = snapshot_path(&self.dir, g, episode.episode);
                save_snapshot(&path, &l.learner.actor_snapshot(), episode.episode)?;
            }
            let at = l.env_steps();
            if below_budget(l) && at - saved >= self.cfg.checkpoint_every {
                log.flush()?;
                self.checkpoint(&checkpoint, l)?;
                saved = at;
            }
            Ok(())
        })?;
        let env_steps = learner.env_steps() - resumed;
        log.flush()?;
        if below_budget(&learner) {
            if learner.env_steps() > saved {
                self.checkpoint(&checkpoint, &learner)?;
            }
            return Ok(Advance {
                finished: None,
                env_steps,
            });
        }
        for t in &learner.tasks {
            let (data_path, meta_path) = (self.path(t.task, "npz"), self.path(t.task, "json"));
            let arrays = TaskArrays::from_episodes(&t.stream.episodes, obs_dim, act_dim);
            let bytes = npz::encode(&arrays.to_arrays(), &data_path)?;
            write_atomic(&data_path, &bytes)?;
            let meta = StreamMeta {
                env_steps: t.stream.env_steps,
                faulted: t.stream.faulted,
                sha256: sha256_hex(&bytes),
            };
            let json = serde_json::to_vec_pretty(&meta).expect("stream meta serialises");
            write_atomic(&meta_path, &json)?;
        }
        remove_if_present(&checkpoint)?;
        self.clock.save()?;
        Ok(Advance {
            finished: Some(
                learner
                    .tasks
                    .into_iter()
                    .map(|t| (t.task, t.stream))
                    .collect(),
            ),
            env_steps,
        })
    }

    /// The learner's episode log ([`crate::sac_log`]), named as its checkpoint.
    fn log_path(&self, g: usize, tasks: &[usize]) -> PathBuf {
        let checkpoint = self.checkpoint_path(g, tasks);
        let name = checkpoint.file_name().unwrap_or_default().to_string_lossy();
        checkpoint.with_file_name(name.replace(".checkpoint.safetensors", ".metrics.jsonl"))
    }

    /// A per-task learner's checkpoint is named by its task, a multi-task learner's by its
    /// index.
    fn checkpoint_path(&self, g: usize, tasks: &[usize]) -> PathBuf {
        match self.cfg.mode {
            SacMode::PerTask => self.path(tasks[0], "checkpoint.safetensors"),
            SacMode::MultiTask { .. } => self
                .dir
                .join(format!("learner_{g:02}.checkpoint.safetensors")),
        }
    }

    fn checkpoint(&self, path: &Path, learner: &GroupLearner) -> Result<(), DataError> {
        sac_checkpoint::save(path, learner, self.problem.spec().obs_dim)?;
        self.clock.save()
    }

    fn load_finished(&self, task: usize) -> Result<LearnerStream, DataError> {
        let spec = self.problem.spec();
        let (data_path, meta_path) = (&self.path(task, "npz"), &self.path(task, "json"));
        let text = fs::read_to_string(meta_path).map_err(DataError::io(meta_path))?;
        let meta: StreamMeta = serde_json::from_str(&text)
            .map_err(|e| DataError::malformed(meta_path, e.to_string()))?;
        let bytes = fs::read(data_path).map_err(DataError::io(data_path))?;
        let actual = sha256_hex(&bytes);
        if actual != meta.sha256 {
            return Err(DataError::Checksum {
                path: data_path.clone(),
                expected: meta.sha256,
                actual,
            });
        }
        let arrays = npz::decode(&bytes, data_path)?;
        let data = TaskArrays::from_arrays(arrays, spec.obs_dim, spec.act_dim, data_path)?;
        Ok(LearnerStream {
            episodes: data.episodes(),
            env_steps: meta.env_steps,
            faulted: meta.faulted,
        })
    }
}

fn remove_if_present(path: &Path) -> Result<(), DataError> {
    match fs::remove_file(path) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(DataError::io(path)(e)),
        _ => Ok(()),
    }
}

//! The problem registry: every benchmark of the paper by id, with its dimensions and tasks.

use std::fmt;

use serde::{Deserialize, Serialize};

use crate::delayed_reward::DelayedReward;
use crate::episode_end::{EndAtSuccess, EpisodeEnd};
use crate::obs_bounds::ObsBounds;
use crate::paper_defaults::PaperDefaults;
use crate::tasks::ant_dir::AntDir;
use crate::tasks::cheetah_vel::CheetahVel;
use crate::tasks::maze_goal::Maze2d;
use crate::tasks::ml1::{Ml1, Ml1Kind};
use crate::tasks::ml10::Ml10;
use crate::time_limit::TimeLimit;
use crate::{Camera, Env, ProblemError};
use registry::{Entry, Registry};

/// One entry of the problem registry: an id and how to build the problem. Everything else a
/// problem declares (dimensions, tasks, splits, the paper's defaults and its data source) comes
/// from its own task file when it is built. A problem defined in another crate joins the
/// registry with [`register_problem`].
#[derive(Clone, Copy)]
pub struct ProblemEntry {
    /// Registry id, e.g. `maze2d`.
    pub id: &'static str,
    /// Builds the problem from its embedded assets.
    pub load: fn() -> Result<Box<dyn Problem>, ProblemError>,
}

/// A loaded problem, boxed for the registry.
fn boxed<P: Problem + 'static>(
    p: Result<P, ProblemError>,
) -> Result<Box<dyn Problem>, ProblemError> {
    Ok(Box::new(p?))
}

/// The problem registry, in the paper's order of presentation.
pub const PROBLEMS: [ProblemEntry; 7] = [
    ProblemEntry {
        id: "cheetah-vel",
        load: || boxed(CheetahVel::load()),
    },
    ProblemEntry {
        id: "ant-dir",
        load: || boxed(AntDir::load()),
    },
    ProblemEntry {
        id: "ml1-reach",
        load: || boxed(Ml1::load(Ml1Kind::Reach)),
    },
    ProblemEntry {
        id: "ml1-push",
        load: || boxed(Ml1::load(Ml1Kind::Push)),
    },
    ProblemEntry {
        id: "ml1-pick-place",
        load: || boxed(Ml1::load(Ml1Kind::PickPlace)),
    },
    ProblemEntry {
        id: "ml10",
        load: || boxed(Ml10::load()),
    },
    ProblemEntry {
        id: "maze2d",
        load: || boxed(Maze2d::load()),
    },
];

impl Entry for ProblemEntry {
    fn id(&self) -> &'static str {
        self.id
    }
}

/// The built-in problems and those registered at run time.
static REGISTRY: Registry<ProblemEntry> = Registry::new(&PROBLEMS);

/// Adds a problem to the registry, so that [`problem`] (and with it data generation, training
/// and evaluation) finds it by id; an id already taken is refused.
pub fn register_problem(entry: ProblemEntry) -> Result<(), ProblemError> {
    REGISTRY.register(entry).map_err(ProblemError::Registry)
}

/// Every registered id: the built-in ones ([`PROBLEM_IDS`]) first.
pub fn problem_ids() -> Vec<&'static str> {
    REGISTRY.ids()
}

/// The built-in problems' ids, in the registry's order.
pub const PROBLEM_IDS: [&str; PROBLEMS.len()] = {
    let mut ids = [""; PROBLEMS.len()];
    let mut i = 0;
    while i < ids.len() {
        ids[i] = PROBLEMS[i].id;
        i += 1;
    }
    ids
};

/// Whether a task is used for training or held out for zero-shot evaluation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum Split {
    /// Seen during training.
    Train,
    /// Unseen: only evaluated (and, for Trajectory-DT, prompted from its prompt set).
    Test,
}

impl fmt::Display for Split {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Split::Train => "train",
            Split::Test => "test",
        })
    }
}

/// One task of a problem.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Task {
    /// Index in the problem's task list (the paper's task index).
    pub index: usize,
    /// The task parameter c (goal velocity, direction, target position, goal cell).
    pub param: Vec<f32>,
    /// Train or test.
    pub split: Split,
    /// Steps before the episode is truncated: the problem's `episode_len` unless the task's
    /// family has a shorter limit (ML10's pick-place, `max_path_length` 100 among 500s).
    pub episode_len: usize,
}

/// The per-step reward shape of a problem.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum RewardVariant {
    /// An indicator of being in the goal region (maze2d-medium-v1).
    Sparse,
    /// A shaped reward (maze2d-medium-dense-v1: exp(−distance)).
    Dense,
    /// The dense reward delayed: zero at every step but the episode's last, which carries the
    /// whole return (the original Decision Transformer paper's sparse variant;
    /// [`crate::delayed_reward`]).
    Delayed,
}

impl RewardVariant {
    /// The per-step variant whose rewards this one moves in time: [`RewardVariant::Dense`]
    /// for [`RewardVariant::Delayed`], the variant itself otherwise. A learner that generates
    /// delayed data learns from these rewards.
    pub fn per_step(self) -> Self {
        match self {
            RewardVariant::Delayed => RewardVariant::Dense,
            other => other,
        }
    }
}

impl fmt::Display for RewardVariant {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            RewardVariant::Sparse => "sparse",
            RewardVariant::Dense => "dense",
            RewardVariant::Delayed => "delayed",
        })
    }
}

/// Static description of a problem.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ProblemSpec {
    /// Registry id, e.g. `maze2d`.
    pub id: String,
    /// Human-readable name, as in the paper's tables.
    pub name: String,
    /// Observation length.
    pub obs_dim: usize,
    /// The box every observation lies in (the source environment's observation space).
    pub obs_bounds: ObsBounds,
    /// Action length.
    pub act_dim: usize,
    /// Task-parameter length dim(c).
    pub task_dim: usize,
    /// The longest episode any task can have (time limit; a task may have a shorter one,
    /// [`Task::episode_len`]). For Meta-World `max_path_length + 1`, the most steps an episode
    /// of the author's copy can take.
    pub episode_len: usize,
    /// The default episode-end rule ([`EpisodeEnd::Success`] needs a success test).
    pub episode_end: EpisodeEnd,
    /// All tasks, train and test, in index order.
    pub tasks: Vec<Task>,
    /// Reward variants the problem offers; the first is the default.
    pub reward_variants: Vec<RewardVariant>,
    /// Returns-to-go are divided by this before they enter the model.
    pub rtg_scale: f32,
    /// Whether the problem defines a success test.
    pub has_success: bool,
    /// The paper's DT settings for this problem and where its data come from (the task
    /// file's `[paper]` table).
    pub paper: PaperDefaults,
    /// What its datasets are simulated with ([`crate::revision`]); manifests record it.
    pub physics_revision: String,
    /// How the rollout recorder films it (the task file's `[[camera]]` tables), at least one.
    pub cameras: Vec<Camera>,
}

impl ProblemSpec {
    /// Tasks of one split.
    pub fn tasks_in(&self, split: Split) -> impl Iterator<Item = &Task> {
        self.tasks.iter().filter(move |t| t.split == split)
    }

    /// The task with this index, or an error naming the problem.
    pub fn task(&self, index: usize) -> Result<&Task, ProblemError> {
        self.tasks
            .get(index)
            .ok_or_else(|| ProblemError::TaskIndex {
                problem: self.id.clone(),
                count: self.tasks.len(),
                index,
            })
    }

    /// The default reward variant.
    pub fn default_reward(&self) -> RewardVariant {
        self.reward_variants[0]
    }

    /// `env`, the environment of task `task`, behind the task's time limit and, for the
    /// delayed variant, the reward delay: the environment `make_env` hands out. Fails if the
    /// problem does not offer the variant.
    pub fn wrap<E: Env + 'static>(
        &self,
        options: EnvOptions,
        task: usize,
        env: E,
    ) -> Result<Box<dyn Env>, ProblemError> {
        let limit = self.task(task)?.episode_len;
        let variant = options.reward.unwrap_or(self.default_reward());
        self.check_reward(variant)?;
        let end = options.episode_end.unwrap_or(self.episode_end);
        self.check_episode_end(end)?;
        let ended: Box<dyn Env> = match end {
            EpisodeEnd::Success => Box::new(EndAtSuccess::new(env)),
            EpisodeEnd::TimeLimit => Box::new(env),
        };
        let limited = TimeLimit::new(ended, limit);
        Ok(match variant {
            RewardVariant::Delayed => Box::new(DelayedReward::new(limited)),
            _ => Box::new(limited),
        })
    }

    /// Checks that the problem can end its episodes by `end`: at success only if it has a
    /// success test.
    pub fn check_episode_end(&self, end: EpisodeEnd) -> Result<(), ProblemError> {
        if end == EpisodeEnd::Success && !self.has_success {
            return Err(ProblemError::EpisodeEnd {
                problem: self.id.clone(),
                end: end.to_string(),
            });
        }
        Ok(())
    }

    /// Checks that the problem offers `variant`.
    pub fn check_reward(&self, variant: RewardVariant) -> Result<(), ProblemError> {
        if self.reward_variants.contains(&variant) {
            return Ok(());
        }
        Err(ProblemError::RewardVariant {
            problem: self.id.clone(),
            variant: variant.to_string(),
            available: self
                .reward_variants
                .iter()
                .map(ToString::to_string)
                .collect::<Vec<_>>()
                .join(", "),
        })
    }
}

/// Options fixed when an environment is built.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct EnvOptions {
    /// Reward variant; `None` takes the problem's default.
    pub reward: Option<RewardVariant>,
    /// Episode-end rule; `None` takes the problem's default.
    pub episode_end: Option<EpisodeEnd>,
}

impl EnvOptions {
    /// Selects a reward variant.
    #[must_use]
    pub fn reward(mut self, variant: RewardVariant) -> Self {
        self.reward = Some(variant);
        self
    }

    /// Selects an episode-end rule.
    #[must_use]
    pub fn episode_end(mut self, end: EpisodeEnd) -> Self {
        self.episode_end = Some(end);
        self
    }
}

/// A benchmark: its spec and a factory of environments for its tasks.
pub trait Problem: Send + Sync {
    /// Dimensions, tasks and defaults.
    fn spec(&self) -> &ProblemSpec;
    /// Builds the (time-limited) environment of task `task`.
    fn make_env(&self, task: usize, options: EnvOptions) -> Result<Box<dyn Env>, ProblemError>;
}

/// Looks a problem up by id in the registry and builds it.
///
/// ```
/// use physics_envs::{EnvOptions, Split, problem};
/// let maze = problem("maze2d")?;
/// let spec = maze.spec();
/// let unseen: Vec<usize> = spec.tasks_in(Split::Test).map(|t| t.index).collect();
/// let mut env = maze.make_env(unseen[0], EnvOptions::default())?;
/// let obs = env.reset(7);
/// let step = env.step(&vec![0.0; spec.act_dim])?;
/// assert_eq!((obs.len(), step.obs.len()), (spec.obs_dim, spec.obs_dim));
/// assert!(!step.truncated && step.fault.is_none());
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn problem(id: &str) -> Result<Box<dyn Problem>, ProblemError> {
    let entry = REGISTRY.find(id).ok_or_else(|| ProblemError::Unknown {
        id: id.to_string(),
        known: problem_ids().join(", "),
    })?;
    let loaded = (entry.load)()?;
    if loaded.spec().id != id {
        return Err(ProblemError::Registry(format!(
            "'{id}' builds a problem whose spec says id '{}'",
            loaded.spec().id
        )));
    }
    Ok(loaded)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn registry_builds_every_id_and_names_the_known_ones() {
        for id in PROBLEM_IDS {
            let p = problem(id).unwrap();
            assert_eq!(p.spec().id, id);
            assert!(
                p.spec()
                    .tasks
                    .iter()
                    .all(|t| (1..=p.spec().episode_len).contains(&t.episode_len)),
                "{id}: a task limit above the problem's"
            );
        }
        let err = problem("hopper").err().unwrap();
        assert!(!problem_ids().contains(&"hopper"));
        assert!(
            err.to_string().contains("unknown problem 'hopper'")
                && err.to_string().contains("ml10"),
            "{err}"
        );
    }

    /// maze2d under another id: what a crate outside the workspace registers.
    struct Renamed(Maze2d, ProblemSpec);

    impl Problem for Renamed {
        fn spec(&self) -> &ProblemSpec {
            &self.1
        }

        fn make_env(&self, task: usize, options: EnvOptions) -> Result<Box<dyn Env>, ProblemError> {
            self.0.make_env(task, options)
        }
    }

    fn renamed() -> Result<Box<dyn Problem>, ProblemError> {
        let maze = Maze2d::load()?;
        let mut spec = maze.spec().clone();
        spec.id = "maze2d-registered".into();
        Ok(Box::new(Renamed(maze, spec)))
    }

    #[test]
    fn a_problem_registered_at_run_time_is_found_by_id() {
        let entry = ProblemEntry {
            id: "maze2d-registered",
            load: renamed,
        };
        register_problem(entry).unwrap();
        assert_eq!(problem_ids().last(), Some(&"maze2d-registered"));
        let p = problem("maze2d-registered").unwrap();
        assert_eq!(p.spec().tasks.len(), 26);
        assert!(p.make_env(0, EnvOptions::default()).is_ok());
        let again = register_problem(entry).unwrap_err().to_string();
        assert!(
            again.contains("'maze2d-registered' is already registered"),
            "{again}"
        );
        let liar = ProblemEntry {
            id: "maze2d-liar",
            load: || boxed(Maze2d::load()),
        };
        register_problem(liar).unwrap();
        let err = problem("maze2d-liar").err().unwrap().to_string();
        assert!(err.contains("spec says id 'maze2d'"), "{err}");
    }
}

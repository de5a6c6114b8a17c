//! The batched evaluation engine: every episode of every task runs in lock-step, one policy call
//! per environment step for all live episodes, then all environments step in parallel.
//!
//! Protocol (kzl `evaluate_episode_rtg`, the paper author's evaluation in mengsong16/prompt_dt): RTG at
//! t = 0 is the task's target return, after each step `rtg_next = rtg − reward` (raw; the policy
//! scales), timesteps count from 0; an episode ends when the environment terminates, truncates
//! (time limit) or faults. The paper runs 20 episodes per task. Episode `e` of task `i` is reset
//! with `derive_seed(seed, [i, e])`, and the policy sees the episodes in a fixed order, so
//! results do not depend on the number of threads.

use physics_envs::seeding::derive_seed;
use physics_envs::{Env, EnvOptions, Fault, Problem, Split, Step, VecEnv};
use serde::{Deserialize, Serialize};

use crate::{BatchPolicy, EpisodeContext, EvalError, EvalTask};

/// Episodes per task in the paper author's evaluation (mengsong16/prompt_dt) and the paper.
pub const DEFAULT_EPISODES_PER_TASK: usize = 20;

/// How to run an evaluation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[must_use = "Builder functions return the updated builder"]
pub struct RolloutConfig {
    /// Episodes per task. Default [`DEFAULT_EPISODES_PER_TASK`].
    pub episodes_per_task: usize,
    /// The evaluation seed (separate from the training seed, CORL `eval_seed`). Default 0.
    pub seed: u64,
    /// Options the environments are built with (reward variant). Default: the problem's.
    pub env_options: EnvOptions,
}

impl Default for RolloutConfig {
    fn default() -> Self {
        Self {
            episodes_per_task: DEFAULT_EPISODES_PER_TASK,
            seed: 0,
            env_options: EnvOptions::default(),
        }
    }
}

impl RolloutConfig {
    /// The default configuration with evaluation seed `seed`.
    pub fn new(seed: u64) -> Self {
        Self {
            seed,
            ..Self::default()
        }
    }

    /// Sets the number of episodes per task.
    pub fn episodes_per_task(mut self, episodes: usize) -> Self {
        self.episodes_per_task = episodes;
        self
    }

    /// Sets the environment options.
    pub fn env_options(mut self, options: EnvOptions) -> Self {
        self.env_options = options;
        self
    }
}

/// How one episode went.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EpisodeOutcome {
    /// Undiscounted return (summed in f64).
    pub ret: f32,
    /// Environment steps taken.
    pub length: usize,
    /// The task's success test held at some step.
    pub success: bool,
    /// Set when the simulator broke down; such an episode's data must not be used
    /// (physics_envs `Step::fault`), so the scores leave it out and count it.
    pub fault: Option<Fault>,
}

/// All episodes of one task.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TaskOutcome {
    /// Task index.
    pub index: usize,
    /// Task parameter c, from the problem spec.
    pub param: Vec<f32>,
    /// The task's split, from the problem spec.
    pub split: Split,
    /// RTG at t = 0.
    pub target_return: f32,
    /// Episodes in episode order.
    pub episodes: Vec<EpisodeOutcome>,
}

/// The result of [`rollout`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RolloutOutput {
    /// One entry per requested task, in request order.
    pub tasks: Vec<TaskOutcome>,
    /// Number of `BatchPolicy::act` calls (= environment steps of the longest episode).
    pub policy_calls: usize,
    /// Environment steps over all episodes.
    pub env_steps: usize,
}

/// Watches chosen episodes of a rollout step by step (the rollout recorder, `crate::record`).
pub trait RolloutObserver {
    /// Whether to watch episode `episode` of task `task`.
    fn watches(&self, task: usize, episode: usize) -> bool;
    /// A watched episode's environment after its reset (`step` is `None`, `t` = 0) and after
    /// its step `t` (1-based) with that step's result.
    fn observe(
        &mut self,
        task: usize,
        episode: usize,
        t: usize,
        env: &dyn Env,
        step: Option<&Step>,
    );
    /// A watched episode is over.
    fn finish(
        &mut self,
        task: usize,
        episode: usize,
        outcome: &EpisodeOutcome,
    ) -> Result<(), EvalError>;
}

/// Watching nothing: a plain evaluation.
impl RolloutObserver for () {
    fn watches(&self, _task: usize, _episode: usize) -> bool {
        false
    }

    fn observe(&mut self, _: usize, _: usize, _: usize, _: &dyn Env, _: Option<&Step>) {}

    fn finish(&mut self, _: usize, _: usize, _: &EpisodeOutcome) -> Result<(), EvalError> {
        Ok(())
    }
}

/// An observer that may be absent: `None` watches nothing.
impl<R: RolloutObserver> RolloutObserver for Option<R> {
    fn watches(&self, task: usize, episode: usize) -> bool {
        self.as_ref().is_some_and(|r| r.watches(task, episode))
    }

    fn observe(
        &mut self,
        task: usize,
        episode: usize,
        t: usize,
        env: &dyn Env,
        step: Option<&Step>,
    ) {
        if let Some(r) = self {
            r.observe(task, episode, t, env, step);
        }
    }

    fn finish(
        &mut self,
        task: usize,
        episode: usize,
        outcome: &EpisodeOutcome,
    ) -> Result<(), EvalError> {
        self.as_mut()
            .map_or(Ok(()), |r| r.finish(task, episode, outcome))
    }
}

/// The engine's record of one episode: its full history and running totals.
struct Episode {
    task: usize,
    episode: usize,
    states: Vec<f32>,
    actions: Vec<f32>,
    rtg: Vec<f32>,
    ret: f64,
    success: bool,
    fault: Option<Fault>,
    live: bool,
    /// A [`RolloutObserver`] watches it.
    watched: bool,
}

impl Episode {
    fn context<'a>(&'a self, timesteps: &'a [u32]) -> EpisodeContext<'a> {
        EpisodeContext {
            task: self.task,
            episode: self.episode,
            states: &self.states,
            actions: &self.actions,
            rtg: &self.rtg,
            timesteps: &timesteps[..self.rtg.len()],
        }
    }

    fn outcome(&self) -> EpisodeOutcome {
        EpisodeOutcome {
            ret: self.ret as f32,
            length: self.rtg.len(),
            success: self.success,
            fault: self.fault,
        }
    }
}

fn check_inputs(
    problem: &dyn Problem,
    tasks: &[EvalTask],
    config: &RolloutConfig,
) -> Result<(), EvalError> {
    if tasks.is_empty() {
        return Err(EvalError::Input("no tasks to evaluate".into()));
    }
    if config.episodes_per_task == 0 {
        return Err(EvalError::Input("episodes_per_task = 0".into()));
    }
    for (k, t) in tasks.iter().enumerate() {
        problem.spec().task(t.index)?;
        if !t.target_return.is_finite() {
            return Err(EvalError::Input(format!(
                "task {}: target_return = {}",
                t.index, t.target_return
            )));
        }
        if tasks[..k].iter().any(|u| u.index == t.index) {
            return Err(EvalError::Input(format!("task {} listed twice", t.index)));
        }
    }
    Ok(())
}

/// Evaluates `policy` on `tasks` of `problem`, `config.episodes_per_task` episodes each, all
/// episodes together. Each loop iteration makes exactly one `policy.act` call holding every live
/// episode (task order, then episode order) and steps those environments in parallel.
pub fn rollout(
    problem: &dyn Problem,
    tasks: &[EvalTask],
    config: &RolloutConfig,
    policy: &mut dyn BatchPolicy,
) -> Result<RolloutOutput, EvalError> {
    rollout_observed(problem, tasks, config, policy, &mut ())
}

/// [`rollout`], showing the episodes `observer` watches to it as they run: a watched episode
/// is the scored episode itself, not a replay.
pub fn rollout_observed(
    problem: &dyn Problem,
    tasks: &[EvalTask],
    config: &RolloutConfig,
    policy: &mut dyn BatchPolicy,
    observer: &mut dyn RolloutObserver,
) -> Result<RolloutOutput, EvalError> {
    check_inputs(problem, tasks, config)?;
    let spec = problem.spec();
    let (act_dim, limit) = (spec.act_dim, spec.episode_len);
    let n = config.episodes_per_task;

    let mut envs = Vec::with_capacity(tasks.len() * n);
    let mut seeds = Vec::with_capacity(tasks.len() * n);
    let mut episodes = Vec::with_capacity(tasks.len() * n);
    for task in tasks {
        for e in 0..n {
            envs.push(problem.make_env(task.index, config.env_options)?);
            seeds.push(derive_seed(config.seed, &[task.index as u64, e as u64]));
            episodes.push(Episode {
                task: task.index,
                episode: e,
                states: Vec::with_capacity((limit + 1) * spec.obs_dim),
                actions: Vec::with_capacity(limit * act_dim),
                rtg: vec![task.target_return],
                ret: 0.0,
                success: false,
                fault: None,
                live: true,
                watched: observer.watches(task.index, e),
            });
        }
    }
    let mut venv = VecEnv::new(envs);
    for (i, (ep, obs)) in episodes.iter_mut().zip(venv.reset(&seeds)).enumerate() {
        ep.states.extend_from_slice(&obs);
        if ep.watched {
            observer.observe(ep.task, ep.episode, 0, &*venv.envs()[i], None);
        }
    }

    let timesteps: Vec<u32> = (0..limit as u32).collect();
    let mut batch_actions = vec![0.0f32; episodes.len() * act_dim];
    let mut active = vec![false; episodes.len()];
    let (mut policy_calls, mut env_steps) = (0, 0);
    loop {
        let live: Vec<usize> = (0..episodes.len()).filter(|&i| episodes[i].live).collect();
        let Some(&first) = live.first() else { break };
        if policy_calls == limit {
            return Err(EvalError::EpisodeOverrun {
                task: episodes[first].task,
                episode: episodes[first].episode,
                limit,
            });
        }
        let contexts: Vec<EpisodeContext<'_>> = live
            .iter()
            .map(|&i| episodes[i].context(&timesteps))
            .collect();
        let actions = policy.act(&contexts)?;
        policy_calls += 1;
        if actions.len() != live.len() * act_dim {
            return Err(EvalError::PolicyOutput {
                got: actions.len(),
                contexts: live.len(),
                act_dim,
            });
        }
        active.fill(false);
        for (k, &i) in live.iter().enumerate() {
            active[i] = true;
            batch_actions[i * act_dim..(i + 1) * act_dim]
                .copy_from_slice(&actions[k * act_dim..(k + 1) * act_dim]);
        }
        let steps = venv.step(&batch_actions, &active);
        for (i, result) in steps.into_iter().enumerate() {
            let Some(result) = result else { continue };
            let ep = &mut episodes[i];
            let step = result.map_err(|source| EvalError::Env {
                task: ep.task,
                episode: ep.episode,
                step: ep.rtg.len() - 1,
                source,
            })?;
            env_steps += 1;
            ep.actions
                .extend_from_slice(&batch_actions[i * act_dim..(i + 1) * act_dim]);
            ep.ret += f64::from(step.reward);
            ep.success |= step.success;
            if ep.watched {
                let t = ep.rtg.len();
                observer.observe(ep.task, ep.episode, t, &*venv.envs()[i], Some(&step));
            }
            if step.done() {
                ep.live = false;
                ep.fault = step.fault;
                if ep.watched {
                    observer.finish(ep.task, ep.episode, &ep.outcome())?;
                }
            } else {
                let rtg = ep.rtg[ep.rtg.len() - 1] - step.reward;
                ep.rtg.push(rtg);
                ep.states.extend_from_slice(&step.obs);
            }
        }
    }

    let tasks = tasks
        .iter()
        .zip(episodes.chunks(n))
        .map(|(task, eps)| {
            let spec_task = spec.task(task.index)?;
            Ok(TaskOutcome {
                index: task.index,
                param: spec_task.param.clone(),
                split: spec_task.split,
                target_return: task.target_return,
                episodes: eps.iter().map(Episode::outcome).collect(),
            })
        })
        .collect::<Result<_, EvalError>>()?;
    Ok(RolloutOutput {
        tasks,
        policy_calls,
        env_steps,
    })
}

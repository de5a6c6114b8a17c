//! Environment throughput under uniform random actions in [−1, 1]: what `mpdt bench env` prints
//! and `cargo bench -p physics_envs` runs for every implemented problem. Benchmarks, not tests:
//! the env-steps/s figures of docs/performance.md come from here.

use std::time::Instant;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use crate::{EnvError, EnvOptions, Problem, ProblemError, VecEnv};

/// Environments per thread of the VecEnv when the caller names no count.
pub const ENVS_PER_THREAD: usize = 32;

/// One measurement, as the JSON line `mpdt bench env --json` and `cargo bench` print: `steps`
/// environment steps of problem `env` over `envs` environments on `threads` threads.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Throughput {
    /// Problem id.
    pub env: String,
    /// Threads stepping the environments.
    pub threads: usize,
    /// Environments stepped.
    pub envs: usize,
    /// The one task every environment runs, or `None` for a mix spread over all tasks.
    pub task: Option<usize>,
    /// Environment steps timed (all environments together).
    pub steps: usize,
    /// Wall time of the timed loop, s.
    pub seconds: f64,
    /// Environment steps per second, rounded to a whole step.
    pub steps_per_sec: f64,
}

impl Throughput {
    fn new(
        problem: &dyn Problem,
        (threads, envs, task): (usize, usize, Option<usize>),
        steps: usize,
        start: Instant,
    ) -> Self {
        let seconds = start.elapsed().as_secs_f64();
        Self {
            env: problem.spec().id.clone(),
            threads,
            envs,
            task,
            steps,
            seconds,
            steps_per_sec: (steps as f64 / seconds).round(),
        }
    }
}

/// One environment on the calling thread for `threads` = 1 ([`single`]: task `task`, default
/// 0), otherwise a VecEnv of `envs` environments (default [`ENVS_PER_THREAD`] per thread) on a
/// pool ([`vectorized`]: all on `task`, or spread over the tasks).
pub fn run(
    problem: &dyn Problem,
    steps: usize,
    threads: usize,
    envs: Option<usize>,
    task: Option<usize>,
    seed: u64,
) -> Result<Throughput, BenchError> {
    if threads == 1 {
        single(problem, steps, task.unwrap_or(0), seed)
    } else {
        let envs = envs.unwrap_or(ENVS_PER_THREAD * threads);
        vectorized(problem, steps, envs, threads, task, seed)
    }
}

/// Why a measurement could not run.
#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    /// The problem could not build an environment.
    #[error(transparent)]
    Problem(#[from] ProblemError),
    /// A step failed.
    #[error(transparent)]
    Env(#[from] EnvError),
    /// The thread pool could not be built.
    #[error("rayon thread pool: {0}")]
    Pool(#[from] rayon::ThreadPoolBuildError),
}

/// `steps` steps of one environment of task `task` on the calling thread, reset whenever an
/// episode ends; the actions come from a ChaCha8 stream seeded with `seed`.
pub fn single(
    problem: &dyn Problem,
    steps: usize,
    task: usize,
    seed: u64,
) -> Result<Throughput, BenchError> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut env = problem.make_env(task, EnvOptions::default())?;
    let mut action = vec![0.0f32; problem.spec().act_dim];
    env.reset(0);
    let start = Instant::now();
    for i in 0..steps {
        action
            .iter_mut()
            .for_each(|a| *a = rng.random_range(-1.0..1.0));
        if env.step(&action)?.done() {
            env.reset(i as u64);
        }
    }
    Ok(Throughput::new(problem, (1, 1, Some(task)), steps, start))
}

/// At least `steps` steps of a [`VecEnv`] of `envs` environments on a pool of `threads`
/// threads, in whole rounds of one step per environment: all on task `task`, or for `None` on
/// tasks spread evenly over the task list (environment i on task ⌊i·tasks/envs⌋ when there
/// are more tasks than environments, so ML10's mix covers every meta-task; round-robin
/// otherwise).
pub fn vectorized(
    problem: &dyn Problem,
    steps: usize,
    envs: usize,
    threads: usize,
    task: Option<usize>,
    seed: u64,
) -> Result<Throughput, BenchError> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let tasks = problem.spec().tasks.len();
    let task_of = |i: usize| match task {
        Some(t) => t,
        None if tasks > envs => i * tasks / envs,
        None => i % tasks,
    };
    let made = (0..envs)
        .map(|i| problem.make_env(task_of(i), EnvOptions::default()))
        .collect::<Result<Vec<_>, _>>()?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()?;
    let rounds = steps.div_ceil(envs);
    let mut actions = vec![0.0f32; envs * problem.spec().act_dim];
    let active = vec![true; envs];
    pool.install(|| {
        let mut venv = VecEnv::new(made);
        let seeds: Vec<u64> = (0..envs as u64).collect();
        venv.reset(&seeds);
        let start = Instant::now();
        for round in 0..rounds {
            actions
                .iter_mut()
                .for_each(|a| *a = rng.random_range(-1.0..1.0));
            let results = venv.step(&actions, &active);
            for (i, r) in results.into_iter().enumerate() {
                if r.expect("every env is active")?.done() {
                    venv.reset_one(i, (round * envs + i) as u64);
                }
            }
        }
        Ok(Throughput::new(
            problem,
            (threads, envs, task),
            rounds * envs,
            start,
        ))
    })
}

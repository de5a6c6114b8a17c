//! A Gymnasium-style loop over one of mpdt's environments with uniform-random actions:
//!
//! ```text
//! cargo run --release --example random_rollout -- ml1-push 3
//! ```
//!
//! `problem(id)` is `gymnasium.make`, `make_env(task, options)` picks the task (its parameter c
//! is `spec.tasks[task].param`), `reset(seed)` returns the first observation and `step(action)`
//! the next one with the reward and Gymnasium's `terminated` / `truncated` pair, plus the
//! success flag and a `fault` where a physics blow-up would otherwise poison the data.
//! Actions live in [-1, 1]^A on every problem.

use physics_envs::{EnvOptions, problem};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// What one episode did.
#[derive(Debug)]
struct Outcome {
    steps: usize,
    episode_return: f32,
    success: bool,
    terminated: bool,
}

/// One episode of uniform-random actions on task `task` of problem `id`.
fn episode(id: &str, task: usize, seed: u64) -> anyhow::Result<Outcome> {
    let p = problem(id)?;
    let spec = p.spec();
    println!(
        "{} task {task}: c = {:?}, {} observations, {} actions, at most {} steps",
        spec.name, spec.tasks[task].param, spec.obs_dim, spec.act_dim, spec.tasks[task].episode_len
    );
    let mut env = p.make_env(task, EnvOptions::default())?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut obs = env.reset(seed);
    let mut out = Outcome {
        steps: 0,
        episode_return: 0.0,
        success: false,
        terminated: false,
    };
    loop {
        let action: Vec<f32> = (0..spec.act_dim)
            .map(|_| rng.random_range(-1.0..=1.0))
            .collect();
        let step = env.step(&action)?;
        anyhow::ensure!(step.obs.len() == obs.len(), "observation length changed");
        out.steps += 1;
        out.episode_return += step.reward;
        out.success |= step.success;
        if let Some(fault) = step.fault {
            anyhow::bail!("step {}: the simulator faulted: {fault:?}", out.steps);
        }
        if step.terminated || step.truncated {
            out.terminated = step.terminated;
            return Ok(out);
        }
        obs = step.obs;
    }
}

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let id = args.next().unwrap_or_else(|| "maze2d".into());
    let task = args.next().map_or(Ok(0), |s| s.parse())?;
    let out = episode(&id, task, 0)?;
    println!("{out:?}");
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_random_episode_ends_by_its_time_limit_or_termination() {
        for (id, limit) in [("maze2d", 600), ("ml1-push", 501)] {
            let out = episode(id, 3, 0).unwrap();
            assert!(out.terminated || out.steps == limit, "{id}: {out:?}");
            assert!(out.episode_return.is_finite());
        }
    }
}

//! Running one episode of a policy in an environment.

use physics_envs::Env;

use crate::policy::Policy;
use crate::{DataError, Episode};

/// What one episode produced.
#[derive(Debug, Clone, PartialEq)]
pub struct Rollout {
    /// The recorded transitions.
    pub episode: Episode,
    /// The policy reported the task solved at some step (scripted experts).
    pub solved: bool,
    /// The simulator broke down: the episode must not enter a dataset.
    pub faulted: bool,
}

/// Runs one episode from `env.reset(env_seed)` with `policy.reset(policy_seed)`.
pub fn run_episode(
    env: &mut dyn Env,
    policy: &mut dyn Policy,
    env_seed: u64,
    policy_seed: u64,
) -> Result<Rollout, DataError> {
    let mut obs = env.reset(env_seed);
    policy.reset(policy_seed);
    let mut episode = Episode {
        observations: Vec::new(),
        actions: Vec::new(),
        rewards: Vec::new(),
        terminated: false,
        success: false,
    };
    let mut solved = false;
    loop {
        let action = policy.act(&obs, &env.privileged());
        solved |= policy.solved();
        let step = env.step(&action)?;
        episode.observations.extend_from_slice(&obs);
        episode.actions.extend_from_slice(&action);
        episode.rewards.push(step.reward);
        episode.success |= step.success;
        if step.fault.is_some() {
            return Ok(Rollout {
                episode,
                solved,
                faulted: true,
            });
        }
        if step.done() {
            episode.terminated = step.terminated;
            return Ok(Rollout {
                episode,
                solved,
                faulted: false,
            });
        }
        obs = step.obs;
    }
}

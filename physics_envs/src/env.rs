//! The environment interface every robot/task pair implements.

use crate::{EnvError, Scene};

/// Why an episode was ended by the simulator rather than by the task.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize, thiserror::Error,
)]
pub enum Fault {
    /// The physics state became NaN or infinite.
    #[error("the physics state became NaN or infinite")]
    NonFiniteState,
    /// rapier quarantined (silently froze) a body because its state went non-finite.
    #[error("rapier quarantined a body whose state went non-finite")]
    Quarantined,
}

/// The result of one environment step.
#[derive(Debug, Clone, PartialEq)]
pub struct Step {
    /// Observation after the step.
    pub obs: Vec<f32>,
    /// Reward of the transition.
    pub reward: f32,
    /// The task ended the episode (e.g. the ant fell); no bootstrapping past it.
    pub terminated: bool,
    /// The time limit (or a physics fault) ended the episode.
    pub truncated: bool,
    /// The task's success test holds at this step.
    pub success: bool,
    /// Set when the simulator broke down: the episode is over and its data must not be used.
    pub fault: Option<Fault>,
}

impl Step {
    /// The episode is over, for whatever reason.
    pub fn done(&self) -> bool {
        self.terminated || self.truncated || self.fault.is_some()
    }
}

/// What a scripted expert may see that the agent may not: the full simulator state and the goal.
#[derive(Debug, Clone, PartialEq)]
pub struct Privileged {
    /// Generalised positions (MuJoCo `qpos` order).
    pub qpos: Vec<f32>,
    /// Generalised velocities (MuJoCo `qvel` order).
    pub qvel: Vec<f32>,
    /// The hidden task goal (for maze2d the goal cell, in qpos coordinates).
    pub goal: Vec<f32>,
}

/// One episode-based environment for a fixed task.
pub trait Env: Send {
    /// Observation length.
    fn obs_dim(&self) -> usize;
    /// Action length.
    fn act_dim(&self) -> usize;
    /// Starts a new episode; `seed` alone decides its initial state.
    fn reset(&mut self, seed: u64) -> Vec<f32>;
    /// Advances one environment step. Out-of-range actions are clipped as the reference env
    /// does; a wrong length or a non-finite entry is an error and the state is left untouched.
    fn step(&mut self, action: &[f32]) -> Result<Step, EnvError>;
    /// The privileged view for scripted experts.
    fn privileged(&self) -> Privileged;
    /// What the environment looks like now, for the rollout recorder (empty before the first
    /// reset of an environment that builds its world there).
    fn scene(&self) -> Scene;
}

/// A boxed environment is one, so wrappers stack on what a problem chose at run time.
impl<E: Env + ?Sized> Env for Box<E> {
    fn obs_dim(&self) -> usize {
        (**self).obs_dim()
    }

    fn act_dim(&self) -> usize {
        (**self).act_dim()
    }

    fn reset(&mut self, seed: u64) -> Vec<f32> {
        (**self).reset(seed)
    }

    fn step(&mut self, action: &[f32]) -> Result<Step, EnvError> {
        (**self).step(action)
    }

    fn privileged(&self) -> Privileged {
        (**self).privileged()
    }

    fn scene(&self) -> Scene {
        (**self).scene()
    }
}

/// Checks an action's length and finiteness before it reaches the simulator.
pub fn validate_action(action: &[f32], expected: usize) -> Result<(), EnvError> {
    if action.len() != expected {
        return Err(EnvError::ActionDim {
            expected,
            got: action.len(),
        });
    }
    match action.iter().position(|a| !a.is_finite()) {
        Some(index) => Err(EnvError::NonFiniteAction {
            index,
            value: action[index],
        }),
        None => Ok(()),
    }
}

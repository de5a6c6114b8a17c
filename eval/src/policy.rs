//! The interface between the rollout engine and whatever acts: a batched sequence policy.
//!
//! The engine keeps every episode's full history and hands it over unchanged; the policy (the
//! Decision Transformer adapter in the CLI) crops to its context length K, left-pads, scales
//! returns-to-go by `rtg_scale` and normalises states itself, as kzl's `get_action` does
//! (kzl/decision-transformer `decision_transformer.py`). Keeping the raw history here makes the engine model-agnostic: a scripted
//! controller and a DT implement the same trait.

use crate::EvalError;

/// One live episode as the policy sees it just before choosing the action at step `t − 1`,
/// where `t = self.len()` ≥ 1. All arrays are row-major, oldest row first, un-normalised.
#[derive(Debug, Clone, Copy)]
pub struct EpisodeContext<'a> {
    /// Task index in the problem (selects the task prompt / learned prompt row).
    pub task: usize,
    /// Episode number within the task, `0..episodes_per_task` (e.g. to pick a trajectory prompt).
    pub episode: usize,
    /// `t × S` raw observations; the last row is the current state.
    pub states: &'a [f32],
    /// `(t − 1) × A` actions already taken, one per earlier state (no placeholder for the
    /// current one: the policy is choosing it).
    pub actions: &'a [f32],
    /// `t` raw (unscaled) returns-to-go: `rtg[0]` is the target return, `rtg[i+1] = rtg[i] −
    /// reward[i]` (kzl `evaluate_episode_rtg`).
    pub rtg: &'a [f32],
    /// `t` environment timesteps `0, 1, …, t − 1`.
    pub timesteps: &'a [u32],
}

impl EpisodeContext<'_> {
    /// Number of states seen so far, t.
    pub fn len(&self) -> usize {
        self.rtg.len()
    }

    /// Always false: a context holds at least the initial state.
    pub fn is_empty(&self) -> bool {
        self.rtg.is_empty()
    }

    /// The current (last) observation.
    pub fn current_state(&self) -> &[f32] {
        let s = self.states.len() / self.len();
        &self.states[self.states.len() - s..]
    }
}

/// A policy acting on a batch of episodes at once (one batched forward per environment step).
pub trait BatchPolicy {
    /// Returns `contexts.len() × A` actions, row i for `contexts[i]`, in the problem's raw action
    /// space (the environment clips out-of-range entries; non-finite entries are an error).
    fn act(&mut self, contexts: &[EpisodeContext<'_>]) -> Result<Vec<f32>, EvalError>;
}

//! The episode time limit as a wrapper, so robots and tasks never count steps themselves
//! (Brax `EpisodeWrapper`, Gym `TimeLimit`).

use crate::{Env, EnvError, Privileged, Scene, Step};

/// Ends every episode after `limit` steps with `truncated = true`, and refuses to step an
/// episode that is over.
pub struct TimeLimit<E> {
    inner: E,
    limit: usize,
    elapsed: usize,
    running: bool,
}

impl<E: Env> TimeLimit<E> {
    /// Wraps `inner` with an episode length of `limit` steps.
    pub fn new(inner: E, limit: usize) -> Self {
        Self {
            inner,
            limit,
            elapsed: 0,
            running: false,
        }
    }

    /// Steps taken in the current episode.
    pub fn elapsed(&self) -> usize {
        self.elapsed
    }
}

impl<E: Env> Env for TimeLimit<E> {
    fn obs_dim(&self) -> usize {
        self.inner.obs_dim()
    }

    fn act_dim(&self) -> usize {
        self.inner.act_dim()
    }

    fn reset(&mut self, seed: u64) -> Vec<f32> {
        self.elapsed = 0;
        self.running = true;
        self.inner.reset(seed)
    }

    fn step(&mut self, action: &[f32]) -> Result<Step, EnvError> {
        if !self.running {
            return Err(EnvError::NotRunning);
        }
        let mut step = self.inner.step(action)?;
        self.elapsed += 1;
        if self.elapsed >= self.limit {
            step.truncated = true;
        }
        if step.fault.is_some() {
            step.truncated = true;
        }
        self.running = !step.done();
        Ok(step)
    }

    fn privileged(&self) -> Privileged {
        self.inner.privileged()
    }

    fn scene(&self) -> Scene {
        self.inner.scene()
    }
}

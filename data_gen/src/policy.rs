//! Policies that drive data collection.

use physics_envs::Privileged;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::DataError;

/// Builds a fresh policy for one episode of the task with this index (ML10's expert depends
/// on the task's meta-task, a SAC rollout's snapshot on the task's learner).
pub type PolicyFactory = Box<dyn Fn(usize) -> Result<Box<dyn Policy>, DataError> + Sync>;

/// Something that acts in an environment, given the observation and the privileged state
/// (only experts read the latter).
pub trait Policy: Send {
    /// Starts an episode; `seed` fixes the policy's own randomness.
    fn reset(&mut self, seed: u64);
    /// The action for this step.
    fn act(&mut self, obs: &[f32], state: &Privileged) -> Vec<f32>;
    /// Whether the policy considers the task solved (scripted experts), false otherwise.
    fn solved(&self) -> bool {
        false
    }
}

/// Uniform random actions in `[lo, hi]` per dimension: the reference's "random" policy for
/// the normalisation's R_random.
pub struct UniformRandom {
    act_dim: usize,
    low: f32,
    high: f32,
    rng: ChaCha8Rng,
}

impl UniformRandom {
    /// Uniform in `[low, high]^act_dim`.
    pub fn new(act_dim: usize, low: f32, high: f32) -> Self {
        Self {
            act_dim,
            low,
            high,
            rng: ChaCha8Rng::seed_from_u64(0),
        }
    }
}

impl Policy for UniformRandom {
    fn reset(&mut self, seed: u64) {
        self.rng = ChaCha8Rng::seed_from_u64(seed);
    }

    fn act(&mut self, _obs: &[f32], _state: &Privileged) -> Vec<f32> {
        (0..self.act_dim)
            .map(|_| self.rng.random_range(self.low..=self.high))
            .collect()
    }
}

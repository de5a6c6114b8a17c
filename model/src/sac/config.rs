//! SAC hyper-parameters. Defaults are CleanRL `sac_continuous_action.py` (commit 004f8a0), which
//! follow Haarnoja et al. 2018b, "Soft Actor-Critic Algorithms and Applications", table 1.

use serde::{Deserialize, Serialize};

/// Everything that decides a SAC run, with a builder (`SacConfig::default().batch_size(64)`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[must_use = "Builder functions return the updated builder"]
pub struct SacConfig {
    /// Seed of initialisation, exploration noise and replay sampling (1).
    pub seed: u64,
    /// Hidden widths of the actor and of each Q network ([256, 256]).
    pub hidden: Vec<usize>,
    /// Replay capacity in transitions (1 000 000).
    pub buffer_size: usize,
    /// Discount γ (0.99).
    pub gamma: f64,
    /// Polyak coefficient τ of the target critics (0.005).
    pub tau: f64,
    /// Minibatch size (256).
    pub batch_size: usize,
    /// Uniform-random actions for the first this many steps; updates start after it (5000).
    pub learning_starts: u64,
    /// Actor learning rate (3e-4).
    pub policy_lr: f64,
    /// Critic learning rate (1e-3); CleanRL uses it for the temperature as well.
    pub q_lr: f64,
    /// Actor and temperature updates every this many steps, each time this many of them so the
    /// count matches the critic's (2; TD3-style delay).
    pub policy_frequency: u64,
    /// Polyak update every this many steps (1).
    pub target_network_frequency: u64,
    /// Learn the temperature α towards [`Self::target_entropy`] (true). Autotuned α starts at 1
    /// (log α = 0).
    pub autotune: bool,
    /// Fixed temperature when `autotune` is off (0.2).
    pub alpha: f64,
    /// Target entropy H̄; `None` means −dim(A) (Haarnoja et al. 2018b, §5).
    pub target_entropy: Option<f64>,
}

impl Default for SacConfig {
    fn default() -> Self {
        Self {
            seed: 1,
            hidden: vec![256, 256],
            buffer_size: 1_000_000,
            gamma: 0.99,
            tau: 0.005,
            batch_size: 256,
            learning_starts: 5000,
            policy_lr: 3e-4,
            q_lr: 1e-3,
            policy_frequency: 2,
            target_network_frequency: 1,
            autotune: true,
            alpha: 0.2,
            target_entropy: None,
        }
    }
}

impl SacConfig {
    /// Sets the seed.
    pub fn seed(mut self, v: u64) -> Self {
        self.seed = v;
        self
    }
    /// Sets the hidden widths.
    pub fn hidden(mut self, v: Vec<usize>) -> Self {
        self.hidden = v;
        self
    }
    /// Sets the replay capacity.
    pub fn buffer_size(mut self, v: usize) -> Self {
        self.buffer_size = v;
        self
    }
    /// Sets the discount.
    pub fn gamma(mut self, v: f64) -> Self {
        self.gamma = v;
        self
    }
    /// Sets the Polyak coefficient.
    pub fn tau(mut self, v: f64) -> Self {
        self.tau = v;
        self
    }
    /// Sets the minibatch size.
    pub fn batch_size(mut self, v: usize) -> Self {
        self.batch_size = v;
        self
    }
    /// Sets the random warm-up length.
    pub fn learning_starts(mut self, v: u64) -> Self {
        self.learning_starts = v;
        self
    }
    /// Sets the actor learning rate.
    pub fn policy_lr(mut self, v: f64) -> Self {
        self.policy_lr = v;
        self
    }
    /// Sets the critic (and temperature) learning rate.
    pub fn q_lr(mut self, v: f64) -> Self {
        self.q_lr = v;
        self
    }
    /// Sets the actor update period.
    pub fn policy_frequency(mut self, v: u64) -> Self {
        self.policy_frequency = v;
        self
    }
    /// Sets the target update period.
    pub fn target_network_frequency(mut self, v: u64) -> Self {
        self.target_network_frequency = v;
        self
    }
    /// Turns temperature tuning on or off.
    pub fn autotune(mut self, v: bool) -> Self {
        self.autotune = v;
        self
    }
    /// Sets the fixed temperature (used when `autotune` is off).
    pub fn alpha(mut self, v: f64) -> Self {
        self.alpha = v;
        self
    }
    /// Sets the target entropy.
    pub fn target_entropy(mut self, v: f64) -> Self {
        self.target_entropy = Some(v);
        self
    }
}

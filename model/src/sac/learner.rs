//! The SAC learner: networks, optimisers, replay and the update schedule of CleanRL
//! `sac_continuous_action.py`, driven one environment step at a time by the caller.
//!
//! The learner knows nothing of environments (DESIGN.md: `model` and `physics_envs` are
//! independent); a driver loop looks like
//!
//! ```text
//! let a = sac.act(&obs);                      // uniform during warm-up, then π(·|s)
//! let step = env.step(&a);
//! sac.observe(&obs, &a, step.reward, &step.obs, step.terminated);   // store, then update
//! ```
//!
//! Determinism: one ChaCha8 stream seeded by [`SacConfig::seed`] draws the initial weights, the
//! warm-up actions, all policy noise and every replay index, in program order; the layer kernels
//! split work by shape only, so a seed gives bit-identical weights for any rayon thread count.

use super::actor::{Actor, ActorCache};
use super::config::SacConfig;
use super::critic::TwinCritic;
use super::losses::{LossWorkspace, actor_loss, alpha_loss, critic_loss};
use super::replay::{ReplayBatch, ReplayBuffer};
use crate::adamw::{AdamW, AdamWConfig};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

/// Losses of one update (CleanRL's `losses/*` scalars).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SacMetrics {
    /// `losses/qf1_loss`.
    pub qf1_loss: f64,
    /// `losses/qf2_loss`.
    pub qf2_loss: f64,
    /// `losses/qf1_values`: the mean Q₁(s, a) of the batch.
    pub qf1_values: f64,
    /// `losses/qf2_values`: the mean Q₂(s, a) of the batch.
    pub qf2_values: f64,
    /// `losses/actor_loss` of the last actor update in this step, if the step had one.
    pub actor_loss: Option<f64>,
    /// `losses/alpha_loss`, if the temperature was updated in this step.
    pub alpha_loss: Option<f64>,
    /// `losses/alpha` after the step.
    pub alpha: f64,
}

/// A soft actor-critic agent for `obs_dim` observations and `act_dim` actions in `[−1, 1]`.
#[derive(Clone, Debug)]
pub struct Sac {
    pub(super) cfg: SacConfig,
    pub(super) actor: Actor,
    critic: TwinCritic,
    pub(super) actor_params: Vec<f32>,
    pub(super) critic_params: Vec<f32>,
    pub(super) critic_target: Vec<f32>,
    pub(super) log_alpha: f32,
    target_entropy: f32,
    pub(super) actor_opt: AdamW,
    pub(super) critic_opt: AdamW,
    pub(super) alpha_opt: AdamW,
    actor_grads: Vec<f32>,
    critic_grads: Vec<f32>,
    pub(super) buffer: ReplayBuffer,
    pub(super) rng: ChaCha8Rng,
    /// Transitions observed so far (CleanRL `global_step` of the next one).
    pub(super) step: u64,
    ws: LossWorkspace<f32>,
    act_cache: ActorCache<f32>,
    batch: ReplayBatch,
    eps: Vec<f32>,
}

/// Adam as CleanRL's `optim.Adam` (β 0.9/0.999, ε 1e-8, no weight decay); the learning rate
/// is passed per step.
fn adam() -> AdamWConfig {
    AdamWConfig::default().weight_decay(0.0)
}

impl Sac {
    /// Fresh agent; the critic targets start as copies of the critics.
    pub fn new(cfg: SacConfig, obs_dim: usize, act_dim: usize) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(cfg.seed);
        let actor = Actor::new(obs_dim, &cfg.hidden, act_dim);
        let critic = TwinCritic::new(obs_dim, &cfg.hidden, act_dim);
        let actor_params = actor.net().init(&mut rng);
        let critic_params = critic.init(&mut rng);
        let log_alpha = if cfg.autotune {
            0.0
        } else {
            cfg.alpha.ln() as f32
        };
        Self {
            target_entropy: cfg.target_entropy.unwrap_or(-(act_dim as f64)) as f32,
            buffer: ReplayBuffer::new(obs_dim, act_dim, cfg.buffer_size),
            actor_opt: AdamW::new(actor_params.len()),
            critic_opt: AdamW::new(critic_params.len()),
            alpha_opt: AdamW::new(1),
            actor_grads: vec![0.0; actor_params.len()],
            critic_grads: vec![0.0; critic_params.len()],
            critic_target: critic_params.clone(),
            actor_params,
            critic_params,
            log_alpha,
            actor,
            critic,
            cfg,
            rng,
            step: 0,
            ws: LossWorkspace::default(),
            act_cache: ActorCache::default(),
            batch: ReplayBatch::default(),
            eps: Vec::new(),
        }
    }

    /// The configuration.
    pub fn config(&self) -> &SacConfig {
        &self.cfg
    }

    /// Observation length.
    pub fn obs_dim(&self) -> usize {
        self.actor.net().inp()
    }

    /// Action length.
    pub fn act_dim(&self) -> usize {
        self.actor.act_dim()
    }

    /// Transitions observed so far.
    pub fn steps(&self) -> u64 {
        self.step
    }

    /// Current temperature α.
    pub fn alpha(&self) -> f64 {
        (self.log_alpha as f64).exp()
    }

    /// The exploration action for `obs`: uniform in `[−1, 1]` during the warm-up
    /// (`learning_starts`), a sample of π(·|s) after it.
    pub fn act(&mut self, obs: &[f32]) -> Vec<f32> {
        let a_dim = self.actor.act_dim();
        if self.step < self.cfg.learning_starts {
            return (0..a_dim)
                .map(|_| self.rng.random_range(-1.0..=1.0))
                .collect();
        }
        self.draw_noise(a_dim);
        self.actor
            .sample(&self.actor_params, &mut self.act_cache, obs, &self.eps);
        self.act_cache.action().to_vec()
    }

    /// The deterministic action `tanh(mean)` for `obs [rows × obs_dim]` (evaluation).
    pub fn act_deterministic(&mut self, obs: &[f32]) -> Vec<f32> {
        let rows = obs.len() / self.actor.net().inp();
        let mut out = vec![0.0; rows * self.actor.act_dim()];
        self.actor
            .mean_action(&self.actor_params, &mut self.act_cache, obs, &mut out);
        out
    }

    /// Stores a transition (`terminated` only; a truncated step passes its real next observation
    /// and `false`) and, past the warm-up, runs one update. Returns that update's losses.
    pub fn observe(
        &mut self,
        obs: &[f32],
        action: &[f32],
        reward: f32,
        next_obs: &[f32],
        terminated: bool,
    ) -> Option<SacMetrics> {
        self.buffer.push(obs, action, reward, next_obs, terminated);
        let global_step = self.step;
        self.step += 1;
        (global_step > self.cfg.learning_starts).then(|| self.update(global_step))
    }

    /// `eps ← N(0, 1)^n`.
    fn draw_noise(&mut self, n: usize) {
        self.eps.clear();
        let rng = &mut self.rng;
        self.eps
            .extend((0..n).map(|_| rng.sample::<f32, _>(StandardNormal)));
    }

    /// One CleanRL training step at `global_step`: critic, then (every `policy_frequency`
    /// steps) the actor and temperature, then the Polyak target update.
    fn update(&mut self, global_step: u64) -> SacMetrics {
        let b = self.cfg.batch_size;
        let a_dim = self.actor.act_dim();
        let alpha = self.alpha() as f32;
        let adam = adam();
        self.buffer.sample(&mut self.rng, b, &mut self.batch);

        // target y = r + γ(1 − d)(min Q̄(s', ã') − α log π(ã'|s')), no gradient
        self.draw_noise(b * a_dim);
        let ws = &mut self.ws;
        self.actor.sample(
            &self.actor_params,
            &mut ws.actor,
            &self.batch.next_obs,
            &self.eps,
        );
        self.critic.forward(
            &self.critic_target,
            &mut ws.critic,
            &self.batch.next_obs,
            ws.actor.action(),
        );
        let gamma = self.cfg.gamma as f32;
        let target: Vec<f32> = (0..b)
            .map(|i| {
                let q = ws.critic.q(0)[i].min(ws.critic.q(1)[i]);
                let soft = q - alpha * ws.actor.log_prob()[i];
                self.batch.reward[i] + (1.0 - self.batch.done[i]) * gamma * soft
            })
            .collect();

        self.critic_grads.fill(0.0);
        let (qf1_loss, qf2_loss) = critic_loss(
            &self.critic,
            &self.critic_params,
            &mut self.critic_grads,
            ws,
            &self.batch.obs,
            &self.batch.act,
            &target,
        );
        // the critic's forward on (s, a) is still in the workspace
        let mean = |q: &[f32]| q.iter().map(|&v| f64::from(v)).sum::<f64>() / q.len() as f64;
        let (qf1_values, qf2_values) = (mean(ws.critic.q(0)), mean(ws.critic.q(1)));
        let q_lr = self.cfg.q_lr;
        self.critic_opt
            .step(&adam, &mut self.critic_params, &self.critic_grads, q_lr);

        let mut metrics = SacMetrics {
            qf1_loss: qf1_loss as f64,
            qf2_loss: qf2_loss as f64,
            qf1_values,
            qf2_values,
            actor_loss: None,
            alpha_loss: None,
            alpha: alpha as f64,
        };
        if global_step.is_multiple_of(self.cfg.policy_frequency) {
            for _ in 0..self.cfg.policy_frequency {
                self.update_actor_and_alpha(&mut metrics);
            }
        }
        if global_step.is_multiple_of(self.cfg.target_network_frequency) {
            let tau = self.cfg.tau as f32;
            for (t, &p) in self.critic_target.iter_mut().zip(&self.critic_params) {
                *t = tau * p + (1.0 - tau) * *t;
            }
        }
        metrics.alpha = self.alpha();
        metrics
    }

    /// One actor step and, with `autotune`, one temperature step on a fresh sample.
    fn update_actor_and_alpha(&mut self, metrics: &mut SacMetrics) {
        let n = self.batch.reward.len() * self.actor.act_dim();
        let adam = adam();
        let alpha = self.alpha() as f32;
        self.draw_noise(n);
        self.actor_grads.fill(0.0);
        let loss = actor_loss(
            &self.actor,
            &self.critic,
            &self.actor_params,
            &mut self.actor_grads,
            &self.critic_params,
            &mut self.ws,
            &self.batch.obs,
            &self.eps,
            alpha,
        );
        self.actor_opt.step(
            &adam,
            &mut self.actor_params,
            &self.actor_grads,
            self.cfg.policy_lr,
        );
        metrics.actor_loss = Some(loss as f64);
        if self.cfg.autotune {
            self.draw_noise(n);
            self.actor.sample(
                &self.actor_params,
                &mut self.ws.actor,
                &self.batch.obs,
                &self.eps,
            );
            let (loss, grad) = alpha_loss(
                self.log_alpha,
                self.ws.actor.log_prob(),
                self.target_entropy,
            );
            let mut p = [self.log_alpha];
            self.alpha_opt.step(&adam, &mut p, &[grad], self.cfg.q_lr);
            self.log_alpha = p[0];
            metrics.alpha_loss = Some(loss as f64);
        }
    }
}

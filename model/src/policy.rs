//! Batched inference for evaluation (kzl `get_action`, batched across episodes).

use crate::batch::{Batch, PromptBatch};
use crate::checkpoint::Checkpoint;
use crate::data::StateStats;
use crate::decision_transformer::DecisionTransformer;
use crate::error::{ModelError, Result};
use crate::sampler::concat_prompts;
use crate::trainer::TrainConfig;
use crate::workspace::Workspace;
use std::path::Path;

/// One episode's recent history. Only the last `K` steps are used; the last step's action is a
/// placeholder (kzl appends a zero action before predicting).
#[derive(Clone, Copy, Debug)]
pub struct Context<'a> {
    /// `[n × S]` raw observations (normalised by the policy).
    pub states: &'a [f32],
    /// `[n × A]` actions taken so far plus the placeholder.
    pub actions: &'a [f32],
    /// `[n]` raw (unscaled) returns-to-go; the policy divides by `rtg_scale`.
    pub rtg: &'a [f32],
    /// `[n]` timesteps (clipped to `max_ep_len − 1`).
    pub timesteps: &'a [usize],
    /// Task parameter `c` (task-dt, task-learned-dt; ignored otherwise).
    pub task: &'a [f32],
    /// Trajectory prompt (trajectory-dt), e.g. from [`crate::sample_trajectory_prompt`].
    pub prompt: Option<&'a PromptBatch<f32>>,
}

/// A trained model ready to act: weights, normalisation and the RTG scale.
#[derive(Debug)]
pub struct Policy {
    /// The model.
    pub model: DecisionTransformer<f32>,
    /// Observation statistics from training.
    pub stats: StateStats,
    /// Training configuration (RTG scale, model config).
    pub train_config: TrainConfig,
    ws: Option<Workspace<f32>>,
}

impl Policy {
    /// Loads `checkpoint.safetensors` written by [`crate::train`].
    pub fn load(path: &Path) -> Result<Self> {
        let ck = Checkpoint::load(path)?;
        Ok(Self::new(ck.model, ck.stats, ck.train_config))
    }

    /// Policy from parts.
    pub fn new(
        model: DecisionTransformer<f32>,
        stats: StateStats,
        train_config: TrainConfig,
    ) -> Self {
        Self {
            model,
            stats,
            train_config,
            ws: None,
        }
    }

    /// Left-pads every context to `K` (states and actions 0, RTG 0, timestep 0, mask 0 — kzl
    /// `get_action`), runs one eval-mode forward ([`DecisionTransformer::forward_last`]: only the
    /// last state token is read out) and returns the action there for each context, `[contexts × A]`.
    pub fn act(&mut self, contexts: &[Context<'_>]) -> Result<Vec<f32>> {
        let cfg = &self.model.config;
        let (k, s, a, c) = (cfg.context, cfg.state_dim, cfg.act_dim, cfg.task_dim);
        let rows = contexts.len();
        let use_task = cfg.prompt.uses_task_param();
        let mut b = Batch::zeroed(cfg, rows);
        let mut prompts = Vec::new();
        for (r, ctx) in contexts.iter().enumerate() {
            let n_all = ctx.rtg.len();
            let shape = |what: &str, expected: usize, got: usize| ModelError::Shape {
                what: format!("context {r}: {what}"),
                expected,
                got,
            };
            if ctx.states.len() != n_all * s {
                return Err(shape("states", n_all * s, ctx.states.len()));
            }
            if ctx.actions.len() != n_all * a {
                return Err(shape("actions", n_all * a, ctx.actions.len()));
            }
            if ctx.timesteps.len() != n_all {
                return Err(shape("timesteps", n_all, ctx.timesteps.len()));
            }
            let n = n_all.min(k);
            let (first, pad) = (n_all - n, k - n);
            for i in 0..n {
                let (src, dst) = (first + i, r * k + pad + i);
                self.stats.normalize(
                    &ctx.states[src * s..(src + 1) * s],
                    &mut b.states[dst * s..(dst + 1) * s],
                );
                b.actions[dst * a..(dst + 1) * a]
                    .copy_from_slice(&ctx.actions[src * a..(src + 1) * a]);
                b.rtg[dst] = ctx.rtg[src] / self.train_config.rtg_scale;
                b.timesteps[dst] = ctx.timesteps[src].min(cfg.max_ep_len - 1);
                b.mask[dst] = 1.0;
            }
            if use_task {
                if ctx.task.len() != c {
                    return Err(shape("task", c, ctx.task.len()));
                }
                b.task[r * c..(r + 1) * c].copy_from_slice(ctx.task);
            }
            if cfg.prompt.prompt_steps() > 0 {
                let p = ctx.prompt.ok_or_else(|| {
                    shape("trajectory prompt steps", cfg.prompt.prompt_steps(), 0)
                })?;
                prompts.push(p.clone());
            }
        }
        if !prompts.is_empty() {
            b.prompt = Some(concat_prompts(prompts));
        }
        let ws = match self.ws.take() {
            Some(ws) if ws.rows == rows => ws,
            _ => Workspace::new(cfg, rows),
        };
        let ws = self.ws.insert(ws);
        self.model.forward_last(ws, &b)?;
        let out = ws.last_preds.clone();
        Ok(out)
    }
}

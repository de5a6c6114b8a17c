//! Model configuration and the prompt variants.

use crate::Method;
use crate::error::{ModelError, Result};
use crate::prompt_layout::LayoutId;
use serde::{Deserialize, Serialize};

/// Which prompt is prepended to the trajectory tokens; all variants share the same trunk.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "method", rename_all = "kebab-case")]
pub enum PromptKind {
    /// Plain Decision Transformer, no prompt (kzl DT; author's `no_prompt`).
    Dt,
    /// Task parameter `c` embedded by `Linear(dim c → H)` as 3 tokens `[c, c, c]` (`goal_prompt`).
    TaskDt,
    /// The paper's method: `[c, z_R1..n, c, z_s1..n, c, z_a1..n]` (`goal_learned_prompt`).
    TaskLearnedDt {
        /// Learned tokens per type `n` (paper default 5).
        tokens: usize,
    },
    /// Learned tokens only: `[z_R1..n, z_s1..n, z_a1..n]` (`pure_learned_prompt`).
    PureLearnedDt {
        /// Learned tokens per type `n`.
        tokens: usize,
    },
    /// Prompt-DT (Xu et al. 2022): a demonstration segment of `episodes × steps` steps of the
    /// same task, embedded by its own embeddings (`traj_prompt`; defaults 1 × 5).
    TrajectoryDt {
        /// Prompt episodes `J` (prompt-dt `prompt_episode`, 1).
        episodes: usize,
        /// Steps per prompt episode (prompt-dt `prompt_length`, 5).
        steps: usize,
    },
    /// A registered [`crate::PromptLayout`]: its token list of c and learned tokens.
    Layout {
        /// The layout.
        layout: LayoutId,
        /// Learned tokens per type `n`.
        tokens: usize,
    },
}

/// Learned tokens per type n of a learned prompt of length `len` = 3n.
fn tokens_per_type(len: usize) -> Result<usize> {
    if !len.is_multiple_of(3) {
        return Err(ModelError::InvalidConfig {
            field: "prompt_len",
            value: len.to_string(),
            reason: "must be a multiple of 3 (n tokens per R/s/a type)",
        });
    }
    Ok(len / 3)
}

impl PromptKind {
    /// `task-learned-dt` from the CLI's `--prompt-len L = 3n` (15 → n = 5); `L = 0` is `task-dt`.
    pub fn task_learned_from_len(len: usize) -> Result<Self> {
        match len {
            0 => Ok(Self::TaskDt),
            l => Ok(Self::TaskLearnedDt {
                tokens: tokens_per_type(l)?,
            }),
        }
    }

    /// `pure-learned-dt` from `--prompt-len L = 3n`; `L` must be a positive multiple of 3.
    pub fn pure_learned_from_len(len: usize) -> Result<Self> {
        if len == 0 || !len.is_multiple_of(3) {
            return Err(ModelError::InvalidConfig {
                field: "prompt_len",
                value: len.to_string(),
                reason: "must be a positive multiple of 3",
            });
        }
        Ok(Self::PureLearnedDt { tokens: len / 3 })
    }

    /// A registered layout from `--prompt-len L = 3n`; `L` must be a multiple of 3.
    pub fn layout_from_len(layout: LayoutId, len: usize) -> Result<Self> {
        Ok(Self::Layout {
            layout,
            tokens: tokens_per_type(len)?,
        })
    }

    /// The method this prompt kind is (a learned prompt of length 0 is Task-DT).
    pub fn method(&self) -> Method {
        match self {
            Self::Dt => Method::Dt,
            Self::TaskDt => Method::TaskDt,
            Self::TaskLearnedDt { .. } => Method::TaskLearnedDt,
            Self::PureLearnedDt { .. } => Method::PureLearnedDt,
            Self::TrajectoryDt { .. } => Method::TrajectoryDt,
            Self::Layout { layout, .. } => Method::Layout(*layout),
        }
    }

    /// The CLI's `--prompt-len`: number of learned z tokens (3n), or trajectory tokens.
    pub fn prompt_len(&self) -> usize {
        match *self {
            Self::Dt | Self::TaskDt => 0,
            Self::TaskLearnedDt { tokens }
            | Self::PureLearnedDt { tokens }
            | Self::Layout { tokens, .. } => 3 * tokens,
            Self::TrajectoryDt { episodes, steps } => 3 * episodes * steps,
        }
    }

    /// Number of prompt tokens `P` placed in front of the `3K` trajectory tokens.
    pub fn prompt_tokens(&self) -> usize {
        match *self {
            Self::Dt => 0,
            Self::TaskDt => 3,
            Self::TaskLearnedDt { tokens } => 3 * (1 + tokens),
            Self::PureLearnedDt { tokens } => 3 * tokens,
            Self::TrajectoryDt { episodes, steps } => 3 * episodes * steps,
            Self::Layout { .. } => crate::prompt_tokens(self).len(),
        }
    }

    /// Steps in a trajectory prompt (0 for the other kinds).
    pub fn prompt_steps(&self) -> usize {
        match *self {
            Self::TrajectoryDt { episodes, steps } => episodes * steps,
            _ => 0,
        }
    }

    /// Whether the task parameter `c` is an input.
    pub fn uses_task_param(&self) -> bool {
        match self {
            Self::TaskDt | Self::TaskLearnedDt { .. } => true,
            Self::Layout { .. } => crate::prompt_tokens(self).contains(&crate::PromptToken::Task),
            _ => false,
        }
    }

    /// Learned z tokens per type (0 when there are none).
    pub fn learned_tokens(&self) -> usize {
        match *self {
            Self::TaskLearnedDt { tokens }
            | Self::PureLearnedDt { tokens }
            | Self::Layout { tokens, .. } => tokens,
            _ => 0,
        }
    }
}

/// Architecture of the Decision Transformer. Defaults are the paper's sizes (kzl / prompt-dt).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[must_use = "Builder functions return the updated builder"]
pub struct ModelConfig {
    /// Observation dimension `S` (Cheetah-Velocity: 20).
    pub state_dim: usize,
    /// Action dimension `A` (Cheetah: 6).
    pub act_dim: usize,
    /// Task parameter dimension `dim(c)` (Cheetah-Velocity: 1).
    pub task_dim: usize,
    /// Width `H` (default 128).
    pub hidden: usize,
    /// Transformer blocks (default 3).
    pub layers: usize,
    /// Attention heads (default 1).
    pub heads: usize,
    /// Context length `K` in steps (default 20).
    pub context: usize,
    /// Rows of the timestep table (default 1000, kzl MuJoCo).
    pub max_ep_len: usize,
    /// Dropout probability at the four GPT-2 places (default 0.1).
    pub dropout: f64,
    /// Prompt variant (default `dt`).
    pub prompt: PromptKind,
}

impl ModelConfig {
    /// Paper-size model for the given data dimensions.
    pub fn new(state_dim: usize, act_dim: usize, task_dim: usize) -> Self {
        Self {
            state_dim,
            act_dim,
            task_dim,
            hidden: 128,
            layers: 3,
            heads: 1,
            context: 20,
            max_ep_len: 1000,
            dropout: 0.1,
            prompt: PromptKind::Dt,
        }
    }
    /// Sets the width `H`.
    pub fn hidden(mut self, v: usize) -> Self {
        self.hidden = v;
        self
    }
    /// Sets the number of blocks.
    pub fn layers(mut self, v: usize) -> Self {
        self.layers = v;
        self
    }
    /// Sets the number of attention heads.
    pub fn heads(mut self, v: usize) -> Self {
        self.heads = v;
        self
    }
    /// Sets the context length `K`.
    pub fn context(mut self, v: usize) -> Self {
        self.context = v;
        self
    }
    /// Sets the timestep table size.
    pub fn max_ep_len(mut self, v: usize) -> Self {
        self.max_ep_len = v;
        self
    }
    /// Sets the dropout probability.
    pub fn dropout(mut self, v: f64) -> Self {
        self.dropout = v;
        self
    }
    /// Sets the prompt variant.
    pub fn prompt(mut self, v: PromptKind) -> Self {
        self.prompt = v;
        self
    }

    /// Tokens per sequence `T = P + 3K`.
    pub fn seq_len(&self) -> usize {
        self.prompt.prompt_tokens() + 3 * self.context
    }

    /// Checks every field; the error names the first bad one.
    pub fn validate(&self) -> Result<()> {
        let bad = |field, value: usize, reason| {
            Err(ModelError::InvalidConfig {
                field,
                value: value.to_string(),
                reason,
            })
        };
        if self.state_dim == 0 {
            return bad("state_dim", 0, "must be positive");
        }
        if self.act_dim == 0 {
            return bad("act_dim", 0, "must be positive");
        }
        if self.prompt.uses_task_param() && self.task_dim == 0 {
            return bad("task_dim", 0, "prompts with the task parameter c need one");
        }
        if self.hidden == 0 || self.heads == 0 || !self.hidden.is_multiple_of(self.heads) {
            return bad("heads", self.heads, "must be positive and divide hidden");
        }
        if self.layers == 0 {
            return bad("layers", 0, "must be positive");
        }
        if self.context == 0 {
            return bad("context", 0, "must be positive");
        }
        if self.max_ep_len == 0 {
            return bad("max_ep_len", 0, "must be positive");
        }
        if let PromptKind::TaskLearnedDt { tokens: 0 } | PromptKind::PureLearnedDt { tokens: 0 } =
            self.prompt
        {
            return bad(
                "prompt.tokens",
                0,
                "learned prompts need at least one token per type",
            );
        }
        if let PromptKind::Layout { layout, tokens } = self.prompt {
            layout.tokens(tokens)?;
        }
        if let PromptKind::TrajectoryDt { episodes, steps } = self.prompt
            && episodes * steps == 0
        {
            return bad(
                "prompt.steps",
                episodes * steps,
                "trajectory prompts need episodes × steps > 0",
            );
        }
        if !(0.0..1.0).contains(&self.dropout) {
            return Err(ModelError::InvalidConfig {
                field: "dropout",
                value: self.dropout.to_string(),
                reason: "must be in [0, 1)",
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn prompt_len_maps_to_tokens_and_rejects_non_multiples_of_three() {
        assert_eq!(
            PromptKind::task_learned_from_len(15).unwrap(),
            PromptKind::TaskLearnedDt { tokens: 5 }
        );
        assert_eq!(
            PromptKind::task_learned_from_len(0).unwrap(),
            PromptKind::TaskDt
        );
        assert_eq!(PromptKind::TaskLearnedDt { tokens: 5 }.prompt_tokens(), 18);
        let err = PromptKind::task_learned_from_len(14)
            .unwrap_err()
            .to_string();
        assert!(err.contains("prompt_len = 14"), "{err}");
        assert!(PromptKind::pure_learned_from_len(0).is_err());
    }

    #[test]
    fn prompt_kind_serialises_with_kebab_case_method() {
        let s = serde_json::to_string(&PromptKind::TaskLearnedDt { tokens: 5 }).unwrap();
        assert_eq!(s, r#"{"method":"task-learned-dt","tokens":5}"#);
    }
}

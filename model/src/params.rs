//! Flat parameter buffer layout with named views (llm.c `ParameterTensors`).
//!
//! Every tensor of the model is a range of one flat `Vec<T>`; gradients and the AdamW moments use
//! the same layout, so the optimiser and the gradient norm are flat loops. A weight and its bias
//! are adjacent so both gradients can be borrowed mutably at once.

use crate::config::{ModelConfig, PromptKind};
use crate::layers::{Embedding, LayerNorm, Linear};
use crate::precision::Kernel;
use crate::scalar::Scalar;
use rand::Rng;
use rand_distr::{Distribution, Normal};
use std::ops::Range;

/// How a tensor is initialised (kzl DT: GPT-2 modules N(0, 0.02); DT's own layers PyTorch defaults).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Init {
    /// N(0, 0.02): GPT-2 `_init_weights` for Linear weights inside the transformer.
    Gpt2Normal,
    /// Zeros (GPT-2 biases, LayerNorm bias).
    Zeros,
    /// Ones (LayerNorm gain).
    Ones,
    /// U(±1/√fan_in): PyTorch `nn.Linear` default, weight and bias.
    PytorchLinear {
        /// Input features of the layer.
        fan_in: usize,
    },
    /// N(0, 1): PyTorch `nn.Embedding` default.
    StandardNormal,
    /// U(−0.5, 0.5): the author's learned prompt z.
    UniformHalf,
}

/// One named tensor in the flat buffer.
#[derive(Clone, Debug, PartialEq)]
pub struct TensorSpec {
    /// Dotted name, also the safetensors key (`blocks.0.attn.qkv.weight`).
    pub name: String,
    /// Shape (row-major).
    pub shape: Vec<usize>,
    /// Element range in the flat buffer.
    pub range: Range<usize>,
    /// Initialisation.
    pub init: Init,
}

/// A linear layer's parameter ranges (weight immediately followed by bias).
#[derive(Clone, Debug, PartialEq)]
pub struct LinearParams {
    /// Layer shape.
    pub layer: Linear,
    /// Weight range `[out × in]`.
    pub w: Range<usize>,
    /// Bias range `[out]`.
    pub b: Range<usize>,
}

impl LinearParams {
    /// Forward through the layer using parameters from `params`.
    pub fn forward<T: Scalar>(&self, kernel: Kernel, params: &[T], out: &mut [T], inp: &[T]) {
        self.layer.forward(
            kernel,
            out,
            inp,
            &params[self.w.clone()],
            &params[self.b.clone()],
        );
    }

    /// Backward accumulating the parameter gradients into `grads`; `dinp` is overwritten.
    pub fn backward<T: Scalar>(
        &self,
        kernel: Kernel,
        params: &[T],
        grads: &mut [T],
        dinp: Option<&mut [T]>,
        dout: &[T],
        inp: &[T],
    ) {
        let (dw, db) = grads[self.w.start..self.b.end].split_at_mut(self.w.len());
        self.layer
            .backward(kernel, dinp, dw, db, dout, inp, &params[self.w.clone()]);
    }
}

/// A LayerNorm's parameter ranges (gain then bias).
#[derive(Clone, Debug, PartialEq)]
pub struct LnParams {
    /// Layer shape.
    pub layer: LayerNorm,
    /// Gain range.
    pub w: Range<usize>,
    /// Bias range.
    pub b: Range<usize>,
}

impl LnParams {
    /// Forward using parameters from `params`.
    pub fn forward<T: Scalar>(
        &self,
        params: &[T],
        out: &mut [T],
        mean: &mut [T],
        rstd: &mut [T],
        inp: &[T],
    ) {
        self.layer.forward(
            out,
            mean,
            rstd,
            inp,
            &params[self.w.clone()],
            &params[self.b.clone()],
        );
    }

    /// Backward: `dinp +=`, parameter gradients accumulated into `grads`.
    #[allow(clippy::too_many_arguments)]
    pub fn backward<T: Scalar>(
        &self,
        params: &[T],
        grads: &mut [T],
        dinp: &mut [T],
        dout: &[T],
        inp: &[T],
        mean: &[T],
        rstd: &[T],
    ) {
        let (dw, db) = grads[self.w.start..self.b.end].split_at_mut(self.w.len());
        self.layer
            .backward(dinp, dw, db, dout, inp, &params[self.w.clone()], mean, rstd);
    }
}

/// An embedding table's range.
#[derive(Clone, Debug, PartialEq)]
pub struct EmbeddingParams {
    /// Table shape.
    pub layer: Embedding,
    /// Table range `[n × dim]`.
    pub table: Range<usize>,
}

/// Return/state/action embeddings plus a timestep table: used for trajectory tokens and, as a
/// second separate set, for Prompt-DT's prompt tokens.
#[derive(Clone, Debug, PartialEq)]
pub struct TokenEmbedParams {
    /// Timestep table `Embedding(max_ep_len, H)`.
    pub timestep: EmbeddingParams,
    /// `Linear(1 → H)` for returns-to-go.
    pub ret: LinearParams,
    /// `Linear(S → H)` for states.
    pub state: LinearParams,
    /// `Linear(A → H)` for actions.
    pub action: LinearParams,
}

/// One transformer block's parameters.
#[derive(Clone, Debug, PartialEq)]
pub struct BlockParams {
    /// Pre-attention LayerNorm.
    pub ln_1: LnParams,
    /// Fused `Linear(H → 3H)` producing q, k, v (GPT-2 `c_attn`).
    pub qkv: LinearParams,
    /// Attention output projection (GPT-2 `c_proj`).
    pub proj: LinearParams,
    /// Pre-MLP LayerNorm.
    pub ln_2: LnParams,
    /// `Linear(H → 4H)`.
    pub fc: LinearParams,
    /// `Linear(4H → H)`.
    pub fc_proj: LinearParams,
}

/// Named views into the flat buffer for the whole model.
#[derive(Clone, Debug, PartialEq)]
pub struct ParamIndex {
    /// All tensors in buffer order.
    pub tensors: Vec<TensorSpec>,
    /// Total element count.
    pub len: usize,
    /// Trajectory token embeddings.
    pub embed: TokenEmbedParams,
    /// LayerNorm over the trajectory tokens (`embed_ln`).
    pub embed_ln: LnParams,
    /// `Linear(dim c → H)` for task-dt / task-learned-dt.
    pub embed_task: Option<LinearParams>,
    /// Learned prompt `z_R, z_s, z_a`, each `[n × H]`.
    pub prompt_z: Option<[Range<usize>; 3]>,
    /// Prompt-DT's separate prompt embeddings.
    pub prompt_embed: Option<TokenEmbedParams>,
    /// Transformer blocks.
    pub blocks: Vec<BlockParams>,
    /// Final LayerNorm.
    pub ln_f: LnParams,
    /// Action head `Linear(H → A)` (followed by tanh).
    pub predict_action: LinearParams,
}

struct Builder {
    tensors: Vec<TensorSpec>,
    len: usize,
}

impl Builder {
    fn add(&mut self, name: String, shape: Vec<usize>, init: Init) -> Range<usize> {
        let n: usize = shape.iter().product();
        let range = self.len..self.len + n;
        self.len += n;
        self.tensors.push(TensorSpec {
            name,
            shape,
            range: range.clone(),
            init,
        });
        range
    }

    fn linear(&mut self, name: &str, inp: usize, out: usize, gpt2: bool) -> LinearParams {
        let (wi, bi) = if gpt2 {
            (Init::Gpt2Normal, Init::Zeros)
        } else {
            (
                Init::PytorchLinear { fan_in: inp },
                Init::PytorchLinear { fan_in: inp },
            )
        };
        let w = self.add(format!("{name}.weight"), vec![out, inp], wi);
        let b = self.add(format!("{name}.bias"), vec![out], bi);
        LinearParams {
            layer: Linear::new(inp, out),
            w,
            b,
        }
    }

    fn ln(&mut self, name: &str, dim: usize) -> LnParams {
        let w = self.add(format!("{name}.weight"), vec![dim], Init::Ones);
        let b = self.add(format!("{name}.bias"), vec![dim], Init::Zeros);
        LnParams {
            layer: LayerNorm::new(dim),
            w,
            b,
        }
    }

    fn token_embed(&mut self, prefix: &str, cfg: &ModelConfig) -> TokenEmbedParams {
        let h = cfg.hidden;
        let table = self.add(
            format!("{prefix}embed_timestep.weight"),
            vec![cfg.max_ep_len, h],
            Init::StandardNormal,
        );
        TokenEmbedParams {
            timestep: EmbeddingParams {
                layer: Embedding::new(cfg.max_ep_len, h),
                table,
            },
            ret: self.linear(&format!("{prefix}embed_return"), 1, h, false),
            state: self.linear(&format!("{prefix}embed_state"), cfg.state_dim, h, false),
            action: self.linear(&format!("{prefix}embed_action"), cfg.act_dim, h, false),
        }
    }
}

impl ParamIndex {
    /// Layout for `cfg`; names follow kzl DT / HF GPT-2 (`blocks.{l}.attn.qkv.weight`, …).
    pub fn new(cfg: &ModelConfig) -> Self {
        let h = cfg.hidden;
        let mut b = Builder {
            tensors: Vec::new(),
            len: 0,
        };
        let embed = b.token_embed("", cfg);
        let embed_ln = b.ln("embed_ln", h);
        let embed_task = cfg
            .prompt
            .uses_task_param()
            .then(|| b.linear("embed_task", cfg.task_dim, h, false));
        let n = cfg.prompt.learned_tokens();
        let prompt_z = (n > 0).then(|| {
            ["return", "state", "action"]
                .map(|t| b.add(format!("prompt_z.{t}"), vec![n, h], Init::UniformHalf))
        });
        let prompt_embed = matches!(cfg.prompt, PromptKind::TrajectoryDt { .. })
            .then(|| b.token_embed("prompt_", cfg));
        let blocks = (0..cfg.layers)
            .map(|l| BlockParams {
                ln_1: b.ln(&format!("blocks.{l}.ln_1"), h),
                qkv: b.linear(&format!("blocks.{l}.attn.qkv"), h, 3 * h, true),
                proj: b.linear(&format!("blocks.{l}.attn.proj"), h, h, true),
                ln_2: b.ln(&format!("blocks.{l}.ln_2"), h),
                fc: b.linear(&format!("blocks.{l}.mlp.fc"), h, 4 * h, true),
                fc_proj: b.linear(&format!("blocks.{l}.mlp.proj"), 4 * h, h, true),
            })
            .collect();
        let ln_f = b.ln("ln_f", h);
        let predict_action = b.linear("predict_action", h, cfg.act_dim, false);
        Self {
            tensors: b.tensors,
            len: b.len,
            embed,
            embed_ln,
            embed_task,
            prompt_z,
            prompt_embed,
            blocks,
            ln_f,
            predict_action,
        }
    }

    /// Fresh parameters drawn with each tensor's [`Init`], in buffer order from one RNG.
    pub fn init<T: Scalar>(&self, rng: &mut impl Rng) -> Vec<T> {
        let mut p = vec![T::ZERO; self.len];
        let gpt2 = Normal::new(0.0, 0.02).expect("valid normal");
        let std = Normal::new(0.0, 1.0).expect("valid normal");
        for t in &self.tensors {
            for v in &mut p[t.range.clone()] {
                let x: f64 = match t.init {
                    Init::Gpt2Normal => gpt2.sample(rng),
                    Init::Zeros => 0.0,
                    Init::Ones => 1.0,
                    Init::PytorchLinear { fan_in } => {
                        let bound = 1.0 / (fan_in as f64).sqrt();
                        rng.random_range(-bound..bound)
                    }
                    Init::StandardNormal => std.sample(rng),
                    Init::UniformHalf => rng.random_range(-0.5..0.5),
                };
                *v = T::from_f64(x);
            }
        }
        p
    }

    /// The tensor called `name`, if any.
    pub fn get(&self, name: &str) -> Option<&TensorSpec> {
        self.tensors.iter().find(|t| t.name == name)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parameter_counts_match_the_pytorch_reference() {
        // torch_dt_bench.py: 727 942 parameters (plain), 730 118 (minimalist, n = 5), S = 20, A = 6, c dim 1
        let cfg = ModelConfig::new(20, 6, 1);
        assert_eq!(ParamIndex::new(&cfg).len, 727_942);
        let cfg = cfg.prompt(PromptKind::TaskLearnedDt { tokens: 5 });
        assert_eq!(ParamIndex::new(&cfg).len, 730_118);
    }
}

//! Prompted Decision Transformers on the CPU: faer-backed layers with hand-written backward passes,
//! the five prompt variants of "A Minimalist Prompt for Zero-Shot Policy Learning" (Song et al.),
//! AdamW, a kzl-style batch sampler, resumable training and batched inference.
//!
//! How the pieces fit:
//! - [`layers`](Linear) — one file per layer (`linear`, `layer_norm`, `relu`, `embedding`,
//!   `attention`, `dropout`), forward and backward side by side on row-major `[rows × features]`
//!   slices, generic over [`Scalar`] (`f32` to train, `f64` for the gradient checks). `Linear` and
//!   the ReLU functions are usable standalone (e.g. SAC's MLPs).
//! - [`ParamIndex`] — the flat parameter buffer with dotted names (llm.c `ParameterTensors`);
//!   gradients and AdamW moments share the layout.
//! - [`DecisionTransformer`] — forward/backward over a preallocated [`Workspace`] for a
//!   [`Batch`]; the prompt variant is [`PromptKind`] inside [`ModelConfig`].
//! - Data: [`TaskData`]/[`Trajectory`] in memory, [`StateStats`], [`BatchSampler`].
//! - [`sac`] — Soft Actor-Critic (tanh-Gaussian actor, twin Q critics, replay) built from the
//!   same `Linear` and ReLU kernels; it generates the locomotion datasets.
//! - [`train`] with a [`TrainConfig`] runs in a directory (`config.toml`, `metrics.jsonl`,
//!   `checkpoint.safetensors`) and resumes bit-exactly; [`Policy`] loads a checkpoint and acts on
//!   many [`Context`]s in one forward; [`bench_suite`] reproduces `torch_dt_bench.py`.
//!
//! Determinism: every random draw of step `s` (batch sampling, dropout masks) is a pure function
//! of `(seed, s)`, and every parallel split depends only on shapes, so the weights are
//! bit-identical for any rayon thread count and across stop/resume.
mod adamw;
mod avx512_bf16;
mod batch;
mod bench;
mod checkpoint;
mod config;
mod cpu;
mod data;
mod decision_transformer;
mod error;
mod layers;
mod loss;
mod matmul;
mod method;
#[cfg(test)]
mod model_tests;
mod params;
mod policy;
mod precision;
mod prompt;
mod prompt_layout;
pub mod sac;
mod sampler;
mod scalar;
pub mod sealed;
mod synthetic;
mod tokens;
mod trainer;
mod workspace;

pub use adamw::{AdamW, AdamWConfig, clip_grad_norm};
pub use batch::{Batch, PromptBatch};
pub use bench::{BenchRecord, Timing, bench_infer, bench_suite, bench_train, forward_flops};
pub use checkpoint::Checkpoint;
pub use config::{ModelConfig, PromptKind};
pub use cpu::CpuFeatures;
pub use data::{StateStats, TaskData, Trajectory};
pub use decision_transformer::{DecisionTransformer, Mode};
pub use error::{ModelError, Result};
pub use layers::{
    AttnDropout, CausalSelfAttention, Dropout, DropoutKey, Embedding, LN_EPS, LayerNorm, Linear,
    MASK_VALUE, relu_backward, relu_forward,
};
pub use method::Method;
pub use params::{Init, ParamIndex, TensorSpec};
pub use policy::{Context, Policy};
pub use precision::{Kernel, Precision};
pub use prompt::{PromptToken, prompt_tokens};
pub use prompt_layout::{LayoutId, PromptLayout, register_prompt_layout};
pub use sampler::{BatchSampler, SegmentSpec, TRAIN_PAD_ACTION, sample_trajectory_prompt};
pub use scalar::Scalar;
pub use synthetic::synthetic_batch;
pub use trainer::{EvalFn, EvalHook, IterMetrics, TrainConfig, train, train_with_eval};
pub use workspace::Workspace;

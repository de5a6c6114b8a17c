//! Activation and activation-gradient buffers, preallocated for one batch shape and reused every
//! step (fresh large buffers cost page faults that halved GEMM speed when measured).

use crate::config::ModelConfig;
use crate::decision_transformer::{TAIL_ROWS, tail_width};
use crate::layers::CausalSelfAttention;
use crate::scalar::Scalar;

/// Forward caches of one transformer block (`N = rows·T` tokens).
#[derive(Debug)]
pub struct BlockActs<T> {
    /// `[N × H]` block input (residual stream).
    pub x: Vec<T>,
    /// `[N × H]` LN1 output.
    pub ln_1: Vec<T>,
    /// `[N]` LN1 mean.
    pub ln_1_mean: Vec<T>,
    /// `[N]` LN1 reciprocal std.
    pub ln_1_rstd: Vec<T>,
    /// `[N × 3H]` fused q, k, v.
    pub qkv: Vec<T>,
    /// `[rows × heads·T·T]` attention probabilities.
    pub att: Vec<T>,
    /// Same shape, after attention dropout.
    pub att_drop: Vec<T>,
    /// `[N × H]` attention output before the projection.
    pub atty: Vec<T>,
    /// `[N × H]` residual stream after the attention branch.
    pub x_mid: Vec<T>,
    /// `[N × H]` LN2 output.
    pub ln_2: Vec<T>,
    /// `[N]` LN2 mean.
    pub ln_2_mean: Vec<T>,
    /// `[N]` LN2 reciprocal std.
    pub ln_2_rstd: Vec<T>,
    /// `[N × 4H]` MLP hidden after ReLU.
    pub fc: Vec<T>,
}

/// All buffers for a fixed `(rows, T)`; see `DecisionTransformer::forward` for the data flow.
#[derive(Debug)]
pub struct Workspace<T> {
    /// Segments in the batch.
    pub rows: usize,
    /// Tokens per segment.
    pub seq: usize,
    /// `[rows·T]` key mask (prompt mask then trajectory mask ×3).
    pub key_mask: Vec<T>,
    /// `[rows·K × H]` return / state / action embeddings incl. timestep.
    pub emb: [Vec<T>; 3],
    /// `[rows·3K × H]` interleaved trajectory tokens before `embed_ln`.
    pub tok: Vec<T>,
    /// `[rows·3K × H]` after `embed_ln`.
    pub tok_ln: Vec<T>,
    /// `[rows·3K]` `embed_ln` mean.
    pub tok_mean: Vec<T>,
    /// `[rows·3K]` `embed_ln` reciprocal std.
    pub tok_rstd: Vec<T>,
    /// `[rows × H]` embedded task parameter.
    pub task_emb: Vec<T>,
    /// `[rows·Tp × H]` Prompt-DT return / state / action embeddings.
    pub prompt_emb: [Vec<T>; 3],
    /// Blocks' caches.
    pub blocks: Vec<BlockActs<T>>,
    /// `[N × H]` output of the last block.
    pub x_out: Vec<T>,
    /// `[rows·K × H]` final-block outputs at the trajectory's state tokens.
    pub state_tok: Vec<T>,
    /// `[rows·K × H]` after `ln_f`.
    pub lnf: Vec<T>,
    /// `[rows·K]` `ln_f` mean.
    pub lnf_mean: Vec<T>,
    /// `[rows·K]` `ln_f` reciprocal std.
    pub lnf_rstd: Vec<T>,
    /// `[rows·K × A]` tanh action predictions.
    pub preds: Vec<T>,
    /// Scratch of `DecisionTransformer::forward_last`: `TAIL_ROWS` rows per chunk of contexts.
    pub tail: Vec<T>,
    /// `[rows × A]` actions at each row's last step from `DecisionTransformer::forward_last`.
    pub last_preds: Vec<T>,
    /// `[rows·K × A]` gradient of the loss w.r.t. `preds`, then w.r.t. the head output.
    pub dpreds: Vec<T>,
    /// `[N × H]` gradient of the residual stream.
    pub dres: Vec<T>,
    /// `[N × H]` gradient of a branch (scratch).
    pub dbranch: Vec<T>,
    /// `[N × H]` gradient of the MLP output projection's output (after dropout backward), kept
    /// for its weight gradient.
    pub dmlp: Vec<T>,
    /// `[N × H]` gradient of the attention output projection's output, kept likewise.
    pub dattn: Vec<T>,
    /// `[N × H]` gradient of the attention output (scratch).
    pub datty: Vec<T>,
    /// `[N × 3H]` gradient of q, k, v.
    pub dqkv: Vec<T>,
    /// `[rows × heads·T·T]` attention-score gradient scratch.
    pub datt: Vec<T>,
    /// `[N × 4H]` MLP hidden gradient.
    pub dfc: Vec<T>,
}

impl<T: Scalar> Workspace<T> {
    /// Buffers for `rows` segments of the model described by `cfg`.
    pub fn new(cfg: &ModelConfig, rows: usize) -> Self {
        let (h, k, t) = (cfg.hidden, cfg.context, cfg.seq_len());
        let n = rows * t;
        let tp = cfg.prompt.prompt_steps();
        let att_len = rows * CausalSelfAttention::new(h, cfg.heads, t).att_len();
        let z = |len: usize| vec![T::ZERO; len];
        Self {
            rows,
            seq: t,
            key_mask: z(n),
            emb: [z(rows * k * h), z(rows * k * h), z(rows * k * h)],
            tok: z(rows * 3 * k * h),
            tok_ln: z(rows * 3 * k * h),
            tok_mean: z(rows * 3 * k),
            tok_rstd: z(rows * 3 * k),
            task_emb: z(if cfg.prompt.uses_task_param() {
                rows * h
            } else {
                0
            }),
            prompt_emb: [z(rows * tp * h), z(rows * tp * h), z(rows * tp * h)],
            blocks: (0..cfg.layers)
                .map(|_| BlockActs {
                    x: z(n * h),
                    ln_1: z(n * h),
                    ln_1_mean: z(n),
                    ln_1_rstd: z(n),
                    qkv: z(n * 3 * h),
                    att: z(att_len),
                    att_drop: z(att_len),
                    atty: z(n * h),
                    x_mid: z(n * h),
                    ln_2: z(n * h),
                    ln_2_mean: z(n),
                    ln_2_rstd: z(n),
                    fc: z(n * 4 * h),
                })
                .collect(),
            x_out: z(n * h),
            state_tok: z(rows * k * h),
            lnf: z(rows * k * h),
            lnf_mean: z(rows * k),
            lnf_rstd: z(rows * k),
            preds: z(rows * k * cfg.act_dim),
            tail: z(rows.div_ceil(TAIL_ROWS) * TAIL_ROWS * tail_width(h, cfg.act_dim)),
            last_preds: z(rows * cfg.act_dim),
            dpreds: z(rows * k * cfg.act_dim),
            dres: z(n * h),
            dbranch: z(n * h),
            dmlp: z(n * h),
            dattn: z(n * h),
            datty: z(n * h),
            dqkv: z(n * 3 * h),
            datt: z(att_len),
            dfc: z(n * 4 * h),
        }
    }
}

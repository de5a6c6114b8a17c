//! Prompt tokens placed in front of the trajectory tokens (author's `prompt_decision_transformer.py`).
//!
//! Prompt tokens get no timestep embedding (except Prompt-DT's own table) and no LayerNorm: they are
//! written after `embed_ln`, before the embedding dropout. Learned and task prompts are described
//! by one token list ([`PromptToken`]) used by both the forward copy and the backward scatter.

use crate::batch::Batch;
use crate::config::{ModelConfig, PromptKind};
use crate::params::ParamIndex;
use crate::precision::Kernel;
use crate::scalar::Scalar;
use crate::tokens::{StepInputs, deinterleave, embed_steps, embed_steps_backward, interleave};

/// Source of one prompt token of a task or learned prompt.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PromptToken {
    /// The embedded task parameter `c`.
    Task,
    /// Learned token `i` of type `kind` (0 return, 1 state, 2 action).
    Z {
        /// Token type.
        kind: usize,
        /// Index within the type.
        i: usize,
    },
}

/// Token list of a task/learned prompt: `[c,c,c]`, `[c, z_R.., c, z_s.., c, z_a..]` or
/// `[z_R.., z_s.., z_a..]` (grouped by type, not interleaved — author's code), or a registered
/// layout's list ([`crate::PromptLayout`]). Empty otherwise.
pub fn prompt_tokens(kind: &PromptKind) -> Vec<PromptToken> {
    let group = |with_c: bool, n: usize| {
        (0..3).flat_map(move |kind| {
            with_c
                .then_some(PromptToken::Task)
                .into_iter()
                .chain((0..n).map(move |i| PromptToken::Z { kind, i }))
        })
    };
    match *kind {
        PromptKind::TaskDt => group(true, 0).collect(),
        PromptKind::TaskLearnedDt { tokens } => group(true, tokens).collect(),
        PromptKind::PureLearnedDt { tokens } => group(false, tokens).collect(),
        PromptKind::Layout { layout, tokens } => (layout.layout().tokens)(tokens),
        PromptKind::Dt | PromptKind::TrajectoryDt { .. } => Vec::new(),
    }
}

fn prompt_inputs<T: Scalar>(batch: &Batch<T>) -> Option<StepInputs<'_, T>> {
    batch.prompt.as_ref().map(|p| StepInputs {
        rtg: &p.rtg,
        states: &p.states,
        actions: &p.actions,
        timesteps: &p.timesteps,
    })
}

/// Writes the prompt tokens of every row into the first `P` tokens of `x` (`[rows·T × H]`).
/// `task_emb` (`[rows × H]`) and `prompt_emb` receive intermediate embeddings.
#[allow(clippy::too_many_arguments)]
pub fn prompt_forward<T: Scalar>(
    kernel: Kernel,
    cfg: &ModelConfig,
    idx: &ParamIndex,
    params: &[T],
    task_emb: &mut [T],
    prompt_emb: &mut [Vec<T>; 3],
    x: &mut [T],
    batch: &Batch<T>,
) {
    let (h, t) = (cfg.hidden, cfg.seq_len());
    if let (Some(pe), Some(inp)) = (&idx.prompt_embed, prompt_inputs(batch)) {
        embed_steps(kernel, pe, params, prompt_emb, &inp);
        interleave(x, prompt_emb, cfg.prompt.prompt_steps(), t, h);
        return;
    }
    if let Some(et) = &idx.embed_task {
        et.forward(kernel, params, task_emb, &batch.task);
    }
    let list = prompt_tokens(&cfg.prompt);
    for (r, row) in x.chunks_exact_mut(t * h).enumerate() {
        for (p, tok) in list.iter().enumerate() {
            let src = match *tok {
                PromptToken::Task => &task_emb[r * h..(r + 1) * h],
                PromptToken::Z { kind, i } => {
                    let z = &idx.prompt_z.as_ref().expect("learned prompt has z")[kind];
                    &params[z.start + i * h..z.start + (i + 1) * h]
                }
            };
            row[p * h..(p + 1) * h].copy_from_slice(src);
        }
    }
}

/// Backward of [`prompt_forward`] from `dx` (gradient of the sequence after the prompt was
/// written, before dropout). `task_emb` and `prompt_emb` are reused as gradient scratch.
#[allow(clippy::too_many_arguments)]
pub fn prompt_backward<T: Scalar>(
    kernel: Kernel,
    cfg: &ModelConfig,
    idx: &ParamIndex,
    params: &[T],
    grads: &mut [T],
    task_emb: &mut [T],
    prompt_emb: &mut [Vec<T>; 3],
    dx: &[T],
    batch: &Batch<T>,
) {
    let (h, t) = (cfg.hidden, cfg.seq_len());
    if let (Some(pe), Some(inp)) = (&idx.prompt_embed, prompt_inputs(batch)) {
        deinterleave(prompt_emb, dx, cfg.prompt.prompt_steps(), t, h);
        embed_steps_backward(kernel, pe, params, grads, prompt_emb, &inp);
        return;
    }
    task_emb.fill(T::ZERO);
    let list = prompt_tokens(&cfg.prompt);
    for (r, row) in dx.chunks_exact(t * h).enumerate() {
        for (p, tok) in list.iter().enumerate() {
            let dst = match *tok {
                PromptToken::Task => &mut task_emb[r * h..(r + 1) * h],
                PromptToken::Z { kind, i } => {
                    let z = &idx.prompt_z.as_ref().expect("learned prompt has z")[kind];
                    &mut grads[z.start + i * h..z.start + (i + 1) * h]
                }
            };
            for (d, g) in dst.iter_mut().zip(&row[p * h..(p + 1) * h]) {
                *d += *g;
            }
        }
    }
    if let Some(et) = &idx.embed_task {
        et.backward(kernel, params, grads, None, task_emb, &batch.task);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn minimalist_prompt_is_grouped_by_type() {
        use PromptToken::{Task as C, Z};
        let got = prompt_tokens(&PromptKind::TaskLearnedDt { tokens: 2 });
        let z = |kind, i| Z { kind, i };
        assert_eq!(
            got,
            vec![
                C,
                z(0, 0),
                z(0, 1),
                C,
                z(1, 0),
                z(1, 1),
                C,
                z(2, 0),
                z(2, 1)
            ]
        );
        assert_eq!(prompt_tokens(&PromptKind::TaskDt), vec![C, C, C]);
        assert_eq!(
            prompt_tokens(&PromptKind::PureLearnedDt { tokens: 1 }),
            vec![z(0, 0), z(1, 0), z(2, 0)]
        );
    }
}

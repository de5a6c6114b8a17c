//! Step embeddings `e = Linear_type(x) + timestep[t]` and (R, s, a) interleaving, shared by the
//! trajectory tokens and Prompt-DT's prompt tokens (kzl `decision_transformer.py`: three
//! linears, one timestep table added to all three tokens of a step, `stack(..).reshape(B, 3K, H)`).

use crate::params::TokenEmbedParams;
use crate::precision::Kernel;
use crate::scalar::Scalar;
use rayon::prelude::*;

/// Raw per-step inputs of some segments: `[n]` rtg, `[n × S]` states, `[n × A]` actions, `[n]` timesteps.
pub struct StepInputs<'a, T> {
    /// Scaled returns-to-go.
    pub rtg: &'a [T],
    /// Normalised states.
    pub states: &'a [T],
    /// Actions.
    pub actions: &'a [T],
    /// Timesteps.
    pub timesteps: &'a [usize],
}

/// Forward: `emb[0|1|2] = embed_{return|state|action}(x) + timestep[t]`, each `[n × H]`.
pub fn embed_steps<T: Scalar>(
    kernel: Kernel,
    p: &TokenEmbedParams,
    params: &[T],
    emb: &mut [Vec<T>; 3],
    x: &StepInputs<'_, T>,
) {
    let table = &params[p.timestep.table.clone()];
    let [er, es, ea] = emb;
    p.ret.forward(kernel, params, er, x.rtg);
    p.state.forward(kernel, params, es, x.states);
    p.action.forward(kernel, params, ea, x.actions);
    for e in emb.iter_mut() {
        p.timestep.layer.forward_add(e, x.timesteps, table);
    }
}

/// Backward of [`embed_steps`] given `demb` (the gradients of the three outputs).
pub fn embed_steps_backward<T: Scalar>(
    kernel: Kernel,
    p: &TokenEmbedParams,
    params: &[T],
    grads: &mut [T],
    demb: &[Vec<T>; 3],
    x: &StepInputs<'_, T>,
) {
    for d in demb {
        p.timestep
            .layer
            .backward(&mut grads[p.timestep.table.clone()], d, x.timesteps);
    }
    p.ret.backward(kernel, params, grads, None, &demb[0], x.rtg);
    p.state
        .backward(kernel, params, grads, None, &demb[1], x.states);
    p.action
        .backward(kernel, params, grads, None, &demb[2], x.actions);
}

/// Token index of type `j` (0 R, 1 s, 2 a) of step `s` in row `r`, for rows of `row_tokens`
/// tokens whose first `3·steps` tokens are the interleaved steps.
#[inline]
fn token(r: usize, s: usize, j: usize, steps: usize, row_tokens: usize) -> usize {
    debug_assert!(3 * steps <= row_tokens);
    r * row_tokens + 3 * s + j
}

/// Writes `emb` (`[rows·steps × H]` each) interleaved (R, s, a) into the first `3·steps`
/// tokens of each `row_tokens`-token row of `dst`.
pub fn interleave<T: Scalar>(
    dst: &mut [T],
    emb: &[Vec<T>; 3],
    steps: usize,
    row_tokens: usize,
    h: usize,
) {
    dst.par_chunks_mut(row_tokens * h)
        .enumerate()
        .for_each(|(r, row)| {
            for s in 0..steps {
                for (j, e) in emb.iter().enumerate() {
                    let t = token(0, s, j, steps, row_tokens);
                    let i = r * steps + s;
                    row[t * h..(t + 1) * h].copy_from_slice(&e[i * h..(i + 1) * h]);
                }
            }
        });
}

/// Inverse of [`interleave`]: copies the token gradients back into `emb` (overwritten).
pub fn deinterleave<T: Scalar>(
    emb: &mut [Vec<T>; 3],
    src: &[T],
    steps: usize,
    row_tokens: usize,
    h: usize,
) {
    let rows = if steps == 0 {
        0
    } else {
        emb[0].len() / (steps * h)
    };
    for (j, e) in emb.iter_mut().enumerate() {
        e.par_chunks_mut(steps * h)
            .enumerate()
            .for_each(|(r, out)| {
                for s in 0..steps {
                    let t = token(r, s, j, steps, row_tokens);
                    out[s * h..(s + 1) * h].copy_from_slice(&src[t * h..(t + 1) * h]);
                }
            });
    }
    debug_assert!(rows * row_tokens * h <= src.len());
}

//! Multi-head causal self-attention with a key padding mask (HF GPT-2 `_attn`, kzl DT masks).
//!
//! Input is the fused projection `qkv [B·T × 3C]` (columns `q | k | v`, head `h` at columns
//! `h·d..(h+1)·d` of each part); output `y [B·T × C]`. Scores are `QKᵀ/√d`; positions after the
//! query are *replaced* by −1e4 (`torch.where(causal, w, masked_bias)`), then padded keys get
//! −1e4 *added* (`(1 − mask)·(−10000)`). Those masked weights underflow to exactly 0, so the
//! softmax here only visits the causal triangle and real keys (see `masked_softmax` for the one
//! documented difference, on queries whose whole past is padding). Heads are strided column
//! views, sequences run in parallel with rayon and faer is called with `Par::Seq` inside.

use crate::layers::dropout::{Dropout, DropoutKey};
use crate::matmul::product;
use crate::precision::Kernel;
use crate::scalar::Scalar;
use faer::{Accum, MatMut, MatRef};
use rayon::prelude::*;

/// HF GPT-2 `masked_bias` and kzl's padding offset.
pub const MASK_VALUE: f64 = -1e4;

/// Dropout on the attention probabilities during training; `None` in evaluation.
pub type AttnDropout = Option<(Dropout, DropoutKey)>;

/// Shape of an attention layer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CausalSelfAttention {
    /// Model width `C`.
    pub dim: usize,
    /// Number of heads; `dim` must be divisible by it.
    pub heads: usize,
    /// Tokens per sequence `T`.
    pub seq: usize,
}

fn head_ref<T: Scalar>(s: &[T], rows: usize, cols: usize, stride: usize) -> MatRef<'_, T> {
    MatRef::from_row_major_slice_with_stride(s, rows, cols, stride)
}

/// Mutable strided row-major view. Built as a transposed column-major view because faer 0.24.4's
/// `MatMut::from_row_major_slice_with_stride_mut` swaps the strides (it returns a column-major
/// view and writes out of the intended layout).
fn head_mut<T: Scalar>(s: &mut [T], rows: usize, cols: usize, stride: usize) -> MatMut<'_, T> {
    MatMut::from_column_major_slice_with_stride_mut(s, cols, rows, stride).transpose_mut()
}

impl CausalSelfAttention {
    /// Attention over `seq` tokens of width `dim` split into `heads` heads.
    pub fn new(dim: usize, heads: usize, seq: usize) -> Self {
        assert!(
            heads > 0 && dim.is_multiple_of(heads),
            "width {dim} not divisible by {heads} heads"
        );
        Self { dim, heads, seq }
    }

    /// Length of one sequence's attention-probability block (`heads × T × T`).
    pub fn att_len(&self) -> usize {
        self.heads * self.block()
    }

    /// One head's `T×T` block, rounded up to a multiple of 4 so dropout offsets stay aligned.
    fn block(&self) -> usize {
        (self.seq * self.seq).div_ceil(4) * 4
    }

    /// Forward. `key_mask [B·T]` is 1 for real tokens and 0 for padding; `att [B·att_len]`
    /// receives the softmax probabilities, `att_drop` (same length, training only) the
    /// probabilities after dropout (untouched in evaluation); `y [B·T × C]` is overwritten.
    #[allow(clippy::too_many_arguments)]
    pub fn forward<T: Scalar>(
        &self,
        kernel: Kernel,
        y: &mut [T],
        att: &mut [T],
        att_drop: &mut [T],
        qkv: &[T],
        key_mask: &[T],
        drop: AttnDropout,
    ) {
        let (t, c) = (self.seq, self.dim);
        assert!(
            qkv.len() == y.len() * 3
                && key_mask.len() * c == y.len()
                && att.len() == key_mask.len() / t * self.att_len()
                && att_drop.len() == att.len(),
            "attention shapes"
        );
        y.par_chunks_mut(t * c)
            .zip(att.par_chunks_mut(self.att_len()))
            .zip(att_drop.par_chunks_mut(self.att_len()))
            .zip(qkv.par_chunks(t * 3 * c).zip(key_mask.par_chunks(t)))
            .enumerate()
            .for_each(|(b, (((y, att), att_drop), (qkv, mask)))| {
                self.forward_seq(kernel, y, att, att_drop, qkv, mask, drop, b)
            });
    }

    /// Sequential forward of sequence number `b` (its dropout offsets depend on `b`): `y [T × C]`,
    /// `att`/`att_drop` one `att_len` block, `qkv [T × 3C]`, `mask [T]`.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn forward_seq<T: Scalar>(
        &self,
        kernel: Kernel,
        y: &mut [T],
        att: &mut [T],
        att_drop: &mut [T],
        qkv: &[T],
        mask: &[T],
        drop: AttnDropout,
        b: usize,
    ) {
        let (t, c, nh) = (self.seq, self.dim, self.heads);
        let d = c / nh;
        let blk = self.block();
        let scale = T::from_f64(1.0 / (d as f64).sqrt());
        for h in 0..nh {
            let p = &mut att[h * blk..h * blk + t * t];
            let q = head_ref(&qkv[h * d..], t, d, 3 * c);
            let k = head_ref(&qkv[c + h * d..], t, d, 3 * c);
            let v = head_ref(&qkv[2 * c + h * d..], t, d, 3 * c);
            product(
                kernel,
                head_mut(p, t, t, t),
                Accum::Replace,
                q,
                k.transpose(),
                scale,
            );
            masked_softmax(p, mask, t);
            let probs: &[T] = match drop {
                Some((dropout, key)) => {
                    let pd = &mut att_drop[h * blk..h * blk + t * t];
                    pd.copy_from_slice(p);
                    dropout.apply(pd, key, ((b * nh + h) * blk) as u64);
                    pd
                }
                None => p,
            };
            product(
                kernel,
                head_mut(&mut y[h * d..], t, d, c),
                Accum::Replace,
                head_ref(probs, t, t, t),
                v,
                T::ONE,
            );
        }
    }

    /// Evaluation output `y [C]` of query `i` alone in one sequence (`qkv [T × 3C]`, `mask [T]`),
    /// equal to row `i` of [`Self::forward_seq`] without dropout; `scores` is scratch of at least
    /// `i + 1` entries. Plain loops: one query row is too small for a GEMM call; on a rounding
    /// `kernel` they round the operands as the GEMM would.
    pub(crate) fn forward_query<T: Scalar>(
        &self,
        kernel: Kernel,
        y: &mut [T],
        scores: &mut [T],
        qkv: &[T],
        mask: &[T],
        i: usize,
    ) {
        let (c, nh) = (self.dim, self.heads);
        let d = c / nh;
        let scale = T::from_f64(1.0 / (d as f64).sqrt());
        let rounds = kernel.rounds();
        let r = |v: T| if rounds { v.round_bf16() } else { v };
        let past = &mut scores[..=i];
        for h in 0..nh {
            let q = &qkv[i * 3 * c + h * d..i * 3 * c + (h + 1) * d];
            for (j, s) in past.iter_mut().enumerate() {
                let kj = &qkv[j * 3 * c + c + h * d..j * 3 * c + c + (h + 1) * d];
                *s = scale * q.iter().zip(kj).map(|(&a, &b)| r(a) * r(b)).sum::<T>();
            }
            softmax_past(past, &mask[..=i]);
            let yh = &mut y[h * d..(h + 1) * d];
            yh.fill(T::ZERO);
            for (j, &pj) in past.iter().enumerate() {
                let vj = &qkv[j * 3 * c + 2 * c + h * d..j * 3 * c + 2 * c + (h + 1) * d];
                let pj = r(pj);
                for (o, &v) in yh.iter_mut().zip(vj) {
                    *o += pj * r(v);
                }
            }
        }
    }

    /// Backward; `dqkv [B·T × 3C]` is overwritten, `datt [B·att_len]` is scratch. `drop` must be
    /// the value given to the forward pass.
    #[allow(clippy::too_many_arguments)]
    pub fn backward<T: Scalar>(
        &self,
        kernel: Kernel,
        dqkv: &mut [T],
        datt: &mut [T],
        dy: &[T],
        qkv: &[T],
        att: &[T],
        att_drop: &[T],
        drop: AttnDropout,
    ) {
        let (t, c) = (self.seq, self.dim);
        dqkv.par_chunks_mut(t * 3 * c)
            .zip(datt.par_chunks_mut(self.att_len()))
            .zip(dy.par_chunks(t * c).zip(qkv.par_chunks(t * 3 * c)))
            .zip(
                att.par_chunks(self.att_len())
                    .zip(att_drop.par_chunks(self.att_len())),
            )
            .enumerate()
            .for_each(|(b, (((dqkv, datt), (dy, qkv)), (att, att_drop)))| {
                self.backward_seq(kernel, dqkv, datt, dy, qkv, att, att_drop, drop, b)
            });
    }

    /// Sequential backward of sequence number `b`, the counterpart of [`Self::forward_seq`].
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn backward_seq<T: Scalar>(
        &self,
        kernel: Kernel,
        dqkv: &mut [T],
        datt: &mut [T],
        dy: &[T],
        qkv: &[T],
        att: &[T],
        att_drop: &[T],
        drop: AttnDropout,
        b: usize,
    ) {
        let (t, c, nh) = (self.seq, self.dim, self.heads);
        let d = c / nh;
        let blk = self.block();
        let scale = T::from_f64(1.0 / (d as f64).sqrt());
        for h in 0..nh {
            let p = &att[h * blk..h * blk + t * t];
            let probs = if drop.is_some() {
                &att_drop[h * blk..h * blk + t * t]
            } else {
                p
            };
            let dp = &mut datt[h * blk..h * blk + t * t];
            let q = head_ref(&qkv[h * d..], t, d, 3 * c);
            let k = head_ref(&qkv[c + h * d..], t, d, 3 * c);
            let v = head_ref(&qkv[2 * c + h * d..], t, d, 3 * c);
            let dyh = head_ref(&dy[h * d..], t, d, c);
            // forward: y = probs · v
            product(
                kernel,
                head_mut(dp, t, t, t),
                Accum::Replace,
                dyh,
                v.transpose(),
                T::ONE,
            );
            let pt = head_ref(probs, t, t, t).transpose();
            product(
                kernel,
                head_mut(&mut dqkv[2 * c + h * d..], t, d, 3 * c),
                Accum::Replace,
                pt,
                dyh,
                T::ONE,
            );
            if let Some((dropout, key)) = drop {
                dropout.apply(dp, key, ((b * nh + h) * blk) as u64);
            }
            softmax_backward(dp, p, t, scale);
            // forward: s = scale · q kᵀ (scale already folded into dp)
            let ds = head_ref(&*dp, t, t, t);
            product(
                kernel,
                head_mut(&mut dqkv[h * d..], t, d, 3 * c),
                Accum::Replace,
                ds,
                k,
                T::ONE,
            );
            product(
                kernel,
                head_mut(&mut dqkv[c + h * d..], t, d, 3 * c),
                Accum::Replace,
                ds.transpose(),
                q,
                T::ONE,
            );
        }
    }
}

/// Row-wise masked softmax in place on a `T×T` score block, touching only the causal triangle.
///
/// Query `i` attends to the real keys `j ≤ i` (`mask_j > 0`); every other entry is set to exactly
/// 0. This equals the reference's `softmax(where(j ≤ i, s, −1e4) + (1 − mask_j)·(−1e4))` in f32
/// and f64 whenever the row has a real key, because those masked terms are `exp(≤ −1e4 + O(10))`,
/// which underflows to 0 — so no `exp` is spent on them. A row whose causal past is all padding
/// (a left-padded query) instead gets `softmax(s_j)` over all `j ≤ i`, the reference's weights on
/// the causal part renormalised without its `O(e^{-|s|})` leak onto future keys. Such rows are
/// padded positions: real queries give them zero weight and the loss masks them, so the choice
/// only has to be finite and deterministic.
fn masked_softmax<T: Scalar>(p: &mut [T], mask: &[T], t: usize) {
    for (i, row) in p.chunks_exact_mut(t).enumerate() {
        let (past, future) = row.split_at_mut(i + 1);
        future.fill(T::ZERO);
        softmax_past(past, &mask[..=i]);
    }
}

/// One query's softmax over its causal scores `past` (keys `0..=i`, key mask `keys`), with the
/// semantics of [`masked_softmax`].
fn softmax_past<T: Scalar>(past: &mut [T], keys: &[T]) {
    let any_real = keys.iter().any(|&m| m > T::ZERO);
    let mut mx = T::from_f64(f64::MIN);
    for (&s, &m) in past.iter().zip(keys) {
        if m > T::ZERO || !any_real {
            mx = mx.max(s);
        }
    }
    let mut sum = T::ZERO;
    for (s, &m) in past.iter_mut().zip(keys) {
        *s = if m > T::ZERO || !any_real {
            (*s - mx).exp()
        } else {
            T::ZERO
        };
        sum += *s;
    }
    let inv = T::ONE / sum;
    for s in past.iter_mut() {
        *s *= inv;
    }
}

/// In place `dp ← scale · p ⊙ (dp − Σ_k p_k dp_k)` on the causal triangle and 0 above it: softmax
/// backward. Entries with `p = 0` (masked keys) get zero gradient, as in the reference.
fn softmax_backward<T: Scalar>(dp: &mut [T], p: &[T], t: usize, scale: T) {
    for (i, (drow, prow)) in dp.chunks_exact_mut(t).zip(p.chunks_exact(t)).enumerate() {
        let (past, future) = drow.split_at_mut(i + 1);
        future.fill(T::ZERO);
        let prow = &prow[..=i];
        let dot: T = past.iter().zip(prow).map(|(&a, &b)| a * b).sum();
        for (d, &pv) in past.iter_mut().zip(prow) {
            *d = scale * pv * (*d - dot);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::layers::grad_check::{check_grads, rand_vec};
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    /// Naive reference: explicit loops over (b, h, i, j). Rows with a real key use the
    /// reference's additive −1e4 masks verbatim; rows whose causal past is all padding use the
    /// documented `softmax(s_j)` over `j ≤ i`.
    fn naive_attention(
        qkv: &[f64],
        mask: &[f64],
        b: usize,
        t: usize,
        c: usize,
        nh: usize,
    ) -> Vec<f64> {
        let d = c / nh;
        let mut y = vec![0.0; b * t * c];
        for bi in 0..b {
            for h in 0..nh {
                for i in 0..t {
                    let at = |tok: usize, part: usize, e: usize| {
                        qkv[(bi * t + tok) * 3 * c + part * c + h * d + e]
                    };
                    let any_real = (0..=i).any(|j| mask[bi * t + j] > 0.0);
                    let scores: Vec<f64> = (0..t)
                        .map(|j| {
                            let s = (0..d).map(|e| at(i, 0, e) * at(j, 1, e)).sum::<f64>()
                                / (d as f64).sqrt();
                            match (any_real, j <= i) {
                                (true, true) => s + (1.0 - mask[bi * t + j]) * MASK_VALUE,
                                (true, false) => MASK_VALUE + (1.0 - mask[bi * t + j]) * MASK_VALUE,
                                (false, true) => s,
                                (false, false) => f64::NEG_INFINITY,
                            }
                        })
                        .collect();
                    let mx = scores.iter().cloned().fold(f64::MIN, f64::max);
                    let z: f64 = scores.iter().map(|s| (s - mx).exp()).sum();
                    for e in 0..d {
                        y[(bi * t + i) * c + h * d + e] = (0..t)
                            .map(|j| (scores[j] - mx).exp() / z * at(j, 2, e))
                            .sum();
                    }
                }
            }
        }
        y
    }

    fn run(
        att: &CausalSelfAttention,
        qkv: &[f64],
        mask: &[f64],
        drop: AttnDropout,
    ) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let b = mask.len() / att.seq;
        let mut y = vec![0.0; b * att.seq * att.dim];
        let mut p = vec![0.0; b * att.att_len()];
        let mut pd = vec![0.0; p.len()];
        att.forward(Kernel::F32, &mut y, &mut p, &mut pd, qkv, mask, drop);
        (y, p, pd)
    }

    /// Left-padded mask: sequence 0 has its first 3 tokens padded (so queries 0..3 are fully
    /// masked rows), sequence 1 none.
    fn left_padded_mask(b: usize, t: usize) -> Vec<f64> {
        (0..b * t)
            .map(|i| if i / t == 0 && i % t < 3 { 0.0 } else { 1.0 })
            .collect()
    }

    #[test]
    fn forward_matches_naive_reference_on_tile_boundaries() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        for (t, c, nh) in [(15, 16, 1), (16, 32, 2), (17, 48, 3), (33, 64, 4)] {
            let att = CausalSelfAttention::new(c, nh, t);
            let qkv = rand_vec(&mut rng, 2 * t * 3 * c);
            let mask = left_padded_mask(2, t);
            let (y, _, _) = run(&att, &qkv, &mask, None);
            let want = naive_attention(&qkv, &mask, 2, t, c, nh);
            for (g, w) in y.iter().zip(&want) {
                assert!((g - w).abs() < 1e-12, "t={t} c={c} nh={nh}: {g} vs {w}");
            }
        }
    }

    #[test]
    fn fully_masked_rows_stay_finite_and_gradients_match() {
        let mut rng = ChaCha8Rng::seed_from_u64(6);
        for drop in [None, Some((Dropout::new(0.3), DropoutKey::new(1, 2, 3)))] {
            let (t, c, nh) = (7, 8, 2);
            let att = CausalSelfAttention::new(c, nh, t);
            let qkv = rand_vec(&mut rng, 2 * t * 3 * c);
            let mask = left_padded_mask(2, t);
            let dy = rand_vec(&mut rng, 2 * t * c);
            let (y, p, pd) = run(&att, &qkv, &mask, drop);
            assert!(y.iter().all(|v| v.is_finite()));
            let mut dqkv = vec![0.0; qkv.len()];
            let mut datt = vec![0.0; p.len()];
            att.backward(Kernel::F32, &mut dqkv, &mut datt, &dy, &qkv, &p, &pd, drop);
            assert!(dqkv.iter().all(|v| v.is_finite()));
            check_grads("attention.qkv", &qkv, &dqkv, |v| {
                let (y, _, _) = run(&att, v, &mask, drop);
                y.iter().zip(&dy).map(|(a, b)| a * b).sum()
            });
        }
    }
}

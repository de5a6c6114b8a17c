//! LayerNorm over the feature dimension of row-major `[rows × C]` buffers (GPT-2, eps 1e-5).
//!
//! Two-pass mean/variance as llm.c (`layernorm_forward`), caching `mean` and `rstd` per row for
//! the backward pass.

use crate::matmul::chunk_rows;
use crate::scalar::Scalar;
use rayon::prelude::*;

/// HF GPT-2 `layer_norm_epsilon`.
pub const LN_EPS: f64 = 1e-5;

/// LayerNorm with `dim` features and learnable gain/bias (init 1/0).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LayerNorm {
    /// Feature count `C`.
    pub dim: usize,
}

impl LayerNorm {
    /// LayerNorm over `dim` features.
    pub fn new(dim: usize) -> Self {
        Self { dim }
    }

    /// Forward: `out = (inp − mean)·rstd·weight + bias` per row; writes `mean[rows]`, `rstd[rows]`.
    pub fn forward<T: Scalar>(
        &self,
        out: &mut [T],
        mean: &mut [T],
        rstd: &mut [T],
        inp: &[T],
        weight: &[T],
        bias: &[T],
    ) {
        let c = self.dim;
        let rows = inp.len() / c;
        assert!(
            out.len() == inp.len() && mean.len() == rows && rstd.len() == rows,
            "layernorm shapes"
        );
        let chunk = chunk_rows(rows);
        out.par_chunks_mut(chunk * c)
            .zip(inp.par_chunks(chunk * c))
            .zip(mean.par_chunks_mut(chunk).zip(rstd.par_chunks_mut(chunk)))
            .for_each(|((out, inp), (mean, rstd))| {
                self.forward_rows(out, mean, rstd, inp, weight, bias)
            });
    }

    /// Sequential [`Self::forward`] on a block of rows, for callers that already run one rayon
    /// task per row chunk (the fused transformer block).
    pub(crate) fn forward_rows<T: Scalar>(
        &self,
        out: &mut [T],
        mean: &mut [T],
        rstd: &mut [T],
        inp: &[T],
        weight: &[T],
        bias: &[T],
    ) {
        let c = self.dim;
        let inv_c = T::from_f64(1.0 / c as f64);
        let eps = T::from_f64(LN_EPS);
        for (r, (y, x)) in out.chunks_exact_mut(c).zip(inp.chunks_exact(c)).enumerate() {
            let m = lane_sum(x.iter().copied()) * inv_c;
            let var = lane_sum(x.iter().map(|&v| (v - m) * (v - m))) * inv_c;
            let s = T::ONE / (var + eps).sqrt();
            for (((y, &x), &w), &b) in y.iter_mut().zip(x).zip(weight).zip(bias) {
                *y = (x - m) * s * w + b;
            }
            mean[r] = m;
            rstd[r] = s;
        }
    }

    /// Backward: `dinp += ∂`, `dweight += Σ dout·x̂`, `dbias += Σ dout` (llm.c `layernorm_backward`).
    /// Per-chunk partial sums are added in chunk order, so the result is thread-count independent.
    #[allow(clippy::too_many_arguments)]
    pub fn backward<T: Scalar>(
        &self,
        dinp: &mut [T],
        dweight: &mut [T],
        dbias: &mut [T],
        dout: &[T],
        inp: &[T],
        weight: &[T],
        mean: &[T],
        rstd: &[T],
    ) {
        let c = self.dim;
        let rows = inp.len() / c;
        assert!(
            dinp.len() == inp.len() && dout.len() == inp.len() && mean.len() == rows,
            "layernorm backward shapes"
        );
        let chunk = chunk_rows(rows);
        let partials: Vec<Vec<T>> = dinp
            .par_chunks_mut(chunk * c)
            .zip(dout.par_chunks(chunk * c))
            .zip(inp.par_chunks(chunk * c))
            .zip(mean.par_chunks(chunk).zip(rstd.par_chunks(chunk)))
            .map(|(((dx, dy), x), (mean, rstd))| {
                let mut part = vec![T::ZERO; 2 * c];
                let (pw, pb) = part.split_at_mut(c);
                self.backward_rows(dx, pw, pb, dy, x, weight, mean, rstd);
                part
            })
            .collect();
        for part in partials {
            for (d, p) in dweight.iter_mut().zip(&part[..c]) {
                *d += *p;
            }
            for (d, p) in dbias.iter_mut().zip(&part[c..]) {
                *d += *p;
            }
        }
    }

    /// Sequential [`Self::backward`] on a block of rows: `dinp +=`, and the block's parameter
    /// gradients accumulated into `dweight`/`dbias` (a per-chunk partial in parallel callers).
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn backward_rows<T: Scalar>(
        &self,
        dinp: &mut [T],
        dweight: &mut [T],
        dbias: &mut [T],
        dout: &[T],
        inp: &[T],
        weight: &[T],
        mean: &[T],
        rstd: &[T],
    ) {
        let c = self.dim;
        let inv_c = T::from_f64(1.0 / c as f64);
        let (pw, pb) = (&mut dweight[..c], &mut dbias[..c]);
        for (r, ((dx, dy), x)) in dinp
            .chunks_exact_mut(c)
            .zip(dout.chunks_exact(c))
            .zip(inp.chunks_exact(c))
            .enumerate()
        {
            let (m, s) = (mean[r], rstd[r]);
            for j in 0..c {
                let norm = (x[j] - m) * s;
                pb[j] += dy[j];
                pw[j] += norm * dy[j];
            }
            let dnorm_mean = lane_sum((0..c).map(|j| weight[j] * dy[j])) * inv_c;
            let dnorm_norm_mean =
                lane_sum((0..c).map(|j| weight[j] * dy[j] * ((x[j] - m) * s))) * inv_c;
            for j in 0..c {
                let norm = (x[j] - m) * s;
                let dnorm = weight[j] * dy[j];
                dx[j] += (dnorm - dnorm_mean - norm * dnorm_norm_mean) * s;
            }
        }
    }
}

/// Sum with 8 interleaved accumulators, combined in a fixed order: the row reductions are
/// latency-bound chains of dependent adds otherwise, and a fixed lane assignment keeps the result
/// a function of the data only.
#[inline]
fn lane_sum<T: Scalar>(it: impl Iterator<Item = T>) -> T {
    let mut acc = [T::ZERO; 8];
    for (i, v) in it.enumerate() {
        acc[i % 8] += v;
    }
    ((acc[0] + acc[4]) + (acc[2] + acc[6])) + ((acc[1] + acc[5]) + (acc[3] + acc[7]))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::layers::grad_check::{check_grads, rand_vec};
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn layer_norm_gradients_match_finite_differences() {
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        let (rows, c) = (130, 6);
        let ln = LayerNorm::new(c);
        let x: Vec<f64> = rand_vec(&mut rng, rows * c)
            .iter()
            .map(|v| 3.0 * v + 0.5)
            .collect();
        let w = rand_vec(&mut rng, c);
        let b = rand_vec(&mut rng, c);
        let dout = rand_vec(&mut rng, rows * c);
        let f = |x: &[f64], w: &[f64], b: &[f64]| {
            let (mut y, mut m, mut s) = (vec![0.0; rows * c], vec![0.0; rows], vec![0.0; rows]);
            ln.forward(&mut y, &mut m, &mut s, x, w, b);
            y.iter().zip(&dout).map(|(a, b)| a * b).sum::<f64>()
        };
        let (mut y, mut m, mut s) = (vec![0.0; rows * c], vec![0.0; rows], vec![0.0; rows]);
        ln.forward(&mut y, &mut m, &mut s, &x, &w, &b);
        let (mut dx, mut dw, mut db) = (vec![0.0; rows * c], vec![0.0; c], vec![0.0; c]);
        ln.backward(&mut dx, &mut dw, &mut db, &dout, &x, &w, &m, &s);
        check_grads("ln.inp", &x, &dx, |v| f(v, &w, &b));
        check_grads("ln.weight", &w, &dw, |v| f(&x, v, &b));
        check_grads("ln.bias", &b, &db, |v| f(&x, &w, v));
    }
}

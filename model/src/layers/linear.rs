//! Fully connected layer `y = x·Wᵀ + b` on row-major `[rows × features]` buffers.
//!
//! Weights are stored `[out × in]` as in PyTorch's `nn.Linear` and llm.c. The layer owns no
//! memory: parameters, gradients and activations are slices supplied by the caller (the DT's
//! flat parameter buffer, or a standalone MLP such as SAC's).

use crate::matmul::{chunk_rows, col_sum_acc, gemm_ab, gemm_atb_acc, gemm_rows, view};
use crate::precision::Kernel;
use crate::scalar::Scalar;
use faer::Accum;
use rand::Rng;
use rayon::prelude::*;

/// Shape of a linear layer; the parameter slices are passed to each call.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Linear {
    /// Input features.
    pub inp: usize,
    /// Output features.
    pub out: usize,
}

impl Linear {
    /// A layer mapping `inp` features to `out` features.
    pub fn new(inp: usize, out: usize) -> Self {
        Self { inp, out }
    }

    /// Number of weight entries (`out × in`).
    pub fn weight_len(&self) -> usize {
        self.out * self.inp
    }

    /// Forward `out[rows×out] = inp[rows×in] · weight[out×in]ᵀ + bias[out]`, the product on
    /// `kernel`.
    pub fn forward<T: Scalar>(
        &self,
        kernel: Kernel,
        out: &mut [T],
        inp: &[T],
        weight: &[T],
        bias: &[T],
    ) {
        let (i, o) = (self.inp, self.out);
        let rows = inp.len() / i;
        assert!(
            out.len() == rows * o && inp.len() == rows * i,
            "linear forward shapes"
        );
        assert!(
            weight.len() == o * i && bias.len() == o,
            "linear parameter shapes"
        );
        out.par_chunks_mut(chunk_rows(rows) * o)
            .zip(inp.par_chunks(chunk_rows(rows) * i))
            .for_each(|(y, x)| self.forward_rows(kernel, y, x, weight, bias));
    }

    /// Sequential [`Self::forward`] on a block of rows (`Par::Seq` GEMM), for callers that
    /// already run one rayon task per row chunk.
    pub(crate) fn forward_rows<T: Scalar>(
        &self,
        kernel: Kernel,
        out: &mut [T],
        inp: &[T],
        weight: &[T],
        bias: &[T],
    ) {
        for row in out.chunks_exact_mut(self.out) {
            row.copy_from_slice(bias);
        }
        let wt = view(weight, self.out, self.inp).transpose();
        gemm_rows(kernel, out, Accum::Add, inp, wt);
    }

    /// Sequential input gradient `dinp = dout·W` (overwritten) on a block of rows.
    pub(crate) fn input_grad_rows<T: Scalar>(
        &self,
        kernel: Kernel,
        dinp: &mut [T],
        dout: &[T],
        weight: &[T],
    ) {
        let w = view(weight, self.out, self.inp);
        gemm_rows(kernel, dinp, Accum::Replace, dout, w);
    }

    /// Backward: `dweight += doutᵀ·inp`, `dbias += Σ_rows dout`, and if given `dinp = dout·W`
    /// (overwritten, not accumulated; pass `None` when the input needs no gradient), the products
    /// on `kernel`.
    #[allow(clippy::too_many_arguments)]
    pub fn backward<T: Scalar>(
        &self,
        kernel: Kernel,
        dinp: Option<&mut [T]>,
        dweight: &mut [T],
        dbias: &mut [T],
        dout: &[T],
        inp: &[T],
        weight: &[T],
    ) {
        let (i, o) = (self.inp, self.out);
        let rows = dout.len() / o;
        assert!(
            inp.len() == rows * i && dweight.len() == o * i && dbias.len() == o,
            "linear backward shapes"
        );
        gemm_atb_acc(kernel, dweight, dout, inp, rows, o, i);
        col_sum_acc(dbias, dout, o);
        if let Some(dinp) = dinp {
            gemm_ab(kernel, dinp, Accum::Replace, dout, weight, rows, o, i);
        }
    }

    /// PyTorch `nn.Linear` default init: weight and bias `U(±1/√in)` (kzl DT's own embeddings
    /// and action head keep this init).
    pub fn init_pytorch<T: Scalar>(&self, weight: &mut [T], bias: &mut [T], rng: &mut impl Rng) {
        let bound = 1.0 / (self.inp as f64).sqrt();
        for v in weight.iter_mut().chain(bias.iter_mut()) {
            *v = T::from_f64(rng.random_range(-bound..bound));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::layers::grad_check::{check_grads, rand_vec};
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn linear_gradients_match_finite_differences() {
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        let lin = Linear::new(5, 7);
        let rows = 70;
        let x = rand_vec(&mut rng, rows * 5);
        let w = rand_vec(&mut rng, 35);
        let b = rand_vec(&mut rng, 7);
        let dout = rand_vec(&mut rng, rows * 7);
        let f = |x: &[f64], w: &[f64], b: &[f64]| {
            let mut y = vec![0.0; rows * 7];
            lin.forward(Kernel::F32, &mut y, x, w, b);
            y.iter().zip(&dout).map(|(a, b)| a * b).sum::<f64>()
        };
        let mut dx = vec![0.0; rows * 5];
        let mut dw = vec![0.0; 35];
        let mut db = vec![0.0; 7];
        lin.backward(Kernel::F32, Some(&mut dx), &mut dw, &mut db, &dout, &x, &w);
        check_grads("linear.inp", &x, &dx, |v| f(v, &w, &b));
        check_grads("linear.weight", &w, &dw, |v| f(&x, v, &b));
        check_grads("linear.bias", &b, &db, |v| f(&x, &w, v));
    }
}

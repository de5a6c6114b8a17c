//! Multi-layer perceptron `Linear → ReLU → … → Linear` on one flat parameter slice.
//!
//! SAC's actor trunk and each Q network are this MLP (CleanRL `sac_continuous_action.py`:
//! `fc1 → relu → fc2 → relu → head`). It is built from the DT's own [`Linear`] layer and ReLU
//! functions, so the forward/backward kernels exist once in the crate. Parameters are one flat
//! slice (weight then bias per layer, llm.c `ParameterTensors`), which keeps Adam, Polyak
//! averaging and checkpointing flat loops.

use crate::layers::{Linear, relu_backward, relu_forward};
use crate::matmul::gemm_ab;
use crate::params::LinearParams;
use crate::precision::Kernel;
use crate::scalar::Scalar;
use faer::Accum;
use rand::Rng;

/// Layer shapes and their ranges in the flat parameter slice.
#[derive(Clone, Debug, PartialEq)]
pub struct Mlp {
    layers: Vec<LinearParams>,
    len: usize,
}

/// Forward activations of one [`Mlp`] call, kept for its backward (llm.c activation buffers).
///
/// Buffers grow to the largest row count seen and are reused, so acting on one observation and
/// training on a batch do not reallocate once warmed up.
#[derive(Clone, Debug, Default)]
pub struct MlpCache<T> {
    /// `acts[0]` is the input `[rows × inp]`, `acts[k]` the (post-ReLU) output of layer `k`.
    acts: Vec<Vec<T>>,
    /// Two gradient buffers swapped layer by layer in backward.
    grad: [Vec<T>; 2],
}

impl Mlp {
    /// `inp → hidden[0] → … → out` with ReLU after every hidden layer and none after the last.
    pub fn new(inp: usize, hidden: &[usize], out: usize) -> Self {
        let dims: Vec<usize> = std::iter::once(inp)
            .chain(hidden.iter().copied())
            .chain(std::iter::once(out))
            .collect();
        let mut len = 0;
        let layers = dims
            .windows(2)
            .map(|d| {
                let layer = Linear::new(d[0], d[1]);
                let w = len..len + layer.weight_len();
                let b = w.end..w.end + layer.out;
                len = b.end;
                LinearParams { layer, w, b }
            })
            .collect();
        Self { layers, len }
    }

    /// Number of parameters (the flat slice's length).
    pub fn param_len(&self) -> usize {
        self.len
    }

    /// Input features.
    pub fn inp(&self) -> usize {
        self.layers[0].layer.inp
    }

    /// Output features.
    pub fn out(&self) -> usize {
        self.layers[self.layers.len() - 1].layer.out
    }

    /// Fresh parameters with PyTorch's `nn.Linear` default init (CleanRL keeps it for SAC).
    pub fn init<T: Scalar>(&self, rng: &mut impl Rng) -> Vec<T> {
        let mut params = vec![T::ZERO; self.len];
        for l in &self.layers {
            let (w, b) = params[l.w.start..l.b.end].split_at_mut(l.w.len());
            l.layer.init_pytorch(w, b, rng);
        }
        params
    }

    /// Forward `inp [rows × inp]`; returns the output `[rows × out]`, which stays in `cache`.
    pub fn forward<'c, T: Scalar>(
        &self,
        params: &[T],
        cache: &'c mut MlpCache<T>,
        inp: &[T],
    ) -> &'c [T] {
        let rows = inp.len() / self.inp();
        cache.acts.resize_with(self.layers.len() + 1, Vec::new);
        cache.acts[0].clear();
        cache.acts[0].extend_from_slice(inp);
        for (k, l) in self.layers.iter().enumerate() {
            let (done, rest) = cache.acts.split_at_mut(k + 1);
            let out = &mut rest[0];
            out.resize(rows * l.layer.out, T::ZERO);
            l.forward(Kernel::F32, params, out, &done[k]);
            if k + 1 < self.layers.len() {
                relu_forward(out);
            }
        }
        &cache.acts[self.layers.len()]
    }

    /// Backward of the last [`Self::forward`] for output gradient `dout [rows × out]`.
    ///
    /// With `grads` the parameter gradients are accumulated into it (`+=`, llm.c); with `None`
    /// only the input gradient is computed (e.g. `∂Q/∂a` for the actor loss, where the critic's
    /// own parameters get no gradient). `dinp [rows × inp]`, if given, is overwritten.
    pub fn backward<T: Scalar>(
        &self,
        params: &[T],
        mut grads: Option<&mut [T]>,
        cache: &mut MlpCache<T>,
        dout: &[T],
        dinp: Option<&mut [T]>,
    ) {
        let n = self.layers.len();
        let rows = dout.len() / self.out();
        let [cur, next] = &mut cache.grad;
        cur.clear();
        cur.extend_from_slice(dout);
        let mut dinp = dinp;
        for k in (0..n).rev() {
            let l = &self.layers[k];
            if k + 1 < n {
                relu_backward(cur, &cache.acts[k + 1]);
            }
            let target: Option<&mut [T]> = if k > 0 {
                next.resize(rows * l.layer.inp, T::ZERO);
                Some(next.as_mut_slice())
            } else {
                dinp.take()
            };
            match grads.as_deref_mut() {
                Some(g) => l.backward(Kernel::F32, params, g, target, cur, &cache.acts[k]),
                None => {
                    if let Some(t) = target {
                        let w = &params[l.w.clone()];
                        gemm_ab(
                            Kernel::F32,
                            t,
                            Accum::Replace,
                            cur,
                            w,
                            rows,
                            l.layer.out,
                            l.layer.inp,
                        );
                    }
                }
            }
            std::mem::swap(cur, next);
        }
    }
}

#[cfg(test)]
impl<T: Scalar> MlpCache<T> {
    /// Hash of the ReLU sign pattern: which linear piece the last forward lay in (for
    /// [`crate::layers::grad_check::check_grads_piecewise`]).
    pub(crate) fn kink_signature(&self) -> u64 {
        use std::hash::{Hash, Hasher};
        let mut h = std::collections::hash_map::DefaultHasher::new();
        let hidden = &self.acts[1..self.acts.len() - 1];
        for v in hidden.iter().flatten() {
            (*v > T::ZERO).hash(&mut h);
        }
        h.finish()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::layers::grad_check::{check_grads_piecewise, rand_vec};
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn mlp_gradients_match_finite_differences() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mlp = Mlp::new(4, &[6, 5], 3);
        let rows = 7;
        let params: Vec<f64> = mlp.init(&mut rng);
        let x = rand_vec(&mut rng, rows * 4);
        let dout = rand_vec(&mut rng, rows * 3);
        let f = |p: &[f64], x: &[f64]| {
            let mut c = MlpCache::default();
            let y = mlp.forward(p, &mut c, x);
            let v = y.iter().zip(&dout).map(|(a, b)| a * b).sum::<f64>();
            (v, c.kink_signature())
        };
        let mut cache = MlpCache::default();
        mlp.forward(&params, &mut cache, &x);
        let mut dp = vec![0.0; mlp.param_len()];
        let mut dx = vec![0.0; x.len()];
        mlp.backward(&params, Some(&mut dp), &mut cache, &dout, Some(&mut dx));
        check_grads_piecewise("mlp.params", &params, &dp, |p| f(p, &x));
        check_grads_piecewise("mlp.inp", &x, &dx, |x| f(&params, x));
        // the input-only path gives the same input gradient
        let mut dx_only = vec![0.0; x.len()];
        mlp.backward(&params, None, &mut cache, &dout, Some(&mut dx_only));
        assert_eq!(dx, dx_only);
    }
}

//! Lookup table `nn.Embedding(n, dim)`: the DT's learned timestep embedding.

use crate::scalar::Scalar;
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};

/// Table of `n` learned vectors of length `dim`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Embedding {
    /// Number of rows (kzl DT: `max_ep_len` = 1000).
    pub n: usize,
    /// Vector length.
    pub dim: usize,
}

impl Embedding {
    /// Table with `n` entries of length `dim`.
    pub fn new(n: usize, dim: usize) -> Self {
        Self { n, dim }
    }

    /// Forward, accumulating: `out[r] += table[idx[r]]` (the timestep vector is *added* to the
    /// token embeddings, kzl `decision_transformer.py`).
    pub fn forward_add<T: Scalar>(&self, out: &mut [T], idx: &[usize], table: &[T]) {
        assert!(out.len() == idx.len() * self.dim, "embedding output shape");
        for (row, &i) in out.chunks_exact_mut(self.dim).zip(idx) {
            assert!(i < self.n, "embedding index {i} out of range 0..{}", self.n);
            for (o, &t) in row.iter_mut().zip(&table[i * self.dim..(i + 1) * self.dim]) {
                *o += t;
            }
        }
    }

    /// Backward: `dtable[idx[r]] += dout[r]`, scattered sequentially in row order (determinism).
    pub fn backward<T: Scalar>(&self, dtable: &mut [T], dout: &[T], idx: &[usize]) {
        for (row, &i) in dout.chunks_exact(self.dim).zip(idx) {
            for (d, &g) in dtable[i * self.dim..(i + 1) * self.dim].iter_mut().zip(row) {
                *d += g;
            }
        }
    }

    /// PyTorch `nn.Embedding` default init N(0, 1).
    pub fn init_pytorch<T: Scalar>(&self, table: &mut [T], rng: &mut impl Rng) {
        for v in table {
            let z: f64 = StandardNormal.sample(rng);
            *v = T::from_f64(z);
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
    fn embedding_gradient_matches_finite_differences_with_repeated_indices() {
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        let emb = Embedding::new(5, 3);
        let idx = [0, 4, 4, 2, 0, 0];
        let table = rand_vec(&mut rng, 15);
        let dout = rand_vec(&mut rng, 18);
        let mut dt = vec![0.0; 15];
        emb.backward(&mut dt, &dout, &idx);
        check_grads("embedding", &table, &dt, |t| {
            let mut out = vec![0.0; 18];
            emb.forward_add(&mut out, &idx, t);
            out.iter().zip(&dout).map(|(a, b)| a * b).sum()
        });
    }
}

//! ReLU activation (kzl DT: `activation_function='relu'` in the GPT-2 MLP).

use crate::scalar::Scalar;
use rayon::prelude::*;

/// Elements per parallel task.
const PAR_CHUNK: usize = 1 << 14;

/// In-place `x = max(x, 0)`; the output doubles as the cache for [`relu_backward`].
pub fn relu_forward<T: Scalar>(x: &mut [T]) {
    x.par_chunks_mut(PAR_CHUNK).for_each(|xs| {
        for v in xs {
            *v = v.max(T::ZERO);
        }
    });
}

/// In-place `dout *= (out > 0)`, where `out` is the forward output.
pub fn relu_backward<T: Scalar>(dout: &mut [T], out: &[T]) {
    dout.par_chunks_mut(PAR_CHUNK)
        .zip(out.par_chunks(PAR_CHUNK))
        .for_each(|(d, y)| {
            // an unconditional select: a conditional store does not vectorise
            for (d, &y) in d.iter_mut().zip(y) {
                *d = if y > T::ZERO { *d } else { T::ZERO };
            }
        });
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::layers::grad_check::{check_grads, rand_vec};
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn relu_gradient_matches_finite_differences() {
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        // keep inputs away from the kink at 0, where the derivative is undefined
        let x: Vec<f64> = rand_vec(&mut rng, 200)
            .iter()
            .map(|v| if v.abs() < 0.01 { 0.5 } else { *v })
            .collect();
        let dout = rand_vec(&mut rng, 200);
        let mut y = x.clone();
        relu_forward(&mut y);
        let mut d = dout.clone();
        relu_backward(&mut d, &y);
        check_grads("relu", &x, &d, |v| {
            let mut y = v.to_vec();
            relu_forward(&mut y);
            y.iter().zip(&dout).map(|(a, b)| a * b).sum()
        });
    }
}

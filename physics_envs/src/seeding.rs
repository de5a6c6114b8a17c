//! Seed derivation: one user seed fans out into independent, reproducible streams.
//!
//! Every consumer (an episode, a task's expert, an evaluation round) gets its own seed from
//! the user seed and a path of integers, so results never depend on the order in which
//! threads happen to run.

use rand::{RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Derives a child seed from `seed` and a path such as `[task, episode]`.
///
/// Each path element selects a ChaCha stream and the first output word becomes the next
/// seed, so distinct paths give unrelated seeds.
pub fn derive_seed(seed: u64, path: &[u64]) -> u64 {
    path.iter().fold(seed, |acc, &p| {
        let mut rng = ChaCha8Rng::seed_from_u64(acc);
        rng.set_stream(p.wrapping_add(1));
        rng.next_u64()
    })
}

/// A ChaCha8 generator for the given seed and path.
pub fn rng_for(seed: u64, path: &[u64]) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(derive_seed(seed, path))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paths_give_distinct_reproducible_seeds() {
        let a = derive_seed(1, &[0, 1]);
        assert_eq!(a, derive_seed(1, &[0, 1]));
        assert_ne!(a, derive_seed(1, &[1, 0]));
        assert_ne!(a, derive_seed(2, &[0, 1]));
        assert_ne!(derive_seed(1, &[0]), derive_seed(1, &[]));
    }
}

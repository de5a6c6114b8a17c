//! Inverted dropout with a counter-based mask.
//!
//! The keep/drop decision of element `i` is a pure function of `(key, i)` — a SplitMix64 hash of
//! the key and `i / 4`, whose four 16-bit lanes decide four consecutive elements. Nothing is
//! stored between forward and backward (the mask is regenerated), the result does not depend on
//! how the work is split over threads, and a training step's masks are derived from
//! `(seed, step)` alone, which makes resumed runs bit-identical. The keep probability is
//! quantised to 1/65536 (p = 0.1 becomes 6554/65536 = 0.100006).

use crate::scalar::Scalar;
use rayon::prelude::*;

/// Elements per parallel task; a multiple of 4 so each hash's four lanes stay in one task.
const PAR_CHUNK: usize = 1 << 14;

/// Identifies one dropout site in one training step; mask bits depend only on this and the index.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct DropoutKey(u64);

impl DropoutKey {
    /// Key for `site` (a per-model dropout location number) in step `step` of a run seeded `seed`.
    pub fn new(seed: u64, step: u64, site: u64) -> Self {
        Self(
            mix(mix(seed ^ 0x6a09_e667_f3bc_c908) ^ step)
                .wrapping_add(site.wrapping_mul(0x9e37_79b9_7f4a_7c15)),
        )
    }
}

/// SplitMix64 finaliser (Steele, Lea & Flood 2014): a fast bijective 64-bit mixer.
#[inline(always)]
fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// Dropout with drop probability `p` (kzl DT / GPT-2: 0.1 at four places), identity when `p == 0`.
#[derive(Clone, Copy, Debug)]
pub struct Dropout {
    /// Drop threshold in units of 1/65536.
    threshold: u32,
}

impl Dropout {
    /// Dropout dropping each element with probability `p` (quantised to 1/65536).
    pub fn new(p: f64) -> Self {
        assert!(
            (0.0..1.0).contains(&p),
            "dropout probability {p} outside [0, 1)"
        );
        Self {
            threshold: (p * 65536.0).round() as u32,
        }
    }

    /// Whether this dropout does nothing (p = 0).
    pub fn is_identity(&self) -> bool {
        self.threshold == 0
    }

    /// In place `x[i] *= keep(i) / (1 − p)` where `x[0]` is element number `offset` of the site.
    /// `offset` must be a multiple of 4.
    pub fn forward<T: Scalar>(&self, x: &mut [T], key: DropoutKey, offset: u64) {
        if self.is_identity() {
            return;
        }
        assert!(
            offset.is_multiple_of(4),
            "dropout offset {offset} not a multiple of 4"
        );
        x.par_chunks_mut(PAR_CHUNK)
            .enumerate()
            .for_each(|(c, xs)| self.apply(xs, key, offset + (c * PAR_CHUNK) as u64));
    }

    /// Sequential [`Self::forward`] (same mask, same `offset` rule), for callers that already run
    /// one rayon task per row chunk.
    pub(crate) fn apply<T: Scalar>(&self, x: &mut [T], key: DropoutKey, offset: u64) {
        if self.is_identity() {
            return;
        }
        debug_assert!(offset.is_multiple_of(4));
        let scale = T::from_f64(65536.0 / (65536.0 - self.threshold as f64));
        let th = self.threshold;
        for (g, quad) in x.chunks_mut(4).enumerate() {
            let h = mix(key.0 ^ ((offset >> 2) + g as u64));
            for (lane, v) in quad.iter_mut().enumerate() {
                let u = ((h >> (16 * lane)) & 0xffff) as u32;
                *v = if u >= th { *v * scale } else { T::ZERO };
            }
        }
    }

    /// `dst = drop(src)` with the mask of [`Self::apply`]: one pass instead of copy + apply.
    pub(crate) fn apply_from<T: Scalar>(
        &self,
        dst: &mut [T],
        src: &[T],
        key: DropoutKey,
        offset: u64,
    ) {
        if self.is_identity() {
            dst.copy_from_slice(src);
            return;
        }
        debug_assert!(offset.is_multiple_of(4));
        let scale = T::from_f64(65536.0 / (65536.0 - self.threshold as f64));
        let th = self.threshold;
        for (g, (quad, sq)) in dst.chunks_mut(4).zip(src.chunks(4)).enumerate() {
            let h = mix(key.0 ^ ((offset >> 2) + g as u64));
            for (lane, (v, &s)) in quad.iter_mut().zip(sq).enumerate() {
                let u = ((h >> (16 * lane)) & 0xffff) as u32;
                *v = if u >= th { s * scale } else { T::ZERO };
            }
        }
    }

    /// Backward of [`Dropout::forward`]: the same diagonal map applied to the incoming gradient,
    /// so it regenerates the identical mask from `(key, offset)`.
    pub fn backward<T: Scalar>(&self, dx: &mut [T], key: DropoutKey, offset: u64) {
        self.forward(dx, key, offset);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn drop_rate_and_scale_match_p() {
        let d = Dropout::new(0.1);
        let mut x = vec![1.0f64; 1 << 20];
        d.forward(&mut x, DropoutKey::new(7, 3, 1), 0);
        let dropped = x.iter().filter(|&&v| v == 0.0).count() as f64 / x.len() as f64;
        assert!((dropped - 0.1).abs() < 2e-3, "drop rate {dropped}");
        let mean = x.iter().sum::<f64>() / x.len() as f64;
        assert!(
            (mean - 1.0).abs() < 3e-3,
            "inverted dropout keeps the mean: {mean}"
        );
    }

    #[test]
    fn mask_depends_on_offset_not_on_split() {
        let d = Dropout::new(0.5);
        let key = DropoutKey::new(1, 2, 3);
        let mut whole = vec![1.0f32; 40_000];
        d.forward(&mut whole, key, 0);
        let mut parts = vec![1.0f32; 40_000];
        let (a, b) = parts.split_at_mut(20_000);
        d.forward(a, key, 0);
        d.forward(b, key, 20_000);
        assert_eq!(whole, parts);
        let mut other = vec![1.0f32; 40_000];
        d.forward(&mut other, DropoutKey::new(1, 3, 3), 0);
        assert_ne!(whole, other, "a different step must give a different mask");
    }
}

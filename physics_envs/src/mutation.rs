//! Seeded byte mutations of a valid file, for the loaders' robustness tests: every loader of a
//! user file must answer each mutated input with an error or a correct value, never a panic,
//! a hang or an allocation sized by a corrupted length field. Deterministic per seed, so a
//! failing case is reproduced by its number.

use std::panic::{AssertUnwindSafe, catch_unwind};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Numbers that break parsers and length fields when written into a file.
const HOSTILE: [&str; 6] = [
    "99999999999999999999",
    "-1",
    "1e309",
    "NaN",
    "18446744073709551615",
    "\u{0}",
];

/// Mutated copies of one valid input.
pub struct Mutator {
    original: Vec<u8>,
    seed: u64,
}

impl Mutator {
    /// Mutations of `original`; `seed` fixes the sequence.
    pub fn new(original: impl Into<Vec<u8>>, seed: u64) -> Self {
        Self {
            original: original.into(),
            seed,
        }
    }

    /// Mutated input number `case`: one to three of bit flips, byte overwrites, truncation,
    /// a duplicated or deleted slice, a hostile number spliced in, or eight bytes of
    /// `u64::MAX` (a length field claiming exabytes, at the start or anywhere).
    pub fn case(&self, case: u64) -> Vec<u8> {
        let mut rng =
            ChaCha8Rng::seed_from_u64(self.seed ^ case.wrapping_mul(0x9e37_79b9_7f4a_7c15));
        let mut out = self.original.clone();
        for _ in 0..rng.random_range(1..=3) {
            if out.is_empty() {
                out.push(rng.random());
                continue;
            }
            let at = rng.random_range(0..out.len());
            match rng.random_range(0..7) {
                0 => out[at] ^= 1 << rng.random_range(0..8),
                1 => out[at] = rng.random(),
                2 => out.truncate(at),
                3 => {
                    let end = rng.random_range(at..=out.len().min(at + 64));
                    let slice = out[at..end].to_vec();
                    out.splice(at..at, slice);
                }
                4 => {
                    let end = rng.random_range(at..=out.len().min(at + 64));
                    out.drain(at..end);
                }
                5 => {
                    let word = HOSTILE[rng.random_range(0..HOSTILE.len())];
                    out.splice(at..at, word.bytes());
                }
                _ => {
                    let start = if rng.random_bool(0.5) { 0 } else { at };
                    let end = (start + 8).min(out.len());
                    out[start..end].fill(0xff);
                }
            }
        }
        out
    }

    /// Runs `check` on cases `0..cases` (the case number and its bytes); a panic inside it is
    /// reported as a panic naming `name` and the case, so the failing input is reproducible.
    pub fn each_case(&self, name: &str, cases: u64, mut check: impl FnMut(u64, &[u8])) {
        for case in 0..cases {
            let bytes = self.case(case);
            if catch_unwind(AssertUnwindSafe(|| check(case, &bytes))).is_err() {
                panic!("{name}: mutation case {case} panicked");
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cases_are_deterministic_and_differ_from_the_original() {
        let m = Mutator::new(b"[episode]\nlength = 600\n".to_vec(), 3);
        assert_eq!(m.case(17), m.case(17));
        let changed = (0..200).filter(|&c| m.case(c) != m.original).count();
        assert!(changed >= 190, "{changed} of 200 cases changed the input");
    }
}

//! Mean and standard deviation, the one summary used for episodes, tasks and seeds.
//!
//! The standard deviation is the **population** one (divide by n, numpy's default `np.std`),
//! which is what "± one standard deviation of three seeds" in the paper's tables and Figure 3
//! most plausibly was; with 3 seeds the sample std would be √(3/2) ≈ 1.22× larger.

use serde::{Deserialize, Serialize};

/// Mean ± population standard deviation of a non-empty set of values.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MeanStd {
    /// Arithmetic mean.
    pub mean: f32,
    /// Population standard deviation √(Σ(x − mean)²/n).
    pub std: f32,
    /// Number of values.
    pub n: usize,
}

impl MeanStd {
    /// Summarises `values` (accumulated in f64); `None` when empty.
    pub fn of(values: &[f32]) -> Option<Self> {
        if values.is_empty() {
            return None;
        }
        let n = values.len() as f64;
        let mean = values.iter().map(|&v| f64::from(v)).sum::<f64>() / n;
        let var = values
            .iter()
            .map(|&v| (f64::from(v) - mean).powi(2))
            .sum::<f64>()
            / n;
        Some(Self {
            mean: mean as f32,
            std: var.sqrt() as f32,
            n: values.len(),
        })
    }

    /// `"mean ± std"` with two decimals, the paper's table cell format.
    pub fn cell(&self) -> String {
        format!("{:.2} ± {:.2}", self.mean, self.std)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn population_std_by_hand() {
        // mean 4, squared deviations 4 + 0 + 4 = 8, /3 → std √(8/3) = 1.63299.
        let s = MeanStd::of(&[2.0, 4.0, 6.0]).unwrap();
        assert_eq!(s.n, 3);
        assert!((s.mean - 4.0).abs() < 1e-6);
        assert!((s.std - (8.0f32 / 3.0).sqrt()).abs() < 1e-6);
        assert_eq!(s.cell(), "4.00 ± 1.63");
        assert_eq!(MeanStd::of(&[]), None);
        assert_eq!(MeanStd::of(&[1.5]).unwrap().std, 0.0);
    }
}

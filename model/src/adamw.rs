//! AdamW with linear warm-up and global grad-norm clipping, as the reference training loop
//! (`torch.optim.AdamW(lr=1e-4, weight_decay=1e-4)` on all parameters, `LambdaLR(min((s+1)/warmup, 1))`,
//! `clip_grad_norm_(params, 0.25)`).

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Elements per parallel task; fixed so reductions are thread-count independent.
const CHUNK: usize = 1 << 14;

/// Optimiser hyper-parameters (defaults: kzl DT / prompt-dt / author configs).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[must_use = "Builder functions return the updated builder"]
pub struct AdamWConfig {
    /// Peak learning rate (1e-4).
    pub lr: f64,
    /// First-moment decay (0.9, PyTorch default).
    pub beta1: f64,
    /// Second-moment decay (0.999).
    pub beta2: f64,
    /// Denominator epsilon (1e-8).
    pub eps: f64,
    /// Decoupled weight decay on all parameters (1e-4; no no-decay group, as the reference).
    pub weight_decay: f64,
    /// Linear warm-up steps (10 000).
    pub warmup_steps: u64,
    /// Global gradient-norm clip (0.25).
    pub grad_clip: f64,
}

impl Default for AdamWConfig {
    fn default() -> Self {
        Self {
            lr: 1e-4,
            beta1: 0.9,
            beta2: 0.999,
            eps: 1e-8,
            weight_decay: 1e-4,
            warmup_steps: 10_000,
            grad_clip: 0.25,
        }
    }
}

impl AdamWConfig {
    /// Sets the peak learning rate.
    pub fn lr(mut self, v: f64) -> Self {
        self.lr = v;
        self
    }
    /// Sets the warm-up length.
    pub fn warmup_steps(mut self, v: u64) -> Self {
        self.warmup_steps = v;
        self
    }
    /// Sets the weight decay.
    pub fn weight_decay(mut self, v: f64) -> Self {
        self.weight_decay = v;
        self
    }
    /// Sets the gradient clip.
    pub fn grad_clip(mut self, v: f64) -> Self {
        self.grad_clip = v;
        self
    }

    /// Learning rate of 0-based step `step`: `lr·min((step+1)/warmup, 1)`.
    pub fn lr_at(&self, step: u64) -> f64 {
        self.lr * ((step + 1) as f64 / self.warmup_steps.max(1) as f64).min(1.0)
    }
}

/// Optimiser state: first/second moments in the parameter layout and the step count.
#[derive(Clone, Debug, PartialEq)]
pub struct AdamW {
    /// First moments.
    pub m: Vec<f32>,
    /// Second moments.
    pub v: Vec<f32>,
    /// Completed updates (PyTorch's `state['step']`).
    pub t: u64,
}

impl AdamW {
    /// Zero state for `n` parameters.
    pub fn new(n: usize) -> Self {
        Self {
            m: vec![0.0; n],
            v: vec![0.0; n],
            t: 0,
        }
    }

    /// One PyTorch-AdamW update at learning rate `lr`:
    /// `p −= lr·wd·p; m, v updated; p −= lr·m̂/(√v̂ + eps)`.
    pub fn step(&mut self, cfg: &AdamWConfig, params: &mut [f32], grads: &[f32], lr: f64) {
        self.t += 1;
        let bc1 = 1.0 - cfg.beta1.powi(self.t as i32);
        let bc2 = 1.0 - cfg.beta2.powi(self.t as i32);
        let (b1, b2) = (cfg.beta1 as f32, cfg.beta2 as f32);
        let decay = (1.0 - lr * cfg.weight_decay) as f32;
        let step_size = (lr / bc1) as f32;
        let bc2_sqrt = bc2.sqrt() as f32;
        let eps = cfg.eps as f32;
        params
            .par_chunks_mut(CHUNK)
            .zip(grads.par_chunks(CHUNK))
            .zip(
                self.m
                    .par_chunks_mut(CHUNK)
                    .zip(self.v.par_chunks_mut(CHUNK)),
            )
            .for_each(|((p, g), (m, v))| {
                for i in 0..p.len() {
                    p[i] *= decay;
                    m[i] = b1 * m[i] + (1.0 - b1) * g[i];
                    v[i] = b2 * v[i] + (1.0 - b2) * g[i] * g[i];
                    p[i] -= step_size * m[i] / (v[i].sqrt() / bc2_sqrt + eps);
                }
            });
    }
}

/// Global L2 norm of `grads` (accumulated in `f64` in a fixed chunk order), then scaled by
/// `max_norm/(norm + 1e-6)` if that is below 1 (`torch.nn.utils.clip_grad_norm_`). Returns the
/// norm before clipping.
pub fn clip_grad_norm(grads: &mut [f32], max_norm: f64) -> f64 {
    let partial: Vec<f64> = grads
        .par_chunks(CHUNK)
        .map(|g| g.iter().map(|&x| (x as f64) * (x as f64)).sum())
        .collect();
    let norm = partial.iter().sum::<f64>().sqrt();
    let coef = max_norm / (norm + 1e-6);
    if coef < 1.0 {
        let c = coef as f32;
        grads
            .par_chunks_mut(CHUNK)
            .for_each(|g| g.iter_mut().for_each(|x| *x *= c));
    }
    norm
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn warmup_is_linear_then_constant() {
        let c = AdamWConfig::default();
        assert_eq!(c.lr_at(0), 1e-4 / 10_000.0);
        assert_eq!(c.lr_at(9_999), 1e-4);
        assert_eq!(c.lr_at(50_000), 1e-4);
    }

    #[test]
    fn first_adamw_step_matches_the_closed_form() {
        // after one step m̂ = g, v̂ = g², so p ← p(1 − lr·wd) − lr·g/(|g| + eps)
        let cfg = AdamWConfig::default();
        let mut p = vec![1.0f32, -2.0];
        let g = [0.5f32, -0.25];
        let mut opt = AdamW::new(2);
        opt.step(&cfg, &mut p, &g, 1e-3);
        let want = |p0: f64, g: f64| p0 * (1.0 - 1e-3 * 1e-4) - 1e-3 * g / (g.abs() + 1e-8);
        assert!((p[0] as f64 - want(1.0, 0.5)).abs() < 1e-6);
        assert!((p[1] as f64 - want(-2.0, -0.25)).abs() < 1e-6);
    }

    #[test]
    fn clipping_rescales_to_the_max_norm() {
        let mut g = vec![3.0f32, 4.0];
        let n = clip_grad_norm(&mut g, 0.25);
        assert!((n - 5.0).abs() < 1e-12);
        let after = ((g[0] * g[0] + g[1] * g[1]) as f64).sqrt();
        assert!((after - 0.25).abs() < 1e-6);
        let mut small = vec![0.01f32];
        clip_grad_norm(&mut small, 0.25);
        assert_eq!(small, vec![0.01]);
    }
}

//! Benchmarks for `mpdt bench train --json`: the configurations of `torch_dt_bench.py`.
//!
//! Training step = forward + backward + grad-norm clip + AdamW at the paper size (S = 20, A = 6,
//! K = 20, H = 128, 3 layers, 1 head, dropout 0.1) on a synthetic batch with 10 % left-padded rows;
//! inference = one eval-mode forward over 100 contexts. GFLOP/s uses the reference's analytic count
//! (`fwd_flops`: 2·M·K·N per GEMM incl. QKᵀ and AV; training = 3 × forward).

use crate::adamw::{AdamW, AdamWConfig, clip_grad_norm};
use crate::config::{ModelConfig, PromptKind};
use crate::cpu::CpuFeatures;
use crate::decision_transformer::{DecisionTransformer, Mode};
use crate::precision::{Kernel, Precision};
use crate::synthetic::synthetic_batch;
use crate::workspace::Workspace;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use std::time::Instant;

/// One benchmark result, serialised as a JSON line.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BenchRecord {
    /// `dt` or `task-learned-dt`.
    pub method: String,
    /// Rows per step.
    pub batch: usize,
    /// `--prompt-len` (learned tokens, 3n).
    pub prompt_len: usize,
    /// `train` or `infer`.
    pub kind: String,
    /// rayon threads used.
    pub threads: usize,
    /// Median milliseconds per step.
    pub ms_per_step: f64,
    /// Fastest step in milliseconds.
    pub ms_min: f64,
    /// Tokens (rows × T) per second at the median.
    pub tokens_per_sec: f64,
    /// Analytic GFLOP/s at the median.
    pub gflops: f64,
    /// Arithmetic of the products ([`Kernel::precision`]).
    pub precision: String,
    /// The GEMM kernel that ran ([`Kernel::name`]).
    pub kernel: String,
    /// The CPU's matrix-arithmetic features ([`CpuFeatures::names`]).
    pub cpu: String,
}

/// Analytic forward FLOPs, as `torch_dt_bench.py::fwd_flops`.
pub fn forward_flops(cfg: &ModelConfig, rows: usize) -> f64 {
    let (h, l, t, k) = (
        cfg.hidden as f64,
        cfg.layers as f64,
        cfg.seq_len() as f64,
        cfg.context as f64,
    );
    let per_tok = 2.0 * h * 3.0 * h + 2.0 * h * h + 2.0 * h * 4.0 * h * 2.0;
    let attn = 2.0 * t * t * h * 2.0;
    let emb =
        2.0 * k * h * (1 + cfg.state_dim + cfg.act_dim) as f64 + 2.0 * k * h * cfg.act_dim as f64;
    rows as f64 * (l * (t * per_tok + attn) + emb)
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// How many steps are run untimed, then timed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Timing {
    /// Untimed steps first.
    pub warmup: usize,
    /// Timed steps after them.
    pub reps: usize,
}

/// Times `t.reps` training steps on `kernel` after `t.warmup` untimed ones.
pub fn bench_train(cfg: &ModelConfig, kernel: Kernel, rows: usize, t: Timing) -> BenchRecord {
    let Timing { warmup, reps } = t;
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let mut model = DecisionTransformer::<f32>::new(cfg.clone(), &mut rng)
        .expect("valid bench config")
        .with_kernel(kernel);
    let batch = synthetic_batch(cfg, rows, rows / 10, &mut rng);
    let mut ws = Workspace::new(cfg, rows);
    let mut grads = vec![0.0f32; model.params.len()];
    let opt_cfg = AdamWConfig::default();
    let mut opt = AdamW::new(model.params.len());
    let mut times = Vec::new();
    for step in 0..(warmup + reps) as u64 {
        let t0 = Instant::now();
        let mode = Mode::Train { seed: 0, step };
        model
            .forward(&mut ws, &batch, mode)
            .expect("bench batch fits");
        model.loss(&mut ws, &batch);
        grads.fill(0.0);
        model.backward(&mut ws, &batch, &mut grads, mode);
        clip_grad_norm(&mut grads, opt_cfg.grad_clip);
        opt.step(&opt_cfg, &mut model.params, &grads, opt_cfg.lr_at(step));
        if step as usize >= warmup {
            times.push(t0.elapsed().as_secs_f64());
        }
    }
    record(
        cfg,
        kernel,
        rows,
        "train",
        3.0 * forward_flops(cfg, rows),
        times,
    )
}

/// Times `reps` eval-mode forward passes over `rows` contexts, as [`crate::Policy::act`] runs them
/// ([`DecisionTransformer::forward_last`]). GFLOP/s still uses the full-forward count of the
/// reference, so it is an effective rate.
pub fn bench_infer(cfg: &ModelConfig, kernel: Kernel, rows: usize, t: Timing) -> BenchRecord {
    let Timing { warmup, reps } = t;
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let model = DecisionTransformer::<f32>::new(cfg.clone(), &mut rng)
        .expect("valid bench config")
        .with_kernel(kernel);
    let batch = synthetic_batch(cfg, rows, 0, &mut rng);
    let mut ws = Workspace::new(cfg, rows);
    let mut times = Vec::new();
    for i in 0..warmup + reps {
        let t0 = Instant::now();
        model
            .forward_last(&mut ws, &batch)
            .expect("bench batch fits");
        if i >= warmup {
            times.push(t0.elapsed().as_secs_f64());
        }
    }
    record(cfg, kernel, rows, "infer", forward_flops(cfg, rows), times)
}

fn record(
    cfg: &ModelConfig,
    kernel: Kernel,
    rows: usize,
    kind: &str,
    flops: f64,
    times: Vec<f64>,
) -> BenchRecord {
    let min = times.iter().copied().fold(f64::INFINITY, f64::min);
    let med = median(times);
    BenchRecord {
        method: cfg.prompt.method().id().into(),
        batch: rows,
        prompt_len: cfg.prompt.prompt_len(),
        kind: kind.into(),
        threads: rayon::current_num_threads(),
        ms_per_step: med * 1e3,
        ms_min: min * 1e3,
        tokens_per_sec: (rows * cfg.seq_len()) as f64 / med,
        gflops: flops / med / 1e9,
        precision: kernel.precision().name().into(),
        kernel: kernel.name().into(),
        cpu: CpuFeatures::detect().names(),
    }
}

/// The full suite on a dedicated rayon pool of `threads` threads (0 = all cores): training at
/// batch 560 and 16 and inference over 100 contexts, for `dt` and `task-learned-dt` (L = 15),
/// once per precision on the kernel it resolves to.
pub fn bench_suite(threads: usize, precisions: &[Precision]) -> Vec<BenchRecord> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("rayon pool");
    pool.install(|| {
        let base = ModelConfig::new(20, 6, 1);
        let mut out = Vec::new();
        for &precision in precisions {
            let kernel = precision.resolve();
            for prompt in [PromptKind::Dt, PromptKind::TaskLearnedDt { tokens: 5 }] {
                let cfg = base.clone().prompt(prompt);
                let t = |warmup, reps| Timing { warmup, reps };
                out.push(bench_train(&cfg, kernel, 560, t(2, 7)));
                out.push(bench_train(&cfg, kernel, 16, t(3, 20)));
                out.push(bench_infer(&cfg, kernel, 100, t(5, 50)));
            }
        }
        out
    })
}

//! Random batches shaped like `torch_dt_bench.py::make_batch`, for benchmarks and tests.

use crate::batch::{Batch, PromptBatch};
use crate::config::ModelConfig;
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};

/// `rows` segments: N(0,1) states and rtg, U(−1,1) actions, consecutive timesteps from
/// U{0..180}, task parameter U(0,3); the first `pad_rows` rows are left-padded by 1..K−1 steps
/// (actions −10, timesteps 0, mask 0, as kzl `get_batch`). Trajectory prompts get one padded
/// leading step in the padded rows.
pub fn synthetic_batch(
    cfg: &ModelConfig,
    rows: usize,
    pad_rows: usize,
    rng: &mut impl Rng,
) -> Batch<f32> {
    let (k, s, a) = (cfg.context, cfg.state_dim, cfg.act_dim);
    let normal = |n: usize, rng: &mut dyn rand::RngCore| {
        (0..n)
            .map(|_| StandardNormal.sample(rng))
            .collect::<Vec<f32>>()
    };
    let mut b = Batch {
        rows,
        states: normal(rows * k * s, rng),
        actions: (0..rows * k * a)
            .map(|_| rng.random_range(-1.0..1.0))
            .collect(),
        rtg: normal(rows * k, rng),
        timesteps: Vec::with_capacity(rows * k),
        mask: vec![1.0; rows * k],
        task: if cfg.prompt.uses_task_param() {
            (0..rows * cfg.task_dim)
                .map(|_| rng.random_range(0.0..3.0))
                .collect()
        } else {
            Vec::new()
        },
        prompt: None,
    };
    let max_t = cfg.max_ep_len.saturating_sub(k).clamp(1, 180);
    for _ in 0..rows {
        let t0 = rng.random_range(0..max_t);
        b.timesteps.extend(t0..t0 + k);
    }
    for r in 0..pad_rows.min(rows) {
        let pad = if k > 1 { rng.random_range(1..k) } else { 0 };
        for i in r * k..r * k + pad {
            b.mask[i] = 0.0;
            b.timesteps[i] = 0;
            b.actions[i * a..(i + 1) * a].fill(-10.0);
        }
    }
    let tp = cfg.prompt.prompt_steps();
    if tp > 0 {
        let mut p = PromptBatch {
            steps: tp,
            states: normal(rows * tp * s, rng),
            actions: (0..rows * tp * a)
                .map(|_| rng.random_range(-1.0..1.0))
                .collect(),
            rtg: normal(rows * tp, rng),
            timesteps: (0..rows)
                .flat_map(|_| (0..tp).map(|i| (150 + i).min(cfg.max_ep_len - 1)))
                .collect(),
            mask: vec![1.0; rows * tp],
        };
        for r in 0..pad_rows.min(rows) {
            p.mask[r * tp] = 0.0;
            p.timesteps[r * tp] = 0;
        }
        b.prompt = Some(p);
    }
    b
}

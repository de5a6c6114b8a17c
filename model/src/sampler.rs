//! Training batch sampler (kzl `experiment.py::get_batch`, prompt-dt `get_prompt_batch`).
//!
//! Per gradient step, for every training task in order, `batch_per_task` segments: trajectory
//! chosen with probability ∝ its length, start uniform over `0..len`, `K` steps (shorter near the
//! end), left-padded with states 0 *before* normalisation (so pads become −mean/std), actions −10,
//! RTG 0, timesteps 0, mask 0. RTG = suffix sums / `rtg_scale`; timesteps clipped to
//! `max_ep_len − 1`. The RNG of step `s` is derived from `(seed, s)`, so resuming needs no state.

use crate::batch::{Batch, PromptBatch};
use crate::config::ModelConfig;
use crate::data::{StateStats, TaskData, Trajectory};
use crate::error::{ModelError, Result};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// kzl DT: padded actions are −10 in training batches.
pub const TRAIN_PAD_ACTION: f32 = -10.0;

/// Normalisation and scaling applied to every segment.
#[derive(Clone, Copy, Debug)]
pub struct SegmentSpec<'a> {
    /// State statistics.
    pub stats: &'a StateStats,
    /// RTG divisor (kzl MuJoCo 1000; cheetah_vel 500).
    pub rtg_scale: f32,
    /// Timestep clip bound.
    pub max_ep_len: usize,
}

/// Destination of one left-padded segment of `len` steps.
struct SegmentOut<'a> {
    states: &'a mut [f32],
    actions: &'a mut [f32],
    rtg: &'a mut [f32],
    timesteps: &'a mut [usize],
    mask: &'a mut [f32],
}

/// Writes steps `start..start+n` of `tr` (with precomputed returns-to-go `rtg`) right-aligned in
/// `out` (whose length is the padded length), padding on the left as kzl `get_batch`.
fn write_segment(
    out: SegmentOut<'_>,
    tr: &Trajectory,
    rtg: &[f32],
    start: usize,
    n: usize,
    spec: &SegmentSpec<'_>,
) {
    let len = out.mask.len();
    let (s, a) = (spec.stats.mean.len(), tr.actions.len() / tr.len().max(1));
    let pad = len - n;
    let zeros = vec![0.0f32; s];
    for i in 0..len {
        let st = &mut out.states[i * s..(i + 1) * s];
        if i < pad {
            spec.stats.normalize(&zeros, st);
            out.actions[i * a..(i + 1) * a].fill(TRAIN_PAD_ACTION);
            out.rtg[i] = 0.0;
            out.timesteps[i] = 0;
            out.mask[i] = 0.0;
        } else {
            let t = start + i - pad;
            spec.stats
                .normalize(&tr.observations[t * s..(t + 1) * s], st);
            out.actions[i * a..(i + 1) * a].copy_from_slice(&tr.actions[t * a..(t + 1) * a]);
            out.rtg[i] = rtg[t] / spec.rtg_scale;
            out.timesteps[i] = t.min(spec.max_ep_len - 1);
            out.mask[i] = 1.0;
        }
    }
}

/// A Prompt-DT prompt for one row: `episodes × steps` steps, normalised and scaled, each episode
/// cropped from the end of a uniformly chosen prompt trajectory (prompt-dt `get_prompt`:
/// `si = max(0, len − steps − 1)`, i.e. the final step is not included).
pub fn sample_trajectory_prompt(
    task: &TaskData,
    episodes: usize,
    steps: usize,
    spec: &SegmentSpec<'_>,
    rng: &mut impl Rng,
) -> Result<PromptBatch<f32>> {
    if task.prompts.is_empty() {
        return Err(ModelError::NoData(format!(
            "task {} has no prompt trajectories (trajectory-dt needs them)",
            task.index
        )));
    }
    let (s, a, tp) = (
        spec.stats.mean.len(),
        task.prompts[0].actions.len() / task.prompts[0].len().max(1),
        episodes * steps,
    );
    let mut p = PromptBatch {
        steps: tp,
        states: vec![0.0; tp * s],
        actions: vec![0.0; tp * a],
        rtg: vec![0.0; tp],
        timesteps: vec![0; tp],
        mask: vec![0.0; tp],
    };
    for e in 0..episodes {
        let tr = &task.prompts[rng.random_range(0..task.prompts.len())];
        let start = tr.len().saturating_sub(steps + 1);
        let n = steps.min(tr.len() - start);
        let r = e * steps..(e + 1) * steps;
        let out = SegmentOut {
            states: &mut p.states[r.start * s..r.end * s],
            actions: &mut p.actions[r.start * a..r.end * a],
            rtg: &mut p.rtg[r.clone()],
            timesteps: &mut p.timesteps[r.clone()],
            mask: &mut p.mask[r],
        };
        write_segment(out, tr, &tr.returns_to_go(), start, n, spec);
    }
    Ok(p)
}

/// Samples training batches from borrowed tasks.
pub struct BatchSampler<'a> {
    tasks: &'a [TaskData],
    rtg: Vec<Vec<Vec<f32>>>,
    cum_len: Vec<Vec<usize>>,
    cfg: ModelConfig,
    spec: SegmentSpec<'a>,
    batch_per_task: usize,
}

impl<'a> BatchSampler<'a> {
    /// Sampler over `tasks`; fails if a task has no non-empty trajectory.
    pub fn new(
        tasks: &'a [TaskData],
        cfg: &ModelConfig,
        spec: SegmentSpec<'a>,
        batch_per_task: usize,
    ) -> Result<Self> {
        if tasks.is_empty() {
            return Err(ModelError::NoData("no training tasks".into()));
        }
        let mut cum_len = Vec::new();
        for t in tasks {
            let mut acc = 0;
            cum_len.push(
                t.trajectories
                    .iter()
                    .map(|tr| {
                        acc += tr.len();
                        acc
                    })
                    .collect::<Vec<_>>(),
            );
            if acc == 0 {
                return Err(ModelError::NoData(format!("task {} has no steps", t.index)));
            }
        }
        let rtg = tasks
            .iter()
            .map(|t| {
                t.trajectories
                    .iter()
                    .map(Trajectory::returns_to_go)
                    .collect()
            })
            .collect();
        Ok(Self {
            tasks,
            rtg,
            cum_len,
            cfg: cfg.clone(),
            spec,
            batch_per_task,
        })
    }

    /// Rows per batch: `batch_per_task × tasks` (16 × 35 = 560 in the paper).
    pub fn rows(&self) -> usize {
        self.batch_per_task * self.tasks.len()
    }

    /// The batch of global step `step` of a run seeded `seed` (deterministic in both).
    pub fn sample(&self, seed: u64, step: u64) -> Result<Batch<f32>> {
        let mut seed_bytes = [0u8; 32];
        seed_bytes[..8].copy_from_slice(&seed.to_le_bytes());
        seed_bytes[8..16].copy_from_slice(&step.to_le_bytes());
        seed_bytes[16..24].copy_from_slice(b"sampler\0");
        let mut rng = ChaCha8Rng::from_seed(seed_bytes);
        let (k, s, a, c) = (
            self.cfg.context,
            self.cfg.state_dim,
            self.cfg.act_dim,
            self.cfg.task_dim,
        );
        let rows = self.rows();
        let use_task = self.cfg.prompt.uses_task_param();
        let mut b = Batch::zeroed(&self.cfg, rows);
        let mut prompts = Vec::new();
        for (ti, task) in self.tasks.iter().enumerate() {
            let cum = &self.cum_len[ti];
            let total = *cum.last().expect("checked non-empty");
            for j in 0..self.batch_per_task {
                let r = ti * self.batch_per_task + j;
                let pick = rng.random_range(0..total);
                let tr_i = cum.partition_point(|&c| c <= pick);
                let tr = &task.trajectories[tr_i];
                let start = rng.random_range(0..tr.len());
                let n = k.min(tr.len() - start);
                let out = SegmentOut {
                    states: &mut b.states[r * k * s..(r + 1) * k * s],
                    actions: &mut b.actions[r * k * a..(r + 1) * k * a],
                    rtg: &mut b.rtg[r * k..(r + 1) * k],
                    timesteps: &mut b.timesteps[r * k..(r + 1) * k],
                    mask: &mut b.mask[r * k..(r + 1) * k],
                };
                write_segment(out, tr, &self.rtg[ti][tr_i], start, n, &self.spec);
                if use_task {
                    b.task[r * c..(r + 1) * c].copy_from_slice(&task.param);
                }
                if let crate::config::PromptKind::TrajectoryDt { episodes, steps } = self.cfg.prompt
                {
                    prompts.push(sample_trajectory_prompt(
                        task, episodes, steps, &self.spec, &mut rng,
                    )?);
                }
            }
        }
        if !prompts.is_empty() {
            b.prompt = Some(concat_prompts(prompts));
        }
        Ok(b)
    }
}

/// Stacks per-row prompts into one `[rows × Tp …]` prompt batch.
pub fn concat_prompts(rows: Vec<PromptBatch<f32>>) -> PromptBatch<f32> {
    let steps = rows.first().map_or(0, |p| p.steps);
    let mut out = PromptBatch {
        steps,
        states: Vec::new(),
        actions: Vec::new(),
        rtg: Vec::new(),
        timesteps: Vec::new(),
        mask: Vec::new(),
    };
    for p in rows {
        out.states.extend(p.states);
        out.actions.extend(p.actions);
        out.rtg.extend(p.rtg);
        out.timesteps.extend(p.timesteps);
        out.mask.extend(p.mask);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn task(len: usize) -> TaskData {
        let tr = Trajectory {
            observations: (0..len).map(|t| t as f32).collect(),
            actions: (0..len).map(|t| t as f32 * 0.01).collect(),
            rewards: vec![1.0; len],
        };
        TaskData {
            index: 3,
            param: vec![0.5],
            trajectories: vec![tr.clone()],
            prompts: vec![tr],
        }
    }

    #[test]
    fn segments_are_left_padded_like_kzl_get_batch() {
        let tasks = vec![task(5)];
        let stats = StateStats {
            mean: vec![1.0],
            std: vec![2.0],
        };
        let cfg = ModelConfig::new(1, 1, 1)
            .context(4)
            .prompt(crate::config::PromptKind::TaskDt);
        let spec = SegmentSpec {
            stats: &stats,
            rtg_scale: 10.0,
            max_ep_len: 3,
        };
        let sampler = BatchSampler::new(&tasks, &cfg, spec, 64).unwrap();
        let b = sampler.sample(1, 0).unwrap();
        let mut saw_pad = false;
        for r in 0..64 {
            let m = &b.mask[r * 4..(r + 1) * 4];
            let n = m.iter().filter(|&&v| v > 0.0).count();
            assert!(
                m[..4 - n].iter().all(|&v| v == 0.0),
                "padding is on the left"
            );
            for i in 0..4 - n {
                saw_pad = true;
                assert_eq!(b.states[r * 4 + i], -0.5, "pad state = (0 − mean)/std");
                assert_eq!(b.actions[r * 4 + i], -10.0);
            }
            let start = (b.states[r * 4 + 4 - n] * 2.0 + 1.0).round() as usize;
            for i in 4 - n..4 {
                let t = start + i - (4 - n);
                assert_eq!(
                    b.rtg[r * 4 + i],
                    (5 - t) as f32 / 10.0,
                    "rtg = suffix sum / scale"
                );
                assert_eq!(
                    b.timesteps[r * 4 + i],
                    t.min(2),
                    "timesteps clipped to max_ep_len − 1"
                );
            }
            assert_eq!(b.task[r], 0.5);
        }
        assert!(saw_pad);
        assert_eq!(
            b,
            sampler.sample(1, 0).unwrap(),
            "deterministic in (seed, step)"
        );
        assert_ne!(b, sampler.sample(1, 1).unwrap());
    }

    #[test]
    fn trajectory_prompt_is_cropped_from_the_end() {
        let t = task(10);
        let stats = StateStats {
            mean: vec![0.0],
            std: vec![1.0],
        };
        let spec = SegmentSpec {
            stats: &stats,
            rtg_scale: 1.0,
            max_ep_len: 1000,
        };
        let p =
            sample_trajectory_prompt(&t, 1, 5, &spec, &mut ChaCha8Rng::seed_from_u64(0)).unwrap();
        assert_eq!(p.timesteps, vec![4, 5, 6, 7, 8]);
        assert_eq!(p.rtg, vec![6.0, 5.0, 4.0, 3.0, 2.0]);
        assert_eq!(p.mask, vec![1.0; 5]);
    }
}

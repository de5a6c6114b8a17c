//! Plain in-memory offline data, independent of any other workspace crate.

use serde::{Deserialize, Serialize};

/// One episode: `T` steps of observations, actions and rewards (row-major).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Trajectory {
    /// `[T × S]` raw observations.
    pub observations: Vec<f32>,
    /// `[T × A]` actions.
    pub actions: Vec<f32>,
    /// `[T]` rewards.
    pub rewards: Vec<f32>,
}

impl Trajectory {
    /// Number of steps `T`.
    pub fn len(&self) -> usize {
        self.rewards.len()
    }

    /// Whether the episode has no steps.
    pub fn is_empty(&self) -> bool {
        self.rewards.is_empty()
    }

    /// Undiscounted suffix sums `rtg[t] = Σ_{u ≥ t} r_u` (kzl `discount_cumsum` with γ = 1),
    /// accumulated in `f64`.
    pub fn returns_to_go(&self) -> Vec<f32> {
        let mut acc = 0.0f64;
        let mut out = vec![0.0f32; self.len()];
        for (o, &r) in out.iter_mut().zip(&self.rewards).rev() {
            acc += r as f64;
            *o = acc as f32;
        }
        out
    }
}

/// One task of a multi-task offline dataset.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TaskData {
    /// Task index in the benchmark (e.g. 0..40 for Cheetah-Velocity).
    pub index: usize,
    /// Task parameter `c` (raw, un-normalised; Cheetah-Velocity: the target velocity).
    pub param: Vec<f32>,
    /// Training trajectories.
    pub trajectories: Vec<Trajectory>,
    /// Prompt set for trajectory-dt (the author keeps 5 per task).
    pub prompts: Vec<Trajectory>,
}

/// Observation normalisation statistics.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StateStats {
    /// Per-dimension mean.
    pub mean: Vec<f32>,
    /// Per-dimension standard deviation plus 1e-6 (kzl `experiment.py`).
    pub std: Vec<f32>,
}

impl StateStats {
    /// Mean and population std (+1e-6) over every observation of every trajectory of `tasks`
    /// (the references pass train *and* test tasks: `average_state_mean: true`).
    pub fn from_tasks<'a>(tasks: impl IntoIterator<Item = &'a TaskData>, state_dim: usize) -> Self {
        let mut sum = vec![0.0f64; state_dim];
        let mut sq = vec![0.0f64; state_dim];
        let mut n = 0usize;
        for t in tasks {
            for tr in &t.trajectories {
                for row in tr.observations.chunks_exact(state_dim) {
                    for (j, &v) in row.iter().enumerate() {
                        sum[j] += v as f64;
                        sq[j] += (v as f64) * (v as f64);
                    }
                    n += 1;
                }
            }
        }
        let n = n.max(1) as f64;
        let mean: Vec<f64> = sum.iter().map(|s| s / n).collect();
        let std = sq
            .iter()
            .zip(&mean)
            .map(|(q, m)| ((q / n - m * m).max(0.0).sqrt() + 1e-6) as f32)
            .collect();
        Self {
            mean: mean.into_iter().map(|m| m as f32).collect(),
            std,
        }
    }

    /// Normalises one observation: `(s − mean)/std`.
    pub fn normalize(&self, obs: &[f32], out: &mut [f32]) {
        for ((o, &s), (&m, &sd)) in out.iter_mut().zip(obs).zip(self.mean.iter().zip(&self.std)) {
            *o = (s - m) / sd;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn returns_to_go_are_suffix_sums() {
        let t = Trajectory {
            observations: vec![0.0; 3],
            actions: vec![0.0; 3],
            rewards: vec![1.0, 2.0, 3.0],
        };
        assert_eq!(t.returns_to_go(), vec![6.0, 5.0, 3.0]);
    }

    #[test]
    fn stats_are_mean_and_std_plus_epsilon() {
        let tr = Trajectory {
            observations: vec![1.0, 10.0, 3.0, 10.0],
            actions: vec![0.0; 2],
            rewards: vec![0.0; 2],
        };
        let task = TaskData {
            index: 0,
            param: vec![],
            trajectories: vec![tr],
            prompts: vec![],
        };
        let s = StateStats::from_tasks([&task], 2);
        assert_eq!(s.mean, vec![2.0, 10.0]);
        assert!((s.std[0] - 1.000001).abs() < 1e-6 && (s.std[1] - 1e-6).abs() < 1e-9);
    }
}

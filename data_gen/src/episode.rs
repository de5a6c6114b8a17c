//! Episodes and their D4RL-style concatenation.

use std::path::Path;

use crate::DataError;
use crate::npz::{Array, ArrayData};

/// One recorded episode: `observations[t]` is seen, `actions[t]` taken, `rewards[t]` received.
/// `Default` is the empty episode a rollout starts filling.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Episode {
    /// `T × obs_dim`, row-major.
    pub observations: Vec<f32>,
    /// `T × act_dim`, row-major.
    pub actions: Vec<f32>,
    /// `T`.
    pub rewards: Vec<f32>,
    /// The task terminated the episode at its last step (otherwise it timed out).
    pub terminated: bool,
    /// The task's success test held at some step.
    pub success: bool,
}

impl Episode {
    /// Number of steps.
    pub fn len(&self) -> usize {
        self.rewards.len()
    }

    /// Whether the episode has no steps.
    pub fn is_empty(&self) -> bool {
        self.rewards.is_empty()
    }

    /// Undiscounted return.
    pub fn ret(&self) -> f32 {
        self.rewards.iter().sum()
    }
}

/// A task's episodes laid end to end, as D4RL stores them: an episode ends where
/// `terminals | timeouts` is set.
#[derive(Debug, Clone, PartialEq)]
pub struct TaskArrays {
    /// Observation length S.
    pub obs_dim: usize,
    /// Action length A.
    pub act_dim: usize,
    /// `N × S`.
    pub observations: Vec<f32>,
    /// `N × A`.
    pub actions: Vec<f32>,
    /// `N`.
    pub rewards: Vec<f32>,
    /// `N`: the task ended the episode here.
    pub terminals: Vec<bool>,
    /// `N`: the time limit ended the episode here.
    pub timeouts: Vec<bool>,
}

const NAMES: [&str; 5] = [
    "observations",
    "actions",
    "rewards",
    "terminals",
    "timeouts",
];

impl TaskArrays {
    /// Concatenates episodes.
    pub fn from_episodes(episodes: &[Episode], obs_dim: usize, act_dim: usize) -> Self {
        let mut out = Self {
            obs_dim,
            act_dim,
            observations: Vec::new(),
            actions: Vec::new(),
            rewards: Vec::new(),
            terminals: Vec::new(),
            timeouts: Vec::new(),
        };
        for ep in episodes {
            let n = ep.len();
            out.observations.extend_from_slice(&ep.observations);
            out.actions.extend_from_slice(&ep.actions);
            out.rewards.extend_from_slice(&ep.rewards);
            out.terminals
                .extend((0..n).map(|t| ep.terminated && t + 1 == n));
            out.timeouts
                .extend((0..n).map(|t| !ep.terminated && t + 1 == n));
        }
        out
    }

    /// Number of transitions N.
    pub fn len(&self) -> usize {
        self.rewards.len()
    }

    /// Whether there are no transitions.
    pub fn is_empty(&self) -> bool {
        self.rewards.is_empty()
    }

    /// Splits back into episodes (success is not stored, so it reads as false).
    pub fn episodes(&self) -> Vec<Episode> {
        let (s, a) = (self.obs_dim, self.act_dim);
        let mut out = Vec::new();
        let mut start = 0;
        for t in 0..self.len() {
            if self.terminals[t] || self.timeouts[t] {
                out.push(Episode {
                    observations: self.observations[start * s..(t + 1) * s].to_vec(),
                    actions: self.actions[start * a..(t + 1) * a].to_vec(),
                    rewards: self.rewards[start..=t].to_vec(),
                    terminated: self.terminals[t],
                    success: false,
                });
                start = t + 1;
            }
        }
        out
    }

    /// The arrays under their D4RL names.
    pub fn to_arrays(&self) -> Vec<Array> {
        let n = self.len() as u64;
        let f = |name: &str, shape: Vec<u64>, v: &[f32]| Array {
            name: name.into(),
            shape,
            data: ArrayData::F32(v.to_vec()),
        };
        let b = |name: &str, v: &[bool]| Array {
            name: name.into(),
            shape: vec![n],
            data: ArrayData::Bool(v.to_vec()),
        };
        vec![
            f(NAMES[0], vec![n, self.obs_dim as u64], &self.observations),
            f(NAMES[1], vec![n, self.act_dim as u64], &self.actions),
            f(NAMES[2], vec![n], &self.rewards),
            b(NAMES[3], &self.terminals),
            b(NAMES[4], &self.timeouts),
        ]
    }

    /// Rebuilds from decoded arrays, checking names, dtypes and shapes against the expected
    /// dimensions, and that the data ends on an episode boundary.
    pub fn from_arrays(
        arrays: Vec<Array>,
        obs_dim: usize,
        act_dim: usize,
        path: &Path,
    ) -> Result<Self, DataError> {
        let mut slots: [Option<Array>; 5] = Default::default();
        for array in arrays {
            if let Some(i) = NAMES.iter().position(|n| *n == array.name) {
                slots[i] = Some(array);
            }
        }
        let mut taken = Vec::with_capacity(5);
        for (slot, name) in slots.into_iter().zip(NAMES) {
            taken.push(
                slot.ok_or_else(|| DataError::malformed(path, format!("missing array '{name}'")))?,
            );
        }
        let n = taken[2].shape.first().copied().unwrap_or(0);
        let expect = [
            vec![n, obs_dim as u64],
            vec![n, act_dim as u64],
            vec![n],
            vec![n],
            vec![n],
        ];
        for (array, shape) in taken.iter().zip(&expect) {
            if &array.shape != shape {
                return Err(DataError::malformed(
                    path,
                    format!(
                        "array '{}' has shape {:?}, expected {:?}",
                        array.name, array.shape, shape
                    ),
                ));
            }
        }
        let mut it = taken.into_iter().map(|a| (a.name, a.data));
        let mut next_f32 = || match it.next() {
            Some((_, ArrayData::F32(v))) => Ok(v),
            Some((name, _)) => Err(DataError::malformed(
                path,
                format!("array '{name}' must be float32"),
            )),
            None => unreachable!("five arrays were checked above"),
        };
        let (observations, actions, rewards) = (next_f32()?, next_f32()?, next_f32()?);
        let mut next_bool = || match it.next() {
            Some((_, ArrayData::Bool(v))) => Ok(v),
            Some((name, _)) => Err(DataError::malformed(
                path,
                format!("array '{name}' must be bool"),
            )),
            None => unreachable!("five arrays were checked above"),
        };
        let (terminals, timeouts) = (next_bool()?, next_bool()?);
        let out = Self {
            obs_dim,
            act_dim,
            observations,
            actions,
            rewards,
            terminals,
            timeouts,
        };
        if let Some(t) = out
            .observations
            .iter()
            .chain(&out.actions)
            .chain(&out.rewards)
            .position(|x| !x.is_finite())
        {
            return Err(DataError::malformed(
                path,
                format!("non-finite value at flat element {t}"),
            ));
        }
        let ends = out.is_empty() || out.terminals[out.len() - 1] || out.timeouts[out.len() - 1];
        if !ends {
            return Err(DataError::malformed(
                path,
                "the last transition ends no episode (truncated file?)",
            ));
        }
        Ok(out)
    }
}

//! When an episode ends besides its time limit: at the first success, or never early. A
//! wrapper, as [`crate::time_limit`] is, so tasks only report success and never decide it.

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::{Env, EnvError, Privileged, Scene, Step};

/// The episode-end rule of a problem's environments.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum EpisodeEnd {
    /// `terminated` at the first step whose success test holds, else truncated at the time
    /// limit. The minimalist-prompt author's Meta-World copy does this in
    /// `SawyerXYZEnv.step` ("done at the first success"; mengsong16/prompt_dt,
    /// `envs/metaworld/metaworld/envs/mujoco/sawyer_xyz/sawyer_xyz_env.py`), and data
    /// generation, random-return episodes and evaluation all share it.
    Success,
    /// Only the time limit (or the task's own termination, such as the ant falling) ends an
    /// episode; success is counted at any step (upstream Meta-World v2, D4RL).
    TimeLimit,
}

impl EpisodeEnd {
    /// Every rule, in the order `--help` lists them.
    pub const ALL: [EpisodeEnd; 2] = [EpisodeEnd::Success, EpisodeEnd::TimeLimit];

    /// The rule's name on the command line and in manifests.
    pub fn id(self) -> &'static str {
        match self {
            EpisodeEnd::Success => "success",
            EpisodeEnd::TimeLimit => "time-limit",
        }
    }
}

impl fmt::Display for EpisodeEnd {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.id())
    }
}

impl FromStr for EpisodeEnd {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::ALL
            .into_iter()
            .find(|e| e.id() == s)
            .ok_or_else(|| format!("unknown episode end '{s}' (known: success, time-limit)"))
    }
}

/// Sets `terminated` at the first step whose success test holds.
pub struct EndAtSuccess<E> {
    inner: E,
}

impl<E: Env> EndAtSuccess<E> {
    /// Wraps `inner`.
    pub fn new(inner: E) -> Self {
        Self { inner }
    }
}

impl<E: Env> Env for EndAtSuccess<E> {
    fn obs_dim(&self) -> usize {
        self.inner.obs_dim()
    }

    fn act_dim(&self) -> usize {
        self.inner.act_dim()
    }

    fn reset(&mut self, seed: u64) -> Vec<f32> {
        self.inner.reset(seed)
    }

    fn step(&mut self, action: &[f32]) -> Result<Step, EnvError> {
        let mut step = self.inner.step(action)?;
        step.terminated |= step.success;
        Ok(step)
    }

    fn privileged(&self) -> Privileged {
        self.inner.privileged()
    }

    fn scene(&self) -> Scene {
        self.inner.scene()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Succeeds at steps 3 and 4 (1-based), never terminates by itself.
    struct Counter(usize);

    impl Env for Counter {
        fn obs_dim(&self) -> usize {
            1
        }

        fn act_dim(&self) -> usize {
            1
        }

        fn reset(&mut self, _seed: u64) -> Vec<f32> {
            self.0 = 0;
            vec![0.0]
        }

        fn step(&mut self, _action: &[f32]) -> Result<Step, EnvError> {
            self.0 += 1;
            Ok(Step {
                obs: vec![self.0 as f32],
                reward: 1.0,
                terminated: false,
                truncated: false,
                success: (3..=4).contains(&self.0),
                fault: None,
            })
        }

        fn privileged(&self) -> Privileged {
            Privileged {
                qpos: Vec::new(),
                qvel: Vec::new(),
                goal: Vec::new(),
            }
        }

        fn scene(&self) -> Scene {
            Scene::default()
        }
    }

    #[test]
    fn the_first_success_terminates_and_names_round_trip() {
        let mut env = EndAtSuccess::new(Counter(0));
        env.reset(0);
        let ends: Vec<bool> = (0..3)
            .map(|_| env.step(&[0.0]).unwrap().terminated)
            .collect();
        assert_eq!(ends, [false, false, true]);
        for end in EpisodeEnd::ALL {
            assert_eq!(end.id().parse::<EpisodeEnd>().unwrap(), end);
        }
        let err = "never".parse::<EpisodeEnd>().unwrap_err();
        assert!(
            err.contains("'never'") && err.contains("time-limit"),
            "{err}"
        );
    }
}

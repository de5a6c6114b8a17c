//! Many environments stepped together on all cores.

use rayon::prelude::*;

use crate::{Env, EnvError, Step};

/// A batch of independent environments. Each env's trajectory depends only on its own seed
/// and actions, so results are identical for any number of threads.
pub struct VecEnv {
    envs: Vec<Box<dyn Env>>,
    act_dim: usize,
}

impl VecEnv {
    /// Wraps a non-empty list of environments with equal action lengths.
    pub fn new(envs: Vec<Box<dyn Env>>) -> Self {
        let act_dim = envs.first().map(|e| e.act_dim()).unwrap_or(0);
        assert!(
            envs.iter().all(|e| e.act_dim() == act_dim),
            "VecEnv: environments disagree on the action length"
        );
        Self { envs, act_dim }
    }

    /// Number of environments.
    pub fn len(&self) -> usize {
        self.envs.len()
    }

    /// Whether the batch is empty.
    pub fn is_empty(&self) -> bool {
        self.envs.is_empty()
    }

    /// The environments, for privileged access.
    pub fn envs(&self) -> &[Box<dyn Env>] {
        &self.envs
    }

    /// Resets env i with `seeds[i]`, in parallel.
    pub fn reset(&mut self, seeds: &[u64]) -> Vec<Vec<f32>> {
        assert_eq!(
            seeds.len(),
            self.envs.len(),
            "VecEnv::reset: one seed per env"
        );
        self.envs
            .par_iter_mut()
            .zip(seeds.par_iter())
            .map(|(env, &seed)| env.reset(seed))
            .collect()
    }

    /// Resets env `i` alone (after its episode ended).
    pub fn reset_one(&mut self, i: usize, seed: u64) -> Vec<f32> {
        self.envs[i].reset(seed)
    }

    /// Steps env i with `actions[i·A..(i+1)·A]`, in parallel. Envs whose `active[i]` is false
    /// are not stepped and yield `None`.
    pub fn step(
        &mut self,
        actions: &[f32],
        active: &[bool],
    ) -> Vec<Option<Result<Step, EnvError>>> {
        let a = self.act_dim;
        assert_eq!(
            actions.len(),
            a * self.envs.len(),
            "VecEnv::step: one action per env"
        );
        assert_eq!(
            active.len(),
            self.envs.len(),
            "VecEnv::step: one flag per env"
        );
        self.envs
            .par_iter_mut()
            .zip(actions.par_chunks(a.max(1)))
            .zip(active.par_iter())
            .map(|((env, act), &on)| on.then(|| env.step(act)))
            .collect()
    }
}

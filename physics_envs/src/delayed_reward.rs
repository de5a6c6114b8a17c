//! The delayed reward of the original Decision Transformer paper (Chen et al. 2021, the
//! "Delayed (Sparse)" D4RL experiment; the minimalist-prompt paper's "Ablation on sparse
//! rewards" follows it): an episode's whole return is given at its last step and every other
//! reward is zero.
//!
//! [`RewardDelay`] is the running sum both sides use: the [`DelayedReward`] environment wrapper
//! (evaluation, random data) and [`delay_rewards`], which rewrites a dense learner's recorded
//! episodes for a dataset, so both give the same `f32` at the same step.

use crate::{Env, EnvError, Privileged, Scene, Step};

/// The running return of the current episode, released at its last step.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RewardDelay {
    sum: f32,
}

impl RewardDelay {
    /// The delayed reward of a step whose per-step reward is `reward`: zero, or the episode's
    /// return when `last` (the step that ends it), after which the sum starts again.
    pub fn step(&mut self, reward: f32, last: bool) -> f32 {
        self.sum += reward;
        if last {
            std::mem::take(&mut self.sum)
        } else {
            0.0
        }
    }
}

/// Rewrites one whole episode's per-step rewards as delayed rewards.
pub fn delay_rewards(rewards: &mut [f32]) {
    let mut delay = RewardDelay::default();
    let n = rewards.len();
    for (t, r) in rewards.iter_mut().enumerate() {
        *r = delay.step(*r, t + 1 == n);
    }
}

/// An environment whose rewards are delayed: zero until the step that ends the episode
/// (terminated, truncated by the time limit, or a physics fault), which carries the sum of the
/// inner environment's rewards. Wrap it around the time limit so truncation is seen.
pub struct DelayedReward<E> {
    inner: E,
    delay: RewardDelay,
}

impl<E: Env> DelayedReward<E> {
    /// Delays `inner`'s rewards.
    pub fn new(inner: E) -> Self {
        Self {
            inner,
            delay: RewardDelay::default(),
        }
    }
}

impl<E: Env> Env for DelayedReward<E> {
    fn obs_dim(&self) -> usize {
        self.inner.obs_dim()
    }

    fn act_dim(&self) -> usize {
        self.inner.act_dim()
    }

    fn reset(&mut self, seed: u64) -> Vec<f32> {
        self.delay = RewardDelay::default();
        self.inner.reset(seed)
    }

    fn step(&mut self, action: &[f32]) -> Result<Step, EnvError> {
        let mut step = self.inner.step(action)?;
        step.reward = self.delay.step(step.reward, step.done());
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
    use crate::time_limit::TimeLimit;
    use crate::{EnvOptions, Fault, RewardVariant, problem};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Reward 1 + t/4 at step t; terminates at step `end`, or faults there when `fault`.
    struct Scripted {
        t: usize,
        end: usize,
        fault: bool,
    }

    impl Env for Scripted {
        fn obs_dim(&self) -> usize {
            1
        }
        fn act_dim(&self) -> usize {
            1
        }
        fn reset(&mut self, _seed: u64) -> Vec<f32> {
            self.t = 0;
            vec![0.0]
        }
        fn step(&mut self, _action: &[f32]) -> Result<Step, EnvError> {
            let t = self.t;
            self.t += 1;
            let ends = self.t == self.end;
            Ok(Step {
                obs: vec![self.t as f32],
                reward: 1.0 + t as f32 / 4.0,
                terminated: ends && !self.fault,
                truncated: false,
                success: false,
                fault: (ends && self.fault).then_some(Fault::NonFiniteState),
            })
        }
        fn privileged(&self) -> Privileged {
            Privileged {
                qpos: vec![],
                qvel: vec![],
                goal: vec![],
            }
        }

        fn scene(&self) -> Scene {
            Scene::default()
        }
    }

    /// Plays one episode; returns its rewards.
    fn rewards(env: &mut dyn Env, seed: u64) -> Vec<f32> {
        env.reset(seed);
        let mut out = Vec::new();
        loop {
            let step = env.step(&[0.0]).unwrap();
            out.push(step.reward);
            if step.done() {
                return out;
            }
        }
    }

    fn assert_delayed(dense: &[f32], delayed: &[f32]) {
        assert_eq!(dense.len(), delayed.len());
        let (last, rest) = delayed.split_last().unwrap();
        assert!(rest.iter().all(|&r| r == 0.0), "{delayed:?}");
        assert_eq!(*last, dense.iter().sum::<f32>());
        let mut rewritten = dense.to_vec();
        delay_rewards(&mut rewritten);
        assert_eq!(rewritten, delayed);
    }

    #[test]
    fn the_return_arrives_at_the_step_that_ends_the_episode() {
        for (end, fault, limit) in [(5, false, 9), (5, true, 9), (50, false, 9)] {
            let scripted = || TimeLimit::new(Scripted { t: 0, end, fault }, limit);
            let dense = rewards(&mut scripted(), 0);
            assert_eq!(dense.len(), end.min(limit));
            let mut env = DelayedReward::new(scripted());
            let delayed = rewards(&mut env, 0);
            assert_delayed(&dense, &delayed);
            // the sum restarts with every episode
            assert_eq!(rewards(&mut env, 1), delayed);
        }
    }

    #[test]
    fn delayed_locomotion_rewards_sum_to_the_dense_ones() {
        for id in ["cheetah-vel", "ant-dir"] {
            let p = problem(id).unwrap();
            assert!(p.spec().reward_variants.contains(&RewardVariant::Delayed));
            assert_eq!(p.spec().default_reward(), RewardVariant::Dense);
            let play = |variant| {
                let mut env = p
                    .make_env(1, EnvOptions::default().reward(variant))
                    .unwrap();
                let mut rng = ChaCha8Rng::seed_from_u64(3);
                env.reset(7);
                let mut out = Vec::new();
                loop {
                    let a: Vec<f32> = (0..p.spec().act_dim)
                        .map(|_| rng.random_range(-1.0..1.0))
                        .collect();
                    let step = env.step(&a).unwrap();
                    let done = step.done();
                    out.push((step.obs, step.reward));
                    if done {
                        return out;
                    }
                }
            };
            let (dense, delayed) = (play(RewardVariant::Dense), play(RewardVariant::Delayed));
            let obs = |v: &[(Vec<f32>, f32)]| v.iter().map(|s| s.0.clone()).collect::<Vec<_>>();
            let rew = |v: &[(Vec<f32>, f32)]| v.iter().map(|s| s.1).collect::<Vec<_>>();
            assert_eq!(obs(&dense), obs(&delayed), "{id}");
            assert_delayed(&rew(&dense), &rew(&delayed));
        }
        assert!(
            problem("maze2d")
                .unwrap()
                .make_env(0, EnvOptions::default().reward(RewardVariant::Delayed))
                .is_err()
        );
    }
}

//! Fixed-capacity ring buffer of transitions with uniform sampling (SB3/CleanRL `ReplayBuffer`).
//!
//! `done` is termination only: a time-limit truncation keeps the true next observation and is
//! stored as not done, so the target still bootstraps (CleanRL `handle_timeout_termination`
//! through `final_observation`; Pardo et al. 2018 "Time Limits in Reinforcement Learning").

use rand::Rng;

/// Transitions in flat row-major arrays, oldest overwritten first.
#[derive(Clone, Debug, PartialEq)]
pub struct ReplayBuffer {
    pub(super) obs_dim: usize,
    pub(super) act_dim: usize,
    pub(super) capacity: usize,
    /// Next slot to write.
    pub(super) head: usize,
    pub(super) len: usize,
    pub(super) obs: Vec<f32>,
    pub(super) next_obs: Vec<f32>,
    pub(super) act: Vec<f32>,
    pub(super) reward: Vec<f32>,
    pub(super) done: Vec<f32>,
}

/// A sampled minibatch, reused across updates.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ReplayBatch {
    /// `[B × obs_dim]`.
    pub obs: Vec<f32>,
    /// `[B × act_dim]`.
    pub act: Vec<f32>,
    /// `[B]`.
    pub reward: Vec<f32>,
    /// `[B × obs_dim]`.
    pub next_obs: Vec<f32>,
    /// `[B]`, 1.0 where the episode terminated (not truncated).
    pub done: Vec<f32>,
}

impl ReplayBuffer {
    /// Empty buffer holding at most `capacity` transitions.
    pub fn new(obs_dim: usize, act_dim: usize, capacity: usize) -> Self {
        assert!(capacity > 0, "replay capacity must be positive");
        Self {
            obs_dim,
            act_dim,
            capacity,
            head: 0,
            len: 0,
            obs: Vec::new(),
            next_obs: Vec::new(),
            act: Vec::new(),
            reward: Vec::new(),
            done: Vec::new(),
        }
    }

    /// Stored transitions.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether nothing is stored yet.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Stores one transition, overwriting the oldest when full.
    pub fn push(&mut self, obs: &[f32], act: &[f32], reward: f32, next_obs: &[f32], done: bool) {
        assert!(
            obs.len() == self.obs_dim && next_obs.len() == self.obs_dim,
            "replay obs shape"
        );
        assert_eq!(act.len(), self.act_dim, "replay action shape");
        let d = if done { 1.0 } else { 0.0 };
        if self.len < self.capacity {
            self.obs.extend_from_slice(obs);
            self.next_obs.extend_from_slice(next_obs);
            self.act.extend_from_slice(act);
            self.reward.push(reward);
            self.done.push(d);
            self.len += 1;
        } else {
            let (o, a, h) = (self.obs_dim, self.act_dim, self.head);
            self.obs[h * o..(h + 1) * o].copy_from_slice(obs);
            self.next_obs[h * o..(h + 1) * o].copy_from_slice(next_obs);
            self.act[h * a..(h + 1) * a].copy_from_slice(act);
            self.reward[h] = reward;
            self.done[h] = d;
        }
        self.head = (self.head + 1) % self.capacity;
    }

    /// Fills `out` with `batch` transitions drawn uniformly with replacement.
    pub fn sample(&self, rng: &mut impl Rng, batch: usize, out: &mut ReplayBatch) {
        assert!(!self.is_empty(), "sampling an empty replay buffer");
        let (o, a) = (self.obs_dim, self.act_dim);
        for v in [&mut out.obs, &mut out.act, &mut out.next_obs] {
            v.clear();
        }
        out.reward.clear();
        out.done.clear();
        for _ in 0..batch {
            let i = rng.random_range(0..self.len);
            out.obs.extend_from_slice(&self.obs[i * o..(i + 1) * o]);
            out.next_obs
                .extend_from_slice(&self.next_obs[i * o..(i + 1) * o]);
            out.act.extend_from_slice(&self.act[i * a..(i + 1) * a]);
            out.reward.push(self.reward[i]);
            out.done.push(self.done[i]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn a_full_buffer_overwrites_the_oldest_transition() {
        let mut buf = ReplayBuffer::new(1, 1, 3);
        for t in 0..5 {
            let x = t as f32;
            buf.push(&[x], &[-x], x, &[x + 1.0], t == 4);
        }
        assert_eq!(buf.len(), 3);
        let mut batch = ReplayBatch::default();
        buf.sample(&mut ChaCha8Rng::seed_from_u64(0), 200, &mut batch);
        let mut seen: Vec<f32> = batch.reward.clone();
        seen.sort_by(f32::total_cmp);
        seen.dedup();
        assert_eq!(seen, vec![2.0, 3.0, 4.0]);
        for i in 0..200 {
            let r = batch.reward[i];
            assert_eq!(batch.obs[i], r);
            assert_eq!(batch.act[i], -r);
            assert_eq!(batch.next_obs[i], r + 1.0);
            assert_eq!(batch.done[i], if r == 4.0 { 1.0 } else { 0.0 });
        }
    }
}

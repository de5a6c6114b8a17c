//! Twin soft Q networks `Q₁, Q₂(s, a)` (clipped double Q: Fujimoto et al. 2018, as SAC uses it
//! in Haarnoja et al. 2018b "Soft Actor-Critic Algorithms and Applications").
//!
//! Each is an [`Mlp`] on the concatenation `[s | a]` with one output (CleanRL `SoftQNetwork`).
//! Both live in one flat parameter slice `[Q₁ | Q₂]`, so one Adam state and one Polyak loop cover
//! them (CleanRL's single `q_optimizer` over both networks).

use super::mlp::{Mlp, MlpCache};
use crate::scalar::Scalar;

/// Shape of the twin critic.
#[derive(Clone, Debug, PartialEq)]
pub struct TwinCritic {
    net: Mlp,
    obs_dim: usize,
    act_dim: usize,
}

/// Forward state of one [`TwinCritic::forward`]: the shared input and each network's cache.
#[derive(Clone, Debug, Default)]
pub struct CriticCache<T> {
    /// `[s | a]` rows `[rows × (obs_dim + act_dim)]`.
    sa: Vec<T>,
    nets: [MlpCache<T>; 2],
    /// `Q₁` then `Q₂`, each `[rows]`.
    q: [Vec<T>; 2],
    /// Input-gradient scratch `[rows × (obs_dim + act_dim)]`.
    dsa: Vec<T>,
}

impl<T> CriticCache<T> {
    /// `Q_k(s, a)` `[rows]` of the last forward, `k ∈ {0, 1}`.
    pub fn q(&self, k: usize) -> &[T] {
        &self.q[k]
    }
}

impl TwinCritic {
    /// Two Q networks on `obs_dim + act_dim` inputs with the given hidden widths.
    pub fn new(obs_dim: usize, hidden: &[usize], act_dim: usize) -> Self {
        Self {
            net: Mlp::new(obs_dim + act_dim, hidden, 1),
            obs_dim,
            act_dim,
        }
    }

    /// Length of the flat `[Q₁ | Q₂]` parameter slice.
    pub fn param_len(&self) -> usize {
        2 * self.net.param_len()
    }

    /// Fresh parameters for both networks (PyTorch `nn.Linear` init, Q₁ drawn first).
    pub fn init<T: Scalar>(&self, rng: &mut impl rand::Rng) -> Vec<T> {
        let mut p = self.net.init(rng);
        p.extend(self.net.init::<T>(rng));
        p
    }

    fn halves<'p, T>(&self, params: &'p [T]) -> [&'p [T]; 2] {
        let (a, b) = params.split_at(self.net.param_len());
        [a, b]
    }

    /// Both Q values for `obs [rows × obs_dim]` and `act [rows × act_dim]`, left in `cache`.
    pub fn forward<T: Scalar>(
        &self,
        params: &[T],
        cache: &mut CriticCache<T>,
        obs: &[T],
        act: &[T],
    ) {
        let rows = obs.len() / self.obs_dim;
        assert_eq!(act.len(), rows * self.act_dim, "critic action shape");
        cache.sa.clear();
        for (o, a) in obs
            .chunks_exact(self.obs_dim)
            .zip(act.chunks_exact(self.act_dim))
        {
            cache.sa.extend_from_slice(o);
            cache.sa.extend_from_slice(a);
        }
        for (k, p) in self.halves(params).into_iter().enumerate() {
            let q = self.net.forward(p, &mut cache.nets[k], &cache.sa);
            cache.q[k].clear();
            cache.q[k].extend_from_slice(q);
        }
    }

    /// Accumulates into `grads` (`[Q₁ | Q₂]` layout) the parameter gradient for output
    /// gradients `dq[k] = ∂L/∂Q_k [rows]` of the last forward.
    pub fn backward<T: Scalar>(
        &self,
        params: &[T],
        grads: &mut [T],
        cache: &mut CriticCache<T>,
        dq: [&[T]; 2],
    ) {
        let (g1, g2) = grads.split_at_mut(self.net.param_len());
        for ((p, g), (c, d)) in self
            .halves(params)
            .into_iter()
            .zip([g1, g2])
            .zip(cache.nets.iter_mut().zip(dq))
        {
            self.net.backward(p, Some(g), c, d, None);
        }
    }

    /// `∂L/∂a [rows × act_dim]` (overwritten into `dact`) for `∂L/∂Q_k = dq[k]`, without touching
    /// any parameter gradient: the actor loss differentiates through the critic but does not
    /// train it.
    pub fn action_grad<T: Scalar>(
        &self,
        params: &[T],
        cache: &mut CriticCache<T>,
        dq: [&[T]; 2],
        dact: &mut [T],
    ) {
        let width = self.obs_dim + self.act_dim;
        dact.fill(T::ZERO);
        for (k, p) in self.halves(params).into_iter().enumerate() {
            cache.dsa.resize(cache.sa.len(), T::ZERO);
            self.net
                .backward(p, None, &mut cache.nets[k], dq[k], Some(&mut cache.dsa));
            for (da, dsa) in dact
                .chunks_exact_mut(self.act_dim)
                .zip(cache.dsa.chunks_exact(width))
            {
                for (d, s) in da.iter_mut().zip(&dsa[self.obs_dim..]) {
                    *d += *s;
                }
            }
        }
    }
}

#[cfg(test)]
impl<T: Scalar> CriticCache<T> {
    /// Both networks' ReLU pieces (see [`MlpCache::kink_signature`]).
    pub(crate) fn kink_signature(&self) -> u64 {
        self.nets[0].kink_signature() ^ self.nets[1].kink_signature().rotate_left(1)
    }
}

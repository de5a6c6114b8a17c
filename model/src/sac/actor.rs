//! Tanh-squashed Gaussian policy (Haarnoja et al. 2018, "Soft Actor-Critic", appendix C).
//!
//! An [`Mlp`] maps the observation to `[mean | raw log-std]` (`2·A` outputs: CleanRL's `fc_mean`
//! and `fc_logstd` heads, stacked into one layer, which is the same function with the same
//! init). Then, per action dimension (CleanRL `Actor.forward` / `get_action`):
//!
//! ```text
//! log_std = LOG_STD_MIN + ½(LOG_STD_MAX − LOG_STD_MIN)(tanh(raw) + 1)
//! u = mean + exp(log_std)·ε,  ε ~ N(0, 1)       (reparameterisation)
//! a = tanh(u)
//! log π(a|s) = Σ_j [ log N(u_j; mean_j, std_j) − ln(1 − a_j² + 1e-6) ]
//! ```
//!
//! Actions live in `[−1, 1]^A` (CleanRL's `action_scale = 1`, `action_bias = 0`): every mpdt
//! problem uses that box. The noise `ε` is an argument, so a caller owns the RNG and the
//! gradient checks can hold it fixed.

use super::mlp::{Mlp, MlpCache};
use crate::scalar::Scalar;

/// Lower clamp of the log standard deviation (CleanRL `LOG_STD_MIN`, from SpinUp / Yarats).
pub const LOG_STD_MIN: f64 = -5.0;
/// Upper clamp of the log standard deviation (CleanRL `LOG_STD_MAX`).
pub const LOG_STD_MAX: f64 = 2.0;
/// Added inside the tanh correction's logarithm so `a = ±1` stays finite (CleanRL).
pub const TANH_LOG_EPS: f64 = 1e-6;

/// The policy network's shape: observation → `[mean | raw log-std]`.
#[derive(Clone, Debug, PartialEq)]
pub struct Actor {
    net: Mlp,
    act_dim: usize,
}

/// Everything one [`Actor::sample`] computed that its backward needs.
#[derive(Clone, Debug, Default)]
pub struct ActorCache<T> {
    net: MlpCache<T>,
    /// Noise `ε [rows × A]`.
    eps: Vec<T>,
    /// `tanh(raw log-std)` `[rows × A]`.
    tanh_raw: Vec<T>,
    /// `std = exp(log_std)` `[rows × A]`.
    std: Vec<T>,
    /// Squashed actions `a [rows × A]`.
    action: Vec<T>,
    /// `log π(a|s)` `[rows]`.
    log_prob: Vec<T>,
}

impl<T> ActorCache<T> {
    /// Sampled actions `[rows × A]` of the last [`Actor::sample`].
    pub fn action(&self) -> &[T] {
        &self.action
    }

    /// Their log-probabilities `[rows]`.
    pub fn log_prob(&self) -> &[T] {
        &self.log_prob
    }
}

impl Actor {
    /// Policy for `obs_dim` observations and `act_dim` actions with the given hidden widths.
    pub fn new(obs_dim: usize, hidden: &[usize], act_dim: usize) -> Self {
        Self {
            net: Mlp::new(obs_dim, hidden, 2 * act_dim),
            act_dim,
        }
    }

    /// The underlying network (parameter count and init).
    pub fn net(&self) -> &Mlp {
        &self.net
    }

    /// Action dimension `A`.
    pub fn act_dim(&self) -> usize {
        self.act_dim
    }

    /// Reparameterised sample for `obs [rows × obs_dim]` with noise `eps [rows × A]`; the actions
    /// and log-probabilities are left in `cache`.
    pub fn sample<T: Scalar>(&self, params: &[T], cache: &mut ActorCache<T>, obs: &[T], eps: &[T]) {
        let a_dim = self.act_dim;
        let head = self.net.forward(params, &mut cache.net, obs);
        let rows = head.len() / (2 * a_dim);
        assert_eq!(eps.len(), rows * a_dim, "actor noise shape");
        let (lo, half) = (
            T::from_f64(LOG_STD_MIN),
            T::from_f64(0.5 * (LOG_STD_MAX - LOG_STD_MIN)),
        );
        let half_ln_2pi = T::from_f64(0.5 * (2.0 * std::f64::consts::PI).ln());
        let tiny = T::from_f64(TANH_LOG_EPS);
        cache.eps.clear();
        cache.eps.extend_from_slice(eps);
        for buf in [&mut cache.tanh_raw, &mut cache.std, &mut cache.action] {
            buf.resize(rows * a_dim, T::ZERO);
        }
        cache.log_prob.resize(rows, T::ZERO);
        for r in 0..rows {
            let (mean, raw) = head[r * 2 * a_dim..(r + 1) * 2 * a_dim].split_at(a_dim);
            let mut lp = T::ZERO;
            for j in 0..a_dim {
                let i = r * a_dim + j;
                let t = raw[j].tanh();
                let log_std = lo + half * (t + T::ONE);
                let std = log_std.exp();
                let u = mean[j] + std * eps[i];
                let a = u.tanh();
                let z = (u - mean[j]) / std;
                lp += -(z * z) / T::from_f64(2.0) - log_std - half_ln_2pi;
                lp -= (T::ONE - a * a + tiny).ln();
                cache.tanh_raw[i] = t;
                cache.std[i] = std;
                cache.action[i] = a;
            }
            cache.log_prob[r] = lp;
        }
    }

    /// Deterministic action `tanh(mean)` for `obs [rows × obs_dim]` into `out [rows × A]` (CleanRL
    /// `get_action`'s third output, used for evaluation).
    pub fn mean_action<T: Scalar>(
        &self,
        params: &[T],
        cache: &mut ActorCache<T>,
        obs: &[T],
        out: &mut [T],
    ) {
        let a_dim = self.act_dim;
        let head = self.net.forward(params, &mut cache.net, obs);
        for (o, h) in out
            .chunks_exact_mut(a_dim)
            .zip(head.chunks_exact(2 * a_dim))
        {
            for (o, m) in o.iter_mut().zip(&h[..a_dim]) {
                *o = m.tanh();
            }
        }
    }

    /// Backward of the last [`Self::sample`]: accumulates into `grads` the parameter gradient of
    /// a loss with `∂L/∂a = daction [rows × A]` and `∂L/∂log π = dlog_prob [rows]`.
    ///
    /// Derivation, per dimension, with `c = 1 − a² + 1e-6`:
    /// `∂L/∂a` gains `dlog_prob·2a/c` from the tanh correction; `∂L/∂u = ∂L/∂a·(1 − a²)`;
    /// `∂L/∂mean = ∂L/∂u` (the Gaussian term `−ε²/2` is constant under reparameterisation);
    /// `∂L/∂log_std = ∂L/∂u·std·ε − dlog_prob`; `∂L/∂raw = ∂L/∂log_std·½(MAX − MIN)(1 − tanh²)`.
    pub fn backward<T: Scalar>(
        &self,
        params: &[T],
        grads: &mut [T],
        cache: &mut ActorCache<T>,
        daction: &[T],
        dlog_prob: &[T],
    ) {
        let a_dim = self.act_dim;
        let rows = dlog_prob.len();
        assert_eq!(daction.len(), rows * a_dim, "actor action-gradient shape");
        let half = T::from_f64(0.5 * (LOG_STD_MAX - LOG_STD_MIN));
        let tiny = T::from_f64(TANH_LOG_EPS);
        let two = T::from_f64(2.0);
        let mut dhead = vec![T::ZERO; rows * 2 * a_dim];
        for r in 0..rows {
            let (dmean, draw) = dhead[r * 2 * a_dim..(r + 1) * 2 * a_dim].split_at_mut(a_dim);
            for j in 0..a_dim {
                let i = r * a_dim + j;
                let a = cache.action[i];
                let one_minus_a2 = T::ONE - a * a;
                let da = daction[i] + dlog_prob[r] * two * a / (one_minus_a2 + tiny);
                let du = da * one_minus_a2;
                dmean[j] = du;
                let dlog_std = du * cache.std[i] * cache.eps[i] - dlog_prob[r];
                let t = cache.tanh_raw[i];
                draw[j] = dlog_std * half * (T::ONE - t * t);
            }
        }
        self.net
            .backward(params, Some(grads), &mut cache.net, &dhead, None);
    }
}

#[cfg(test)]
impl<T: Scalar> ActorCache<T> {
    /// The trunk's ReLU piece (see [`MlpCache::kink_signature`]).
    pub(crate) fn kink_signature(&self) -> u64 {
        self.net.kink_signature()
    }
}

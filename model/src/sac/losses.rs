//! SAC's three losses with their gradients (Haarnoja et al. 2018b, eqs. 5, 7 and 18, in the form
//! of CleanRL `sac_continuous_action.py`).
//!
//! ```text
//! critic:  L_Q = mean_b (Q₁(s,a) − y)² + mean_b (Q₂(s,a) − y)²        y fixed (no gradient)
//! actor:   L_π = mean_b [ α·log π(ã|s) − min(Q₁, Q₂)(s, ã) ]          ã = tanh(μ + σε)
//! alpha:   L_α = mean_b [ −exp(log α)·(log π(ã|s) + H̄) ]              log π fixed, H̄ = target entropy
//! ```
//!
//! Each function runs the forward, returns the loss and accumulates the gradient of the trained
//! network only (`+=`; the caller zeroes).

use super::actor::{Actor, ActorCache};
use super::critic::{CriticCache, TwinCritic};
use crate::scalar::Scalar;

/// Scratch shared by the loss functions, reused across updates.
#[derive(Clone, Debug, Default)]
pub struct LossWorkspace<T> {
    /// The actor's forward state.
    pub actor: ActorCache<T>,
    /// The critic's forward state.
    pub critic: CriticCache<T>,
    dq: [Vec<T>; 2],
    dact: Vec<T>,
    dlog_prob: Vec<T>,
}

/// Critic loss for targets `target [rows]`; returns `(qf1_loss, qf2_loss)` and accumulates
/// `∂L_Q/∂params` into `grads` (`∂/∂Q_k = 2(Q_k − y)/rows`).
pub fn critic_loss<T: Scalar>(
    critic: &TwinCritic,
    params: &[T],
    grads: &mut [T],
    ws: &mut LossWorkspace<T>,
    obs: &[T],
    act: &[T],
    target: &[T],
) -> (T, T) {
    critic.forward(params, &mut ws.critic, obs, act);
    let scale = T::ONE / T::from_f64(target.len() as f64);
    let mut losses = [T::ZERO; 2];
    for (k, loss) in losses.iter_mut().enumerate() {
        let dq = &mut ws.dq[k];
        dq.clear();
        for (&q, &y) in ws.critic.q(k).iter().zip(target) {
            *loss += (q - y) * (q - y) * scale;
            dq.push(T::from_f64(2.0) * (q - y) * scale);
        }
    }
    let [d1, d2] = &ws.dq;
    critic.backward(params, grads, &mut ws.critic, [d1, d2]);
    (losses[0], losses[1])
}

/// Actor loss at temperature `alpha` for observations `obs` and noise `eps [rows × A]`; returns
/// the loss and accumulates `∂L_π/∂actor_params` into `actor_grads`. The critic is differentiated
/// through (`∂min Q/∂a` goes to whichever Q is smaller per row) but gets no gradient. The sampled
/// log-probabilities stay in `ws.actor` for [`alpha_loss`].
#[allow(clippy::too_many_arguments)]
pub fn actor_loss<T: Scalar>(
    actor: &Actor,
    critic: &TwinCritic,
    actor_params: &[T],
    actor_grads: &mut [T],
    critic_params: &[T],
    ws: &mut LossWorkspace<T>,
    obs: &[T],
    eps: &[T],
    alpha: T,
) -> T {
    actor.sample(actor_params, &mut ws.actor, obs, eps);
    critic.forward(critic_params, &mut ws.critic, obs, ws.actor.action());
    let rows = ws.actor.log_prob().len();
    let scale = T::ONE / T::from_f64(rows as f64);
    let mut loss = T::ZERO;
    for dq in &mut ws.dq {
        dq.clear();
        dq.resize(rows, T::ZERO);
    }
    for r in 0..rows {
        let (q1, q2) = (ws.critic.q(0)[r], ws.critic.q(1)[r]);
        let k = if q1 <= q2 { 0 } else { 1 };
        let qmin = if k == 0 { q1 } else { q2 };
        loss += (alpha * ws.actor.log_prob()[r] - qmin) * scale;
        ws.dq[k][r] = -scale;
    }
    ws.dact.resize(rows * actor.act_dim(), T::ZERO);
    let [d1, d2] = &ws.dq;
    critic.action_grad(critic_params, &mut ws.critic, [d1, d2], &mut ws.dact);
    ws.dlog_prob.clear();
    ws.dlog_prob.resize(rows, alpha * scale);
    actor.backward(
        actor_params,
        actor_grads,
        &mut ws.actor,
        &ws.dact,
        &ws.dlog_prob,
    );
    loss
}

/// Temperature loss for log-probabilities `log_prob` and target entropy `target_entropy`;
/// returns `(loss, ∂loss/∂log α)`, where `∂/∂log α = −α·mean(log π + H̄)`.
pub fn alpha_loss<T: Scalar>(log_alpha: T, log_prob: &[T], target_entropy: T) -> (T, T) {
    let alpha = log_alpha.exp();
    let mean = log_prob.iter().map(|&lp| lp + target_entropy).sum::<T>()
        / T::from_f64(log_prob.len() as f64);
    (-alpha * mean, -alpha * mean)
}

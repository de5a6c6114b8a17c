//! Soft Actor-Critic (Haarnoja et al. 2018) on the crate's layers: the learner that generates the
//! locomotion datasets (the paper's data are MACAW's per-task SAC replay buffers, `buffers_*_sub_task_0.hdf5` in
//! eric-mitchell/macaw's configs).

mod actor;
mod config;
mod critic;
mod learner;
mod losses;
mod mlp;
mod replay;
mod snapshot;
mod state;
#[cfg(test)]
mod tests;

pub use actor::{Actor, ActorCache, LOG_STD_MAX, LOG_STD_MIN, TANH_LOG_EPS};
pub use config::SacConfig;
pub use critic::{CriticCache, TwinCritic};
pub use learner::{Sac, SacMetrics};
pub use losses::{LossWorkspace, actor_loss, alpha_loss, critic_loss};
pub use mlp::{Mlp, MlpCache};
pub use replay::{ReplayBatch, ReplayBuffer};
pub use snapshot::ActorSnapshot;
pub use state::StateFile;

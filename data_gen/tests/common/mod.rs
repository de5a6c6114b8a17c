//! What the SAC generation tests share: a seconds-long cheetah-vel budget.

use data_gen::SacGenConfig;
use model::sac::SacConfig;

/// cheetah-vel, 800 steps per task on 16×16 networks, 600 of them uniform-random warm-up:
/// 4 episodes per task, 2 + 1 per quality.
pub fn tiny() -> SacGenConfig {
    let mut cfg = SacGenConfig::quick("cheetah-vel").steps_per_task(800);
    cfg.sac = SacConfig::default()
        .hidden(vec![16, 16])
        .batch_size(16)
        .learning_starts(600);
    cfg
}

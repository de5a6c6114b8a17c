//! The paper's rules that hold for every problem (appendix table "Common hyperparameters");
//! the per-problem values are each problem's `[paper]` table (`physics_envs::PaperDefaults`).

/// Learning rate: 1e-3 for a learned prompt of length 30, 1e-4 otherwise.
pub fn learning_rate(learned_prompt_len: usize) -> f64 {
    if learned_prompt_len == 30 { 1e-3 } else { 1e-4 }
}

/// Warm-up steps for a schedule of `total_steps`: the paper's 10⁴, which is 1/6 of its
/// 6·10⁴-step schedule, and the same fraction of a shorter one (ML10's longer schedule keeps
/// the paper's 10⁴).
pub fn warmup_steps(total_steps: u64) -> u64 {
    const PAPER_WARMUP: u64 = 10_000;
    const PAPER_STEPS: u64 = 60_000;
    PAPER_WARMUP.min(total_steps * PAPER_WARMUP / PAPER_STEPS)
}

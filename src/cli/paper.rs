//! The paper's per-problem hyperparameters (appendix tables "Problem-specific hyperparameters
//! of Task-Learned-DT and Pure-Learned-DT", "... of Trajectory-DT" and "Common
//! hyperparameters").

/// Learned prompt length L = 3n of Task-Learned-DT and Pure-Learned-DT.
pub fn learned_prompt_len(problem: &str) -> usize {
    match problem {
        "cheetah-vel" | "ant-dir" | "ml1-pick-place" => 15,
        _ => 30,
    }
}

/// Trajectory-DT's prompt: J episodes of H steps.
pub fn trajectory_prompt(problem: &str) -> (usize, usize) {
    match problem {
        "cheetah-vel" | "ant-dir" => (1, 5),
        _ => (1, 2),
    }
}

/// Maximum training iterations.
pub fn iterations(problem: &str) -> u64 {
    if problem == "ml10" { 15_500 } else { 6_000 }
}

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

//! Runs Meta-World's scripted experts on every task of each ML10 meta-task (one episode per
//! task: no reset noise), the episode ending at the first success as in the author's protocol,
//! and prints per meta-task the successes, the first-success steps and the returns.
//!
//! `cargo run --release -p data_gen --example ml10_experts`

use data_gen::experts::metaworld::{MetaWorldExpert, ScriptedTask};
use data_gen::policy::Policy;
use physics_envs::tasks::ml10::{Ml10, TASKS_PER_META_TASK};
use physics_envs::{EnvOptions, Problem};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let p = Ml10::load()?;
    for (m, table) in p.tables().iter().enumerate() {
        let policy = ScriptedTask::for_meta_task(table.kind);
        let (mut firsts, mut failed, mut returns) = (Vec::new(), Vec::new(), Vec::new());
        for k in 0..TASKS_PER_META_TASK {
            let task = m * TASKS_PER_META_TASK + k;
            let mut env = p.make_env(task, EnvOptions::default())?;
            let mut expert = MetaWorldExpert::new(policy);
            let mut obs = env.reset(0);
            let (mut first, mut total) = (None, 0.0);
            for t in 0..p.spec().episode_len {
                let step = env.step(&expert.act(&obs, &env.privileged()))?;
                total += step.reward;
                if step.success && first.is_none() {
                    first = Some(t);
                }
                if let Some(f) = step.fault {
                    println!("{} task {k}: fault {f:?} at {t}", table.kind.id());
                }
                let done = step.done();
                obs = step.obs;
                if done {
                    break;
                }
            }
            returns.push(total);
            match first {
                Some(f) => firsts.push(f),
                None => failed.push(k),
            }
        }
        firsts.sort_unstable();
        returns.sort_by(f32::total_cmp);
        println!(
            "| {} | {}/{TASKS_PER_META_TASK} (failed: {failed:?}) | {}–{} (median {}) | {:.0}–{:.0} |",
            table.kind.id(),
            firsts.len(),
            firsts.first().copied().unwrap_or(0),
            firsts.last().copied().unwrap_or(0),
            firsts.get(firsts.len() / 2).copied().unwrap_or(0),
            returns[0],
            returns[TASKS_PER_META_TASK - 1],
        );
    }
    Ok(())
}

//! Runs Meta-World's scripted experts on every ML1 task of the rapier Sawyer (one episode per
//! task: the tasks have no reset noise) and prints, per problem, the success rate at any step,
//! the first-success steps, the 500-step returns and the success rate at the last step.
//!
//! `cargo run --release -p data_gen --example ml1_experts`

use data_gen::experts::metaworld::{MetaWorldExpert, ScriptedTask};
use data_gen::policy::Policy;
use physics_envs::{EnvOptions, problem};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    for (id, task_kind) in [
        ("ml1-reach", ScriptedTask::Reach),
        ("ml1-push", ScriptedTask::Push),
        ("ml1-pick-place", ScriptedTask::PickPlace),
    ] {
        let p = problem(id)?;
        let (mut firsts, mut failed, mut returns, mut at_end) =
            (Vec::new(), Vec::new(), Vec::new(), 0);
        for task in 0..p.spec().tasks.len() {
            let mut env = p.make_env(task, EnvOptions::default())?;
            let mut expert = MetaWorldExpert::new(task_kind);
            let mut obs = env.reset(0);
            let (mut first, mut total, mut last) = (None, 0.0, false);
            for t in 0..p.spec().episode_len {
                let action = expert.act(&obs, &env.privileged());
                let step = env.step(&action)?;
                total += step.reward;
                last = step.success;
                if step.success && first.is_none() {
                    first = Some(t);
                }
                let done = step.done();
                obs = step.obs;
                if done {
                    break;
                }
            }
            at_end += usize::from(last);
            returns.push(total);
            match first {
                Some(f) => firsts.push(f),
                None => failed.push(task),
            }
        }
        firsts.sort_unstable();
        returns.sort_by(f32::total_cmp);
        let n = p.spec().tasks.len();
        println!(
            "| {id} | {}/{n} (failed: {failed:?}) | {}–{} (median {}) | {:.0}–{:.0} | {at_end}/{n} |",
            firsts.len(),
            firsts.first().copied().unwrap_or(0),
            firsts.last().copied().unwrap_or(0),
            firsts.get(firsts.len() / 2).copied().unwrap_or(0),
            returns[0],
            returns[n - 1],
        );
    }
    Ok(())
}

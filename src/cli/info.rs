//! `mpdt info`: what problems exist and what they look like.

use clap::Args;
use physics_envs::{PROBLEM_IDS, Split, problem};
use serde_json::json;

/// Options of `mpdt info`.
#[derive(Debug, Args)]
pub struct InfoArgs {
    /// Print one JSON object per problem instead of a table.
    #[arg(long)]
    json: bool,
}

fn indices(spec: &physics_envs::ProblemSpec, split: Split) -> Vec<usize> {
    spec.tasks_in(split).map(|t| t.index).collect()
}

/// The test-task list for the table: in full up to ten, else the first ten and a count (ML10
/// holds out 50).
fn brief(test: &[usize]) -> String {
    const SHOWN: usize = 10;
    if test.len() <= SHOWN {
        return format!("{test:?}");
    }
    format!("{:?} … (+{} more)", &test[..SHOWN], test.len() - SHOWN)
}

/// Prints the registry.
pub fn run(args: &InfoArgs) -> anyhow::Result<()> {
    if !args.json {
        println!(
            "{:<15} {:<16} {:>4} {:>4} {:>4} {:>6} {:<10} {:>6} {:>5}  test tasks",
            "id", "name", "obs", "act", "dimc", "ep_len", "ends_at", "train", "test"
        );
    }
    for id in PROBLEM_IDS {
        let p = problem(id)?;
        let s = p.spec();
        let (train, test) = (indices(s, Split::Train), indices(s, Split::Test));
        if args.json {
            let line = json!({
                "id": s.id, "name": s.name, "obs_dim": s.obs_dim,
                "act_dim": s.act_dim, "task_dim": s.task_dim, "episode_len": s.episode_len,
                "episode_end": s.episode_end, "train_tasks": train, "test_tasks": test,
                "reward_variants": s.reward_variants, "rtg_scale": s.rtg_scale,
                "paper": s.paper, "physics_revision": s.physics_revision,
            });
            println!("{line}");
        } else {
            println!(
                "{:<15} {:<16} {:>4} {:>4} {:>4} {:>6} {:<10} {:>6} {:>5}  {}",
                s.id,
                s.name,
                s.obs_dim,
                s.act_dim,
                s.task_dim,
                s.episode_len,
                s.episode_end.id(),
                train.len(),
                test.len(),
                brief(&test)
            );
        }
    }
    Ok(())
}

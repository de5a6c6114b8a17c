//! SAC learning curves on a locomotion problem: per block of 5 rounds (a round is one episode of
//! every task a learner plays), the tasks' mean return and expert metric (cheetah tracking
//! error, ant directional speed) and how many tasks pass the expert criterion. Used to choose
//! the SAC presets' budgets, and to watch a running `mpdt gen`.
//!
//! ```text
//! cargo run --release -p data_gen --example sac_curve -- cheetah-vel per-task 39 100000
//! cargo run --release -p data_gen --example sac_curve -- cheetah-vel multi-task 2 15000
//! cargo run --release -p data_gen --example sac_curve -- ROOT/streams/learner_00.checkpoint.safetensors
//! ```
//!
//! `per-task T` trains a single-task learner on task T with the default preset; `multi-task N`
//! trains learner 0 of the default preset's N goal-conditioned learners (every N-th task). The
//! last argument is the budget in environment steps per task. A checkpoint path prints the
//! curve of what that learner of a running (or killed) `mpdt gen` has played so far.

use std::path::Path;
use std::time::Instant;

use data_gen::sac_stream::GroupLearner;
use data_gen::summary::BehaviourKind;
use data_gen::{SacGenConfig, sac_checkpoint};
use physics_envs::{EnvOptions, ProblemSpec, problem};

/// Rounds per printed line.
const BLOCK: usize = 5;

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.as_slice() {
        [path] => from_checkpoint(Path::new(path)),
        [env_id, mode, n, steps] => train(env_id, mode, n.parse()?, steps.parse()?),
        _ => anyhow::bail!(
            "usage: sac_curve ENV per-task TASK|multi-task LEARNERS STEPS_PER_TASK, or sac_curve CHECKPOINT"
        ),
    }
}

fn train(env_id: &str, mode: &str, n: usize, steps: u64) -> anyhow::Result<()> {
    let p = problem(env_id)?;
    let spec = p.spec().clone();
    let (cfg, g) = match mode {
        "per-task" => (SacGenConfig::new(env_id), n),
        "multi-task" => (SacGenConfig::new(env_id).multi_task(n)?, 0),
        other => anyhow::bail!("unknown mode {other}"),
    };
    let tasks = cfg.groups(spec.tasks.len()).remove(g);
    let mut envs = tasks
        .iter()
        .map(|&t| p.make_env(t, EnvOptions::default()))
        .collect::<Result<Vec<_>, _>>()?;
    let mut learner = cfg.new_learner(g, &tasks, &spec);
    let start = Instant::now();
    let mut shown = 0;
    learner.run(&mut envs, steps, |l, _| {
        let rounds = rounds(l);
        if l.next == 0 && rounds >= shown + BLOCK {
            shown = rounds;
            print_block(l, &spec, rounds, Some(start.elapsed().as_secs_f64()));
        }
        Ok(())
    })?;
    Ok(())
}

fn from_checkpoint(path: &Path) -> anyhow::Result<()> {
    let streams = path
        .parent()
        .ok_or_else(|| anyhow::anyhow!("{}: no parent", path.display()))?;
    let cfg: SacGenConfig = serde_json::from_slice(&std::fs::read(streams.join("config.json"))?)?;
    let spec = problem(&cfg.problem)?.spec().clone();
    let groups = cfg.groups(spec.tasks.len());
    let name = path.file_name().unwrap_or_default().to_string_lossy();
    let (g, tasks) = groups
        .iter()
        .enumerate()
        .find(|(g, tasks)| {
            name.starts_with(&format!("learner_{g:02}."))
                || name.starts_with(&format!("task_{:02}.", tasks[0]))
        })
        .ok_or_else(|| anyhow::anyhow!("{name}: not a learner checkpoint of this root"))?;
    let l = sac_checkpoint::load(path, tasks, &cfg.learner_sac(g), spec.obs_dim, spec.act_dim)?;
    for r in (BLOCK..=rounds(&l)).step_by(BLOCK) {
        print_block(&l, &spec, r, None);
    }
    Ok(())
}

/// Rounds every task of the learner has completed.
fn rounds(l: &GroupLearner) -> usize {
    l.tasks
        .iter()
        .map(|t| t.stream.episodes.len())
        .min()
        .unwrap_or(0)
}

/// The line of the block of rounds ending at `rounds`.
fn print_block(l: &GroupLearner, spec: &ProblemSpec, rounds: usize, seconds: Option<f64>) {
    let kind = BehaviourKind::of(&spec.id).expect("a locomotion problem");
    let mut pass = 0;
    let mut worst: Option<(f32, usize)> = None;
    let mut returns = 0.0;
    for t in &l.tasks {
        let block = &t.stream.episodes[rounds - BLOCK..rounds];
        let v = kind.value(&spec.tasks[t.task].param, spec.obs_dim, block);
        pass += usize::from(kind.passes(v));
        let worse = worst.is_none_or(|(w, _)| match kind {
            BehaviourKind::TrackingError => v > w,
            BehaviourKind::DirectionalSpeed => v < w,
        });
        if worse {
            worst = Some((v, t.task));
        }
        returns += block.iter().map(|e| e.ret()).sum::<f32>() / BLOCK as f32;
    }
    let (w, wt) = worst.unwrap_or((f32::NAN, 0));
    let time = seconds.map_or(String::new(), |s| format!("  {s:>6.0} s"));
    println!(
        "rounds {rounds:>4}  mean return {:>9.2}  pass {pass:>2}/{}  worst: task {wt:>2} {w:.3}{time}",
        returns / l.tasks.len() as f32,
        l.tasks.len(),
    );
}

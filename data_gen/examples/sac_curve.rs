//! SAC learning curves on a locomotion problem: every few rounds, each task's mean return and
//! expert metric (cheetah tracking error, ant directional speed) over its last episodes, and how
//! many tasks pass the expert criterion. Used to choose the SAC presets' budgets.
//!
//! ```text
//! cargo run --release -p data_gen --example sac_curve -- cheetah-vel per-task 39 100000
//! cargo run --release -p data_gen --example sac_curve -- cheetah-vel multi-task 2 15000
//! ```
//!
//! `per-task T` trains one single-task learner on task T; `multi-task N` trains learner 0 of
//! `mpdt gen`'s N goal-conditioned learners (every N-th task). The last argument is the budget
//! in environment steps per task; the warm-up is the presets' (25 random episodes per task).

use data_gen::sac_stream::GroupLearner;
use data_gen::summary::BehaviourKind;
use data_gen::{SacGenConfig, SacMode};
use physics_envs::{EnvOptions, problem};
use std::time::Instant;

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [env_id, mode, n, steps] = args.as_slice() else {
        anyhow::bail!("usage: sac_curve ENV per-task TASK|multi-task LEARNERS STEPS_PER_TASK");
    };
    let (n, steps): (usize, u64) = (n.parse()?, steps.parse()?);
    let p = problem(env_id)?;
    let spec = p.spec().clone();
    let kind = BehaviourKind::of(env_id).ok_or_else(|| anyhow::anyhow!("{env_id}: no metric"))?;
    let (cfg, tasks) = match mode.as_str() {
        "per-task" => (SacGenConfig::new(env_id), vec![n]),
        "multi-task" => {
            let cfg = SacGenConfig::new(env_id).multi_task(n)?;
            let tasks = cfg.groups(spec.tasks.len()).remove(0);
            (cfg, tasks)
        }
        other => anyhow::bail!("unknown mode {other}"),
    };
    let conditioned = matches!(cfg.mode, SacMode::MultiTask { .. });
    let played = tasks
        .iter()
        .map(|&t| {
            let c = if conditioned { spec.tasks[t].param.clone() } else { Vec::new() };
            (t, c)
        })
        .collect();
    let mut envs = tasks
        .iter()
        .map(|&t| p.make_env(t, EnvOptions::default()))
        .collect::<Result<Vec<_>, _>>()?;
    let sac = cfg.sac.clone().seed(cfg.learner_seed(0));
    let mut learner = GroupLearner::new(played, sac, spec.obs_dim, spec.act_dim, cfg.seed);
    let start = Instant::now();
    let block = 5;
    let mut shown = 0;
    learner.run(&mut envs, steps, |l, _| {
        let rounds = l.tasks.iter().map(|t| t.stream.episodes.len()).min().unwrap_or(0);
        if rounds < shown + block || l.next != 0 {
            return Ok(());
        }
        shown = rounds;
        let mut pass = 0;
        let mut worst = (f32::NAN, 0);
        let mut returns = 0.0;
        for t in &l.tasks {
            let eps = &t.stream.episodes;
            let last = &eps[eps.len() - block..];
            let v = kind.value(&spec.tasks[t.task].param, spec.obs_dim, last);
            pass += usize::from(kind.passes(v));
            let worse = match kind {
                BehaviourKind::TrackingError => !(v <= worst.0),
                BehaviourKind::DirectionalSpeed => !(v >= worst.0),
            };
            if worse {
                worst = (v, t.task);
            }
            returns += last.iter().map(|e| e.ret()).sum::<f32>() / block as f32;
        }
        println!(
            "episodes/task {rounds:>4}  steps {:>8}  mean return {:>9.2}  pass {pass:>2}/{}  worst task {:>2}: {:.3}  {:>6.0} s",
            l.env_steps(),
            returns / l.tasks.len() as f32,
            l.tasks.len(),
            worst.1,
            worst.0,
            start.elapsed().as_secs_f64()
        );
        Ok(())
    })?;
    Ok(())
}

//! A minimalist-prompt Decision Transformer trained and evaluated zero-shot in one file, on the
//! crates' public API (what `mpdt reproduce` does for one run, without its bookkeeping):
//!
//! ```text
//! cargo run --release --example train_loop -- 1000
//! ```
//!
//! 1. generate maze2d expert data (the D4RL waypoint controller) into a temporary directory;
//! 2. load the training tasks and their state statistics (test tasks stay unread);
//! 3. train Task-Learned-DT (c as [c, c, c] plus 3 × 10 learned tokens) with AdamW;
//! 4. roll it out on the held-out tasks, conditioned on their task parameter only, and print
//!    the normalised score 100·(R − R_random)/(R_expert − R_random).
//!
//! The argument is the number of gradient steps (default 300); `cargo test` runs it at 20.

use data_gen::{Dataset, GenConfig, Quality, StateStatsSource, generate};
use eval::dt_policy::DtPolicy;
use eval::{EvalResults, EvalTask, RolloutConfig, ScoreRefs, rollout};
use indicatif::ProgressBar;
use model::{
    AdamW, AdamWConfig, BatchSampler, DecisionTransformer, Mode, ModelConfig, Policy, PromptKind,
    SegmentSpec, TrainConfig, Workspace, clip_grad_norm,
};
use physics_envs::{Split, problem};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// How much to do.
struct Budget {
    /// Gradient steps.
    steps: u64,
    /// Expert episodes per task in the generated dataset.
    episodes: usize,
    /// Evaluation episodes per held-out task.
    eval_episodes: usize,
}

/// Mean normalised score on the held-out tasks after training on `budget`.
fn run(budget: &Budget) -> anyhow::Result<f32> {
    let seed = 1;
    // 1. data
    let dir = tempfile::tempdir()?;
    let data = dir.path().join("maze2d-expert");
    let generation = GenConfig::new("maze2d", Quality::Expert)
        .episodes(budget.episodes)
        .prompt_episodes(1)
        .random_episodes(budget.episodes);
    generate(&generation, &data, &ProgressBar::hidden())?;
    let dataset = Dataset::open(&data)?;
    let m = dataset.manifest();

    // 2. training tasks only, and their state statistics
    let (train, stats) = dataset.training_set(StateStatsSource::TrainTasks)?;
    let maze = problem("maze2d")?;
    let spec = maze.spec();

    // 3. the model and the loop: sample, forward, loss, backward, clip, AdamW
    let prompt = PromptKind::task_learned_from_len(spec.paper.learned_prompt_len)?;
    let cfg = ModelConfig::new(m.obs_dim, m.act_dim, m.task_dim)
        .hidden(32)
        .layers(1)
        .context(20)
        .prompt(prompt);
    // the paper's rule: lr 1e-3 for a learned prompt of length 30, a 1/6 warm-up
    let optim = AdamWConfig::default()
        .lr(1e-3)
        .warmup_steps((budget.steps / 6).max(1));
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut dt = DecisionTransformer::<f32>::new(cfg.clone(), &mut rng)?;
    let mut adam = AdamW::new(dt.params.len());
    let segments = SegmentSpec {
        stats: &stats,
        rtg_scale: spec.rtg_scale,
        max_ep_len: cfg.max_ep_len,
    };
    let sampler = BatchSampler::new(&train, &cfg, segments, 16)?;
    let mut ws = Workspace::<f32>::new(&cfg, sampler.rows());
    let mut grads = vec![0.0f32; dt.params.len()];
    for step in 0..budget.steps {
        let batch = sampler.sample(seed, step)?;
        let mode = Mode::Train { seed, step };
        dt.forward(&mut ws, &batch, mode)?;
        let loss = dt.loss(&mut ws, &batch);
        anyhow::ensure!(loss.is_finite(), "step {step}: loss {loss}");
        grads.fill(0.0);
        dt.backward(&mut ws, &batch, &mut grads, mode);
        let norm = clip_grad_norm(&mut grads, optim.grad_clip);
        let lr = optim.lr_at(step);
        adam.step(&optim, &mut dt.params, &grads, lr);
        if step % 50 == 0 || step + 1 == budget.steps {
            println!("step {step:>5}  loss {loss:.5}  grad {norm:.3}  lr {lr:.1e}");
        }
    }

    // 4. zero-shot: held-out tasks, their parameter c only; R_expert and the target return are
    //    the dataset's best episode, R_random its random episodes' mean (manifest)
    let test = dataset.split_indices(Split::Test);
    let tasks: Vec<EvalTask> = test
        .iter()
        .map(|&i| {
            let r = &m.tasks[i];
            let refs = ScoreRefs {
                random: r.random_return,
                expert: r.return_max,
            };
            EvalTask::expert(i, refs)
        })
        .collect();
    let params = test
        .iter()
        .map(|&i| dataset.param_data(i))
        .collect::<Result<Vec<_>, _>>()?;
    let train_cfg = TrainConfig::new(cfg).rtg_scale(spec.rtg_scale);
    let mut policy = DtPolicy::new(Policy::new(dt, stats, train_cfg), &params, seed)?;
    let config = RolloutConfig::new(seed).episodes_per_task(budget.eval_episodes);
    let output = rollout(maze.as_ref(), &tasks, &config, &mut policy)?;
    let results = EvalResults::new(&output, &tasks)?;
    for t in &results.per_task {
        println!("task {:>2}  score {:>7.2}", t.index, t.normalized_score);
    }
    let score = results.normalized_score_mean;
    println!("mean normalised score on unseen tasks: {score:.2}");
    Ok(score)
}

fn main() -> anyhow::Result<()> {
    let steps = std::env::args().nth(1).map_or(Ok(300), |s| s.parse())?;
    run(&Budget {
        steps,
        episodes: 20,
        eval_episodes: 5,
    })?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_training_loop_runs_and_scores_the_unseen_tasks() {
        let budget = Budget {
            steps: 20,
            episodes: 3,
            eval_episodes: 1,
        };
        assert!(run(&budget).unwrap().is_finite());
    }
}

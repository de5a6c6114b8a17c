//! Study presets: `paper` is the paper's protocol; `quick` cuts it to a laptop budget.

use serde::Serialize;

/// Every knob of a study run, for all methods alike.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Preset {
    /// Name (`quick` or `paper`).
    pub name: &'static str,
    /// Expert episodes per task in the dataset.
    pub gen_episodes: usize,
    /// Training iterations (None: the paper's per-problem value).
    pub iterations: Option<u64>,
    /// Gradient steps per iteration.
    pub steps_per_iter: u64,
    /// Segments per training task per step.
    pub batch_per_task: usize,
    /// Warm-up steps.
    pub warmup: u64,
    /// Learning rate for every method (None: the paper's rule, 1e-3 for L = 30, else 1e-4).
    pub lr: Option<f64>,
    /// Embedding size H.
    pub hidden: usize,
    /// Transformer blocks.
    pub layers: usize,
    /// Context length K.
    pub context: usize,
    /// Iterations between zero-shot evaluations during training (the learning curves).
    pub eval_every: u64,
    /// Episodes per task of those evaluations.
    pub curve_episodes: usize,
    /// Episodes per task of the final unseen-task evaluation.
    pub test_episodes: usize,
    /// Episodes per task of the final seen-task evaluation.
    pub train_episodes: usize,
    /// Training seeds.
    pub seeds: Vec<u64>,
}

impl Preset {
    /// The paper: 100 episodes per task, 6000 iterations × 10 steps, 16 segments per task,
    /// warm-up 10⁴, H = 128, 3 layers, K = 20, evaluation every 500 iterations with 20
    /// episodes per task, seeds 1, 6, 8 (appendix "Hyperparameters").
    pub fn paper() -> Self {
        Self {
            name: "paper",
            gen_episodes: 100,
            iterations: None,
            steps_per_iter: 10,
            batch_per_task: 16,
            warmup: 10_000,
            lr: None,
            hidden: 128,
            layers: 3,
            context: 20,
            eval_every: 500,
            curve_episodes: 20,
            test_episodes: 20,
            train_episodes: 20,
            seeds: vec![1, 6, 8],
        }
    }

    /// A budget for at most a quarter of an hour on two cores (11 min 14 s measured on an idle
    /// machine, README "Results"). What it cuts, relative to `paper`:
    /// the model (H = 64, 2 layers, K = 3), the training (800 iterations × 5 steps of 8
    /// segments per task, 4000 steps instead of 60 000, warm-up 300 steps, and the paper's
    /// L = 30 learning rate 1e-3 for every method to make up for the short schedule), the
    /// evaluation (10 episodes per unseen task, 4 per seen task, curves every 100 iterations
    /// with 4) and the seeds (1 only). The dataset and the prompts are the paper's.
    ///
    /// The short context is what lets the prompt matter at this budget. With K = 10 the models
    /// predict the next action from the previous ones (expert actions change slowly) and barely
    /// read the task: on a maze2d training trajectory, changing c from [1, 1] to [6, 6] moved
    /// Task-DT's actions by 0.04–0.05 on average after 2000–6000 steps, and Task-DT and DT reached
    /// the same training loss. With K = 3 the change is 0.08 and the prompted methods separate
    /// from DT; K = 3 also makes a step cheaper, which pays for twice the steps.
    pub fn quick() -> Self {
        Self {
            name: "quick",
            gen_episodes: 100,
            iterations: Some(800),
            steps_per_iter: 5,
            batch_per_task: 8,
            warmup: 300,
            lr: Some(1e-3),
            hidden: 64,
            layers: 2,
            context: 3,
            eval_every: 100,
            curve_episodes: 4,
            test_episodes: 10,
            train_episodes: 4,
            seeds: vec![1],
        }
    }

    /// The smallest budget that still runs every stage: for the end-to-end test, not for
    /// conclusions (3 episodes per task, 4 iterations, H = 32, 1 layer, 1–2 evaluation episodes).
    pub fn smoke() -> Self {
        Self {
            name: "smoke",
            gen_episodes: 3,
            iterations: Some(4),
            steps_per_iter: 2,
            batch_per_task: 2,
            warmup: 10,
            lr: None,
            hidden: 32,
            layers: 1,
            context: 10,
            eval_every: 2,
            curve_episodes: 1,
            test_episodes: 2,
            train_episodes: 1,
            seeds: vec![1, 6],
        }
    }

    /// Looks a preset up by name.
    pub fn named(name: &str) -> anyhow::Result<Self> {
        match name {
            "paper" => Ok(Self::paper()),
            "quick" => Ok(Self::quick()),
            "smoke" => Ok(Self::smoke()),
            other => anyhow::bail!("unknown preset '{other}' (known: quick, paper, smoke)"),
        }
    }
}

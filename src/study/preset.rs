//! Study presets: `paper` is the paper's protocol; the others cut only its budget.
//!
//! Every preset keeps the paper's protocol: context K = 20, its learning-rate rule (1e-3 for
//! a learned prompt of length 30, else 1e-4), its warm-up as the same fraction of the
//! schedule, dropout 0.1, 16 segments per training task and the per-problem prompt lengths
//! (`paper.rs`; none of these is a field here). A preset may only choose the budget: steps,
//! model width and depth, evaluation episodes and seeds.

use model::Precision;
use serde::Serialize;

/// The budget of a study run, for all methods alike.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Preset {
    /// Name (one of [`Preset::NAMES`]).
    pub name: &'static str,
    /// Expert episodes per task in the dataset (`None`: the paper's, per problem).
    pub gen_episodes: Option<usize>,
    /// Whether SAC problems (cheetah-vel, ant-dir) get the paper's dataset size, rolled out
    /// from the learners' policy snapshots, or the learners' stream windows of 20 + 5 episodes
    /// per task (`data_gen::sac_rollouts`).
    pub sac_rollouts: bool,
    /// Training iterations (None: the paper's per-problem value).
    pub iterations: Option<u64>,
    /// Gradient steps per iteration.
    pub steps_per_iter: u64,
    /// Segments per training task per step.
    pub batch_per_task: usize,
    /// Embedding size H.
    pub hidden: usize,
    /// Transformer blocks.
    pub layers: usize,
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
    /// Arithmetic of the DT's products ([`Precision`]).
    pub precision: Precision,
}

impl Preset {
    /// The paper: its dataset sizes (100 episodes per task, 999 and 1000 for the locomotion
    /// problems), 6000 iterations × 10 steps, 16 segments per task,
    /// warm-up 10⁴, H = 128, 3 layers, K = 20, evaluation every 500 iterations with 20
    /// episodes per task, seeds 1, 6, 8 (appendix "Hyperparameters").
    pub fn paper() -> Self {
        Self {
            name: "paper",
            gen_episodes: None,
            sac_rollouts: true,
            iterations: None,
            steps_per_iter: 10,
            batch_per_task: 16,
            hidden: 128,
            layers: 3,
            eval_every: 500,
            curve_episodes: 20,
            test_episodes: 20,
            train_episodes: 20,
            seeds: vec![1, 6, 8],
            precision: Precision::F32,
        }
    }

    /// A laptop budget: at most 20 minutes for maze2d on two cores. It keeps the paper's
    /// protocol (K = 20, 16 segments per task, the lr rule, the warm-up fraction, the prompt
    /// lengths) and cuts only the budget: the model (H = 32, one block instead of H = 128,
    /// three blocks), the schedule (200 iterations × 5 steps, 1000 steps instead of 60 000,
    /// so 167 warm-up steps), the evaluation (10 episodes per unseen task, 4 per seen task,
    /// curves every 20 iterations with 2) and the seeds (1 only). The dataset and the prompts
    /// are the paper's, except the locomotion data: the SAC learners' stream windows of 20 + 5
    /// episodes per task instead of 999 or 1000 rolled out (about 40 minutes more of
    /// generation per problem). At K = 20 and 16 segments per task a step costs about 13× the old
    /// quick preset's (K = 3, 8 segments), hence the small model and short schedule.
    pub fn quick() -> Self {
        Self {
            name: "quick",
            gen_episodes: None,
            sac_rollouts: false,
            iterations: Some(200),
            steps_per_iter: 5,
            batch_per_task: 16,
            hidden: 32,
            layers: 1,
            eval_every: 20,
            curve_episodes: 2,
            test_episodes: 10,
            train_episodes: 4,
            seeds: vec![1],
            precision: Precision::F32,
        }
    }

    /// The paper's model and protocol on one seed with a long schedule and frequent learning
    /// curves, run once to choose the `standard` preset's step count where every method's
    /// curve has flattened. As the paper: H = 128, 3 layers, the
    /// paper-size data, 20 final evaluation episodes per task; cut: 200 iterations × 10 steps
    /// (2000 steps instead of 60 000, so 333 warm-up steps) and curves every 20 iterations with
    /// 10 episodes per task instead of every 500 with 20. On two cores a maze2d step of the
    /// paper's model costs about 1.5 s, so the pilot's 2000 steps are about twice what the
    /// `standard` preset's eight-hour budget can give each of its 15 runs.
    pub fn pilot() -> Self {
        Self {
            name: "pilot",
            gen_episodes: None,
            sac_rollouts: true,
            iterations: Some(200),
            steps_per_iter: 10,
            batch_per_task: 16,
            hidden: 128,
            layers: 3,
            eval_every: 20,
            curve_episodes: 10,
            test_episodes: 20,
            train_episodes: 20,
            seeds: vec![1],
            precision: Precision::F32,
        }
    }

    /// The smallest budget that still runs every stage: for the end-to-end test, not for
    /// conclusions (3 episodes per task, 4 iterations of 2 steps of 2 segments per task,
    /// H = 32, 1 layer, 1–2 evaluation episodes).
    pub fn smoke() -> Self {
        Self {
            name: "smoke",
            gen_episodes: Some(3),
            sac_rollouts: false,
            iterations: Some(4),
            steps_per_iter: 2,
            batch_per_task: 2,
            hidden: 32,
            layers: 1,
            eval_every: 2,
            curve_episodes: 1,
            test_episodes: 2,
            train_episodes: 1,
            seeds: vec![1, 6],
            precision: Precision::F32,
        }
    }

    /// The presets' names, as `--preset` takes them.
    pub const NAMES: [&str; 4] = ["quick", "pilot", "paper", "smoke"];

    /// Looks a preset up by name.
    pub fn named(name: &str) -> anyhow::Result<Self> {
        match name {
            "paper" => Ok(Self::paper()),
            "quick" => Ok(Self::quick()),
            "pilot" => Ok(Self::pilot()),
            "smoke" => Ok(Self::smoke()),
            other => anyhow::bail!(
                "unknown preset '{other}' (known: {})",
                Self::NAMES.join(", ")
            ),
        }
    }
}

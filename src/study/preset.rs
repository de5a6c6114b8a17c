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
    /// Why the schedule has this many gradient steps, for the report's settings table.
    pub steps_chosen_by: String,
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
            steps_chosen_by: "the paper's schedule (appendix, Hyperparameters)".into(),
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
            steps_chosen_by: "a laptop budget: maze2d in at most 20 minutes on two cores".into(),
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
            steps_chosen_by: "long enough for every method's maze2d curve to flatten, read \
                              with eval::plateau; about twice a standard run"
                .into(),
        }
    }

    /// The paper's model and protocol on its three seeds with a shorter schedule, for `problem`:
    /// H = 128, 3 layers, 1 head, K = 20, dropout 0.1, 16 segments per training task, the lr rule
    /// and warm-up fraction, the paper-size data, 20 final evaluation episodes per task, seeds
    /// 1, 6, 8, precision `auto`. Cut: the gradient steps ([`standard_steps`]) and the learning
    /// curves (six evaluations per run, the fewest `eval::plateau` reads, at 10 episodes per
    /// unseen task, instead of every 500 iterations at 20). ML10 has no standard budget (see
    /// [`standard_steps`]).
    pub fn standard(problem: &str) -> anyhow::Result<Self> {
        let steps = standard_steps(problem)?;
        let iterations = steps / 10;
        Ok(Self {
            name: "standard",
            gen_episodes: None,
            sac_rollouts: true,
            iterations: Some(iterations),
            steps_per_iter: 10,
            batch_per_task: 16,
            hidden: 128,
            layers: 3,
            eval_every: iterations / 6,
            curve_episodes: 10,
            test_episodes: 20,
            train_episodes: 20,
            seeds: vec![1, 6, 8],
            precision: Precision::Auto,
            steps_chosen_by: standard_steps_chosen_by(steps),
        })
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
            steps_chosen_by: "the fewest that run every stage (tests only)".into(),
        }
    }

    /// The presets' names, as `--preset` takes them.
    pub const NAMES: [&str; 5] = ["quick", "pilot", "standard", "paper", "smoke"];

    /// Looks a preset up by name, for `problem` (only `standard` depends on it).
    pub fn named(name: &str, problem: &str) -> anyhow::Result<Self> {
        match name {
            "paper" => Ok(Self::paper()),
            "quick" => Ok(Self::quick()),
            "pilot" => Ok(Self::pilot()),
            "standard" => Self::standard(problem),
            "smoke" => Ok(Self::smoke()),
            other => anyhow::bail!(
                "unknown preset '{other}' (known: {})",
                Self::NAMES.join(", ")
            ),
        }
    }
}

/// Gradient steps after which the unseen-task learning curves are flat in the maze2d pilot
/// (`mpdt reproduce --env maze2d --preset pilot`, seed 1, a curve point every 200 steps, read
/// with `eval::plateau`): Task-Learned-DT from step 1 000, Task-DT and Trajectory-DT from 1 400,
/// Pure-Learned-DT from 1 600, DT from 1 400; every problem's budget caps below it.
pub const PILOT_FLAT_STEPS: u64 = 1600;

/// Runs of a standard study: five methods × three seeds.
const STANDARD_RUNS: f64 = 15.0;

/// The wall-clock budget of one problem's standard study on two cores: eight hours.
const STANDARD_BUDGET_S: f64 = 8.0 * 3600.0;

/// What one standard run of `problem` costs on two cores (AMD EPYC Zen 3, AVX2, idle), as
/// (seconds per gradient step averaged over the five methods, seconds of evaluation per run).
/// Step: the mean tokens per step of the five methods (16 segments × training tasks × the
/// method's sequence length) at the 19 600 tokens/s the maze2d pilot's Task-Learned-DT trained
/// at. Evaluation: maze2d as measured in its pilot (about 60 s for each of the six learning-curve
/// points at 10 episodes per unseen task, 300 s for the final 20 episodes on every task); the others from
/// their episode counts and lengths at the ~1 700 env steps/s of a batched paper-size DT
/// rollout (`mpdt bench eval`). Estimates except where measured; each study's report measures
/// its own wall time.
fn run_cost(problem: &str) -> Option<(f64, f64)> {
    Some(match problem {
        "maze2d" => (1.26, 660.0),
        "cheetah-vel" => (1.99, 160.0),
        "ant-dir" => (2.56, 200.0),
        "ml1-reach" | "ml1-push" => (2.71, 415.0),
        "ml1-pick-place" => (2.49, 105.0),
        _ => return None,
    })
}

/// The standard preset's gradient steps on `problem`: the pilot's flat-from step, or fewer where
/// fifteen runs of that length would not fit `STANDARD_BUDGET_S`, rounded down to a multiple
/// of 60 (six curve points on whole iterations of 10 steps). ML10 has none: a paper-size step
/// over its 450 training tasks costs about 27 s (estimated as `run_cost` does: 7 200 segments of
/// the three methods' mean sequence length at 19 600 tokens/s) and its final evaluation covers
/// 500 tasks, so
/// nine runs (three methods × three seeds) of even 100 steps do not fit eight hours.
pub fn standard_steps(problem: &str) -> anyhow::Result<u64> {
    let Some((step_s, eval_s)) = run_cost(problem) else {
        let why = if problem == "ml10" {
            "its paper-size step over 450 training tasks costs about 27 s and its final \
             evaluation covers 500 tasks, so nine runs do not fit"
        } else {
            "no run cost has been measured or estimated for it"
        };
        anyhow::bail!(
            "--preset standard: no eight-hour budget for {problem} ({why}); use --preset quick \
             or paper"
        );
    };
    let fit = ((STANDARD_BUDGET_S / STANDARD_RUNS - eval_s) / step_s) as u64;
    Ok(PILOT_FLAT_STEPS.min(fit) / 60 * 60)
}

/// The standard preset's reason for `steps`: the pilot's flat-from step, or the budget's cap.
fn standard_steps_chosen_by(steps: u64) -> String {
    let pilot = format!(
        "the maze2d pilot's curves are flat from step {PILOT_FLAT_STEPS} (the latest of its five \
         methods by eval::plateau; docs/results/maze2d-pilot.md)"
    );
    if steps == PILOT_FLAT_STEPS {
        pilot
    } else {
        format!(
            "{pilot}; {steps}, the most (in multiples of 60) that fit fifteen runs in eight \
             hours on two cores"
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn standard_keeps_the_paper_protocol_and_fits_every_problem_in_eight_hours() {
        for problem in [
            "maze2d",
            "cheetah-vel",
            "ant-dir",
            "ml1-reach",
            "ml1-push",
            "ml1-pick-place",
        ] {
            let p = Preset::named("standard", problem).unwrap();
            let paper = Preset::paper();
            assert_eq!(
                (
                    p.hidden,
                    p.layers,
                    p.batch_per_task,
                    p.test_episodes,
                    &p.seeds
                ),
                (
                    paper.hidden,
                    paper.layers,
                    paper.batch_per_task,
                    paper.test_episodes,
                    &paper.seeds
                )
            );
            let steps = p.iterations.unwrap() * p.steps_per_iter;
            assert!(
                (100..=PILOT_FLAT_STEPS).contains(&steps),
                "{problem}: {steps}"
            );
            assert_eq!(p.iterations.unwrap() % p.eval_every, 0, "{problem}");
            let points = p.iterations.unwrap() / p.eval_every;
            assert!(
                points as usize >= eval::plateau::MIN_POINTS,
                "{problem}: {points}"
            );
            let (step_s, eval_s) = run_cost(problem).unwrap();
            let wall = STANDARD_RUNS * (steps as f64 * step_s + eval_s);
            assert!(wall <= STANDARD_BUDGET_S, "{problem}: {wall} s");
            // every standard problem's budget caps the pilot's step, and the report says so
            assert!(
                p.steps_chosen_by.contains("flat from step 1600")
                    && p.steps_chosen_by.contains(&format!("; {steps}, the most")),
                "{problem}: {}",
                p.steps_chosen_by
            );
        }
        let err = Preset::named("standard", "ml10").unwrap_err().to_string();
        assert!(
            err.contains("ml10") && err.contains("eight-hour") && err.contains("450 training"),
            "{err}"
        );
        let err = Preset::named("standard", "ml1-door")
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("ml1-door") && !err.contains("450 training"),
            "{err}"
        );
    }
}

//! One training run: fit one prompted DT variant on a dataset's training tasks (`mpdt train`).

use std::path::{Path, PathBuf};

use anyhow::Context;
use clap::Args;
use data_gen::{Dataset, StateStatsSource};
use eval::Method;
use model::{
    AdamWConfig, Checkpoint, DecisionTransformer, EvalHook, ModelConfig, Policy, Precision,
    PromptKind, StateStats, TrainConfig, train_with_eval,
};
use physics_envs::seeding::derive_seed;
use physics_envs::{PaperDefaults, Split};
use serde::{Deserialize, Serialize};

use super::evaluate::EvalInputs;
use super::paper;
use super::progress::bar;

/// Options of a training run (`mpdt train`'s flags). Unset options take the paper's value for
/// the dataset's problem; [`TrainOptions::defaults`] gives the command's defaults.
#[derive(Debug, Clone, Args)]
pub struct TrainOptions {
    /// Dataset directory written by `mpdt gen`.
    #[arg(long)]
    pub data: PathBuf,
    /// The expert dataset whose R_expert, R_random and target returns score a run on medium or
    /// random data (default: `expert/` beside `--data` in a generation root; the paper
    /// author's references always come from the expert data).
    #[arg(long)]
    pub refs: Option<PathBuf>,
    /// The prompting method.
    #[arg(long)]
    pub method: Method,
    /// Learned prompt length L = 3n (task-learned-dt: 0 gives task-dt; default: the paper's).
    #[arg(long)]
    pub prompt_len: Option<usize>,
    /// Trajectory-DT prompt steps H per episode (default: the paper's).
    #[arg(long)]
    pub prompt_steps: Option<usize>,
    /// Trajectory-DT prompt episodes J.
    #[arg(long)]
    pub prompt_episodes: Option<usize>,
    /// Iterations (default: 6000; 15500 for ml10).
    #[arg(long)]
    pub iters: Option<u64>,
    /// Gradient steps per iteration.
    #[arg(long, default_value_t = 10)]
    pub steps_per_iter: u64,
    /// Segments per training task per gradient step.
    #[arg(long, default_value_t = 16)]
    pub batch_per_task: usize,
    /// Seed of initialisation, sampling and dropout.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Peak learning rate (default: 1e-3 for a learned prompt of length 30, else 1e-4).
    #[arg(long)]
    pub lr: Option<f64>,
    /// Linear warm-up steps (default: the paper's 10⁴ of 6·10⁴ steps, the same fraction of a
    /// shorter schedule).
    #[arg(long)]
    pub warmup: Option<u64>,
    /// Embedding size H.
    #[arg(long, default_value_t = 128)]
    pub hidden: usize,
    /// Transformer blocks.
    #[arg(long, default_value_t = 3)]
    pub layers: usize,
    /// Attention heads.
    #[arg(long, default_value_t = 1)]
    pub heads: usize,
    /// Context length K in steps.
    #[arg(long, default_value_t = 20)]
    pub context: usize,
    /// Dropout probability.
    #[arg(long, default_value_t = 0.1)]
    pub dropout: f64,
    /// Where the state normalisation comes from: training tasks only (default; no test-task
    /// data reaches training) or all tasks (the reference's `average_state_mean`, which uses
    /// test-task states).
    #[arg(long, value_enum, default_value_t = StateStatsSource::TrainTasks)]
    pub state_stats: StateStatsSource,
    /// Write a checkpoint every this many iterations.
    #[arg(long, default_value_t = 100)]
    pub checkpoint_every: u64,
    /// Arithmetic of the linear and attention products: f32 (the exact reference), bf16
    /// (bf16 operands, f32 accumulation, everything else f32; the AVX512-BF16 kernel where the
    /// CPU has it) or auto (f32 for now, so that a study resumed on another machine keeps one
    /// kernel).
    #[arg(long, value_enum, default_value_t = Precision::F32)]
    pub precision: Precision,
    /// Evaluate zero-shot on the test tasks every this many iterations (0: never); the
    /// results go into `metrics.jsonl` under "eval" (the learning curves).
    #[arg(long, default_value_t = 0)]
    pub eval_every: u64,
    /// Episodes per task of those evaluations.
    #[arg(long, default_value_t = eval::DEFAULT_EPISODES_PER_TASK)]
    pub eval_episodes: usize,
    /// Run directory (re-running the same command resumes it).
    #[arg(long)]
    pub out: PathBuf,
}

/// What `config.toml` of a run records: where the data came from, plus the trainer's config.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunConfig {
    /// Dataset directory.
    pub data: PathBuf,
    /// The expert dataset of the score references, when `data` is of another quality.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub refs: Option<PathBuf>,
    /// Problem id of the dataset.
    pub problem: String,
    /// Where the state statistics came from.
    pub state_stats: StateStatsSource,
    /// Iterations between test-split evaluations during training (0: none).
    pub eval_every: u64,
    /// Episodes per task of those evaluations.
    pub eval_episodes: usize,
    /// The trainer's configuration.
    pub train: TrainConfig,
    /// The git commit of the build that started the run ([`data_gen::BUILD_COMMIT`]; absent
    /// in runs started before it was recorded). A resumed run keeps it; it is not a setting.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub build_commit: Option<String>,
    /// The kernel the DT's products ran on when the run started and the CPU features it was
    /// chosen from ([`run_kernel`]; absent in runs started before it was recorded), so a report
    /// says what trained the run rather than what the CPU writing the report would pick. A
    /// resumed run keeps it; it is not a setting.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kernel: Option<String>,
}

/// What [`RunConfig::kernel`] records for `precision` on this CPU: `KERNEL (CPU features)`.
pub fn run_kernel(precision: Precision) -> String {
    format!(
        "{} ({})",
        precision.resolve().name(),
        model::CpuFeatures::detect().names()
    )
}

/// The run's configuration file.
pub fn config_path(run: &Path) -> PathBuf {
    run.join("config.toml")
}

/// Reads `RUN/config.toml`.
pub fn load_run_config(run: &Path) -> anyhow::Result<RunConfig> {
    let path = config_path(run);
    let text =
        std::fs::read_to_string(&path).with_context(|| format!("reading {}", path.display()))?;
    toml::from_str(&text).with_context(|| format!("parsing {}", path.display()))
}

/// The prompt variant of a method under the problem's defaults.
pub fn prompt_kind(
    method: Method,
    paper: &PaperDefaults,
    args: &TrainOptions,
) -> anyhow::Result<PromptKind> {
    let learned = args.prompt_len.unwrap_or(paper.learned_prompt_len);
    let (j, h) = (paper.trajectory_episodes, paper.trajectory_steps);
    Ok(match method {
        Method::Dt => PromptKind::Dt,
        Method::TaskDt => PromptKind::TaskDt,
        Method::TaskLearnedDt => PromptKind::task_learned_from_len(learned)?,
        Method::PureLearnedDt => PromptKind::pure_learned_from_len(learned)?,
        Method::Layout(layout) => PromptKind::layout_from_len(layout, learned)?,
        Method::TrajectoryDt => PromptKind::TrajectoryDt {
            episodes: args.prompt_episodes.unwrap_or(j),
            steps: args.prompt_steps.unwrap_or(h),
        },
    })
}

impl TrainOptions {
    /// The command's defaults for `data` and `out`, as clap would fill them.
    pub fn defaults(data: PathBuf, out: PathBuf) -> Self {
        let mut args = <Self as clap::FromArgMatches>::from_arg_matches(
            &<Self as clap::Args>::augment_args(clap::Command::new("train"))
                .no_binary_name(true)
                .get_matches_from(["--data", "_", "--method", "dt", "--out", "_"]),
        )
        .expect("the defaults parse");
        args.data = data;
        args.out = out;
        args
    }
}

/// Builds the run configuration from the arguments and the dataset, refusing data simulated
/// with another physics revision than this build's.
pub fn run_config(args: &TrainOptions, dataset: &Dataset) -> anyhow::Result<RunConfig> {
    let m = dataset.manifest();
    let problem = physics_envs::problem(&m.problem)?;
    let spec = problem.spec();
    m.check_physics(spec, dataset.dir())?;
    let prompt = prompt_kind(args.method, &spec.paper, args)?;
    let model = ModelConfig::new(m.obs_dim, m.act_dim, m.task_dim)
        .hidden(args.hidden)
        .layers(args.layers)
        .heads(args.heads)
        .context(args.context)
        .dropout(args.dropout)
        .prompt(prompt);
    model.validate()?;
    let lr = args
        .lr
        .unwrap_or(paper::learning_rate(prompt.learned_tokens() * 3));
    let iterations = args.iters.unwrap_or(spec.paper.iterations);
    let optim = AdamWConfig {
        lr,
        warmup_steps: args
            .warmup
            .unwrap_or(paper::warmup_steps(iterations * args.steps_per_iter)),
        ..AdamWConfig::default()
    };
    let train = TrainConfig::new(model)
        .seed(args.seed)
        .iterations(iterations)
        .steps_per_iter(args.steps_per_iter)
        .batch_per_task(args.batch_per_task)
        .optim(optim)
        .rtg_scale(spec.rtg_scale)
        .checkpoint_every(args.checkpoint_every)
        .precision(args.precision);
    Ok(RunConfig {
        data: args.data.clone(),
        refs: references(args, dataset)?,
        problem: m.problem.clone(),
        state_stats: args.state_stats,
        eval_every: args.eval_every,
        eval_episodes: args.eval_episodes,
        train,
        build_commit: Some(data_gen::BUILD_COMMIT.to_string()),
        kernel: Some(run_kernel(args.precision)),
    })
}

/// The expert dataset that scores a run on `dataset`: none for expert data, else `--refs` or
/// the `expert/` beside the data in a generation root.
fn references(args: &TrainOptions, dataset: &Dataset) -> anyhow::Result<Option<PathBuf>> {
    let quality = &dataset.manifest().quality;
    if quality == "expert" {
        anyhow::ensure!(
            args.refs.is_none(),
            "--refs: {} is expert data, which is its own reference",
            args.data.display()
        );
        return Ok(None);
    }
    let sibling = args.data.parent().map(|root| root.join("expert"));
    match (&args.refs, sibling) {
        (Some(dir), _) => Ok(Some(dir.clone())),
        (None, Some(dir)) if dir.join(data_gen::dataset::MANIFEST).exists() => Ok(Some(dir)),
        _ => anyhow::bail!(
            "{}: {quality} data are scored against an expert dataset's returns; pass it with \
             --refs (none found beside the data)",
            args.data.display()
        ),
    }
}

/// Writes `config.toml` for a new run, or checks that a resumed run was started the same way.
pub fn prepare_run_dir(run: &Path, config: &RunConfig) -> anyhow::Result<()> {
    std::fs::create_dir_all(run).with_context(|| format!("creating {}", run.display()))?;
    let path = config_path(run);
    if path.exists() {
        let existing = check_settings(run, config)?;
        if let (Some(then), Some(now)) = (&existing.kernel, &config.kernel)
            && then != now
        {
            eprintln!(
                "warning: {} started on {then} and resumes on {now}: its weights are no longer \
                 those of one kernel",
                run.display()
            );
        }
        return Ok(());
    }
    let text = toml::to_string(config).context("serialising the run configuration")?;
    data_gen::dataset::write_atomic(&path, text.as_bytes())?;
    Ok(())
}

/// Reads `RUN/config.toml` and checks that it holds the settings of `config` (the build and
/// kernel that started the run are records, not settings), so a run is never resumed, or
/// counted as finished, under other options than it was started with.
pub fn check_settings(run: &Path, config: &RunConfig) -> anyhow::Result<RunConfig> {
    let existing = load_run_config(run)?;
    let settings = RunConfig {
        build_commit: existing.build_commit.clone(),
        kernel: existing.kernel.clone(),
        ..config.clone()
    };
    anyhow::ensure!(
        existing == settings,
        "{} was started with different settings; use a new --out or the original options",
        config_path(run).display()
    );
    Ok(existing)
}

/// Checks that the run was trained on `dataset`: the manifest kept in `RUN/eval-data` lists
/// the same files with the same sha256 sums. A finished run carried to another machine
/// without its data (`scripts/carry_runs.sh`) is thus only counted where the data
/// regenerated from the seed are the same bytes.
pub fn check_trained_on(run: &Path, dataset: &Dataset) -> anyhow::Result<()> {
    let kept = Dataset::open(eval_data_path(run))?;
    let (kept, here) = (&kept.manifest().tasks, &dataset.manifest().tasks);
    for (then, now) in kept.iter().zip(here) {
        anyhow::ensure!(
            then.index == now.index && then.sha256 == now.sha256,
            "{}: trained on other data than {} (task {}: {} {} there, {} {} here); \
             regenerate the data with the run's build or remove the run",
            run.display(),
            dataset.dir().display(),
            now.index,
            then.file,
            then.sha256,
            now.file,
            now.sha256
        );
    }
    anyhow::ensure!(
        kept.len() == here.len(),
        "{}: trained on {} tasks, {} has {}",
        run.display(),
        kept.len(),
        dataset.dir().display(),
        here.len()
    );
    Ok(())
}

/// Seed of the evaluations during training; each round's seed is derived from it and the
/// iteration, so a resumed run writes the same lines and every round draws fresh episodes and,
/// for Trajectory-DT, a fresh prompt per task (the author's `get_prompt_eval` draws one per
/// task at every evaluation round).
pub const TRAINING_EVAL_SEED: u64 = 0;

/// The evaluation seed of the round at iteration `iter` during training.
pub fn training_eval_seed(iter: u64) -> u64 {
    derive_seed(TRAINING_EVAL_SEED, &[iter])
}

/// `RUN/eval-data`: the dataset's manifest and (Trajectory-DT) prompt sets, copied when the
/// run starts, so `mpdt eval --run RUN` works wherever the run directory is moved.
pub fn eval_data_path(run: &Path) -> PathBuf {
    run.join("eval-data")
}

/// `RUN/eval-refs`: the manifest of the expert dataset that scores a run on other data
/// ([`RunConfig::refs`]), copied when the run starts.
pub fn eval_refs_path(run: &Path) -> PathBuf {
    run.join("eval-refs")
}

/// Trains (or resumes) the run in `out` described by `config`, evaluating on the test split
/// every `config.eval_every` iterations.
pub fn train_run(config: &RunConfig, out: &Path) -> anyhow::Result<Checkpoint> {
    prepare_run_dir(out, config)?;
    let dataset = Dataset::open(&config.data)?;
    let refs = config.refs.as_ref().map(Dataset::open).transpose()?;
    let kept = eval_data_path(out);
    if !kept.join(data_gen::dataset::MANIFEST).exists() {
        let prompts = config.train.model.prompt.prompt_steps() > 0;
        dataset.copy_for_evaluation(&kept, prompts)?;
    }
    if let Some(refs) = &refs {
        let problem = physics_envs::problem(&config.problem)?;
        refs.manifest().check_physics(problem.spec(), refs.dir())?;
        let kept = eval_refs_path(out);
        if !kept.join(data_gen::dataset::MANIFEST).exists() {
            refs.copy_for_evaluation(&kept, false)?;
        }
    }
    let (tasks, stats) = dataset.training_set(config.state_stats)?;
    let hook = if config.eval_every > 0 {
        let trajectory = config.train.model.prompt.prompt_steps() > 0;
        let inputs = EvalInputs::load(&dataset, refs.as_ref(), Split::Test, trajectory)?;
        let (problem, episodes, train_cfg) = (
            config.problem.clone(),
            config.eval_episodes,
            config.train.clone(),
        );
        Some(EvalHook {
            every: config.eval_every,
            run: Box::new(
                move |iter, model: &DecisionTransformer<f32>, stats: &StateStats| {
                    let policy = Policy::new(model.clone(), stats.clone(), train_cfg.clone());
                    let results = inputs
                        .evaluate(
                            &problem,
                            policy,
                            episodes,
                            training_eval_seed(iter),
                            &mut (),
                        )
                        .map_err(|e| format!("{e:#}"))?;
                    serde_json::to_value(&results).map_err(|e| e.to_string())
                },
            ),
        })
    } else {
        None
    };
    let total = config.train.iterations;
    let method = config.train.model.prompt.method().id();
    let progress = bar(total, &format!("{} {method}", out.display()));
    let checkpoint = train_with_eval(&config.train, out, &tasks, &stats, hook, |m| {
        progress.set_position(m.iter);
        let score = m
            .eval
            .as_ref()
            .and_then(|e| e["normalized_score_mean"].as_f64());
        if let Some(score) = score {
            progress.println(format!(
                "{method} iter {}: zero-shot normalised score {score:.2}",
                m.iter
            ));
        }
        if progress.is_hidden() && (m.iter % 100 == 0 || m.iter == total) {
            eprintln!(
                "{method} iter {:>6}  step {:>7}  loss {:.5}  lr {:.2e}  grad {:.3}  {:.0} tok/s",
                m.iter, m.step, m.loss, m.lr, m.grad_norm, m.tokens_per_sec
            );
        }
    })
    .with_context(|| format!("training {}", out.display()))?;
    progress.finish_and_clear();
    Ok(checkpoint)
}

#[cfg(test)]
mod tests {
    use data_gen::{GenConfig, Quality, generate};
    use indicatif::ProgressBar;
    use physics_envs::mutation::Mutator;

    use super::*;

    /// `config.toml` under seeded byte mutations: every mutated file is an error naming it or
    /// a configuration, never a panic.
    #[test]
    fn config_toml_mutations_give_errors_not_panics() {
        let root = tempfile::tempdir().unwrap();
        let data = root.path().join("d");
        let cfg = GenConfig::new("maze2d", Quality::Expert)
            .episodes(1)
            .prompt_episodes(1)
            .random_episodes(1);
        generate(&cfg, &data, &ProgressBar::hidden()).unwrap();
        let dataset = Dataset::open(&data).unwrap();
        let args = TrainOptions {
            method: Method::TaskLearnedDt,
            ..TrainOptions::defaults(data.clone(), root.path().join("run"))
        };
        let config = run_config(&args, &dataset).unwrap();
        let run = root.path().join("run");
        prepare_run_dir(&run, &config).unwrap();
        assert_eq!(load_run_config(&run).unwrap(), config);
        assert_eq!(config.build_commit.as_deref(), Some(data_gen::BUILD_COMMIT));
        let text = std::fs::read(config_path(&run)).unwrap();

        // Another build (or CPU) resumes the run and the file keeps the commit and kernel that
        // started it; other settings are refused.
        assert_eq!(
            config.kernel.as_deref(),
            Some(run_kernel(config.train.precision).as_str())
        );
        let other_build = RunConfig {
            build_commit: Some("0000000".into()),
            kernel: Some("amx (amx_bf16)".into()),
            ..config.clone()
        };
        prepare_run_dir(&run, &other_build).unwrap();
        assert_eq!(std::fs::read(config_path(&run)).unwrap(), text);
        let other_seed = RunConfig {
            train: config.train.clone().seed(2),
            ..config.clone()
        };
        assert!(prepare_run_dir(&run, &other_seed).is_err());
        Mutator::new(text, 0x70e1).each_case("config.toml", 3000, |_, mutated| {
            std::fs::write(config_path(&run), mutated).unwrap();
            if let Err(e) = load_run_config(&run) {
                assert!(format!("{e:#}").contains("config.toml"), "{e:#}");
            }
        });
    }

    /// A finished run is counted only on the data it was trained on: the manifest kept in
    /// `RUN/eval-data` must list the dataset's own files and sums.
    #[test]
    fn a_run_is_tied_to_the_data_it_was_trained_on() {
        let root = tempfile::tempdir().unwrap();
        let dataset = |name: &str, seed: u64| {
            let dir = root.path().join(name);
            let cfg = GenConfig::new("maze2d", Quality::Expert)
                .episodes(1)
                .prompt_episodes(1)
                .random_episodes(1)
                .seed(seed);
            generate(&cfg, &dir, &ProgressBar::hidden()).unwrap();
            Dataset::open(&dir).unwrap()
        };
        let (same, other) = (dataset("a", 1), dataset("b", 2));
        let run = root.path().join("run");
        same.copy_for_evaluation(&eval_data_path(&run), false)
            .unwrap();
        check_trained_on(&run, &same).unwrap();
        let regenerated = dataset("a-again", 1);
        check_trained_on(&run, &regenerated).unwrap();
        let err = format!("{:#}", check_trained_on(&run, &other).unwrap_err());
        assert!(
            err.contains("trained on other data") && err.contains("run"),
            "{err}"
        );
        let empty = root.path().join("no-run");
        let err = format!("{:#}", check_trained_on(&empty, &same).unwrap_err());
        assert!(err.contains("manifest.json"), "{err}");
    }
}

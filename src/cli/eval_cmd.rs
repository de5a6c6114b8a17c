//! `mpdt eval`: a trained run evaluated on unseen (test) or seen (train) tasks through
//! [`mpdt::study::evaluate`], optionally filmed.

use std::path::PathBuf;

use anyhow::Context;
use clap::Args;
use data_gen::Dataset;
use eval::record::{RecordChoice, Recorder};
use model::{Policy, Precision};
use physics_envs::Split;

use eval::EvalResults;
use mpdt::study::evaluate::{EvalInputs, save_results};
use mpdt::study::train::{eval_data_path, eval_refs_path, load_run_config};

/// Options of `mpdt eval`.
#[derive(Debug, Args)]
pub struct EvalArgs {
    /// Run directory written by `mpdt train`.
    #[arg(long)]
    run: PathBuf,
    /// The dataset to read the tasks, score references and prompts from (default: the run's
    /// own copy in `RUN/eval-data`, else the dataset it was trained on).
    #[arg(long)]
    data: Option<PathBuf>,
    /// The expert dataset whose references score a run trained on medium or random data
    /// (default: the run's copy in `RUN/eval-refs`, else the `--refs` it was trained with).
    #[arg(long)]
    refs: Option<PathBuf>,
    /// The tasks: test (unseen, zero-shot) or train (seen).
    #[arg(long, value_enum, default_value_t = Split::Test)]
    split: Split,
    /// Episodes per task.
    #[arg(long, default_value_t = eval::DEFAULT_EPISODES_PER_TASK)]
    episodes: usize,
    /// Evaluation seed (independent of the training seed).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Arithmetic of the DT's products (default: the precision the run was trained with).
    #[arg(long, value_enum)]
    precision: Option<Precision>,
    /// Print the results as JSON.
    #[arg(long)]
    json: bool,
    /// Write an animated GIF of each recorded episode into this directory (the scored
    /// episodes themselves, drawn through the problem's cameras).
    #[arg(long, value_name = "DIR")]
    record: Option<PathBuf>,
    /// With `--record`: the first this many episodes of each task.
    #[arg(long, default_value_t = 1, requires = "record")]
    record_episodes: usize,
    /// With `--record`: only these task indices (default: every evaluated task).
    #[arg(long, value_delimiter = ',', requires = "record")]
    record_tasks: Option<Vec<usize>>,
}

/// Prints a per-task table.
pub fn print_table(results: &EvalResults) {
    println!("task  param           return_mean  normalized  success");
    for t in &results.per_task {
        println!(
            "{:>4}  {:<14}  {:>11.2}  {:>10.2}  {:>7.2}",
            t.index,
            format!("{:?}", t.param),
            t.return_mean,
            t.normalized_score,
            t.success_rate
        );
    }
    println!(
        "{} split: mean normalised score {:.2} (± {:.2} over tasks), success {:.2}",
        results.split,
        results.normalized_score_mean,
        results.normalized_score_std,
        results.success_rate_mean
    );
}

/// Checks that `--record` asks for episodes the evaluation runs: at least one, no more than
/// `episodes` per task, tasks of the evaluated split.
fn check_record_choice(
    choice: &RecordChoice,
    evaluated: &[usize],
    episodes: usize,
    split: Split,
) -> anyhow::Result<()> {
    anyhow::ensure!(
        (1..=episodes).contains(&choice.episodes),
        "--record-episodes {}: the evaluation runs {episodes} episodes per task",
        choice.episodes
    );
    for t in choice.tasks.iter().flatten() {
        anyhow::ensure!(
            evaluated.contains(t),
            "--record-tasks: task {t} is not a {split} task (they are {evaluated:?})"
        );
    }
    Ok(())
}

/// Evaluates the run's final checkpoint and stores the results.
pub fn run(args: &EvalArgs) -> anyhow::Result<()> {
    let split = args.split;
    let config = load_run_config(&args.run)?;
    let kept = eval_data_path(&args.run);
    let data = match &args.data {
        Some(dir) => dir.clone(),
        None if kept.join(data_gen::dataset::MANIFEST).exists() => kept,
        None => config.data.clone(),
    };
    let dataset = Dataset::open(&data)?;
    let kept_refs = eval_refs_path(&args.run);
    let refs = match &args.refs {
        Some(dir) => Some(dir.clone()),
        None if kept_refs.join(data_gen::dataset::MANIFEST).exists() => Some(kept_refs),
        None => config.refs.clone(),
    };
    let refs = refs.map(Dataset::open).transpose()?;
    // `mpdt train` checked them when the run started; the data may have been regenerated since
    let spec = physics_envs::problem(&config.problem)?;
    for d in std::iter::once(&dataset).chain(&refs) {
        d.manifest().check_physics(spec.spec(), d.dir())?;
    }
    let checkpoint = args.run.join("checkpoint.safetensors");
    let mut policy =
        Policy::load(&checkpoint).with_context(|| format!("loading {}", checkpoint.display()))?;
    if let Some(precision) = args.precision {
        policy.model.kernel = precision.resolve();
    }
    let kernel = policy.model.kernel;
    let trajectory = policy.model.config.prompt.prompt_steps() > 0;
    let inputs = EvalInputs::load(&dataset, refs.as_ref(), split, trajectory)?;
    let mut recorder = match &args.record {
        Some(dir) => {
            let choice = RecordChoice {
                episodes: args.record_episodes,
                tasks: args.record_tasks.clone(),
            };
            check_record_choice(&choice, &inputs.task_indices(), args.episodes, split)?;
            let label = config.train.model.prompt.method().display_name();
            Some(Recorder::new(spec.spec(), label, dir, choice))
        }
        None => None,
    };
    let results = inputs.evaluate(
        &config.problem,
        policy,
        args.episodes,
        args.seed,
        &mut recorder,
    )?;
    save_results(&args.run, &results)?;
    eprintln!("{}: products on {}", checkpoint.display(), kernel.name());
    for r in recorder.iter().flat_map(Recorder::recordings) {
        eprintln!(
            "recorded task {} episode {} ({} frames, return {:.2}): {}",
            r.task,
            r.episode,
            r.frames,
            r.outcome.ret,
            r.path.display()
        );
    }
    if args.json {
        println!("{}", serde_json::to_string(&results)?);
    } else {
        print_table(&results);
    }
    Ok(())
}

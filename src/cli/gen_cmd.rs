//! `mpdt gen`: generate a problem's dataset.

use std::path::PathBuf;

use anyhow::Context;
use clap::Args;
use data_gen::{
    GenConfig, GenReport, Quality, RolloutSizes, SacGenConfig, generate, generate_sac,
    learns_with_sac,
};
use physics_envs::{EpisodeEnd, RewardVariant};

use mpdt::study::progress::{bar, sac_bars};

/// Options of `mpdt gen`.
#[derive(Debug, Args)]
pub struct GenArgs {
    /// Problem id (see `mpdt info`).
    #[arg(long = "env", value_parser = mpdt::study::problem_id_parser())]
    env: String,
    /// Data quality; `all` for cheetah-vel and ant-dir. Medium and expert locomotion data are
    /// slices of SAC learners' episode streams; then `--out` is a root holding `streams/`
    /// (checkpoints: re-running resumes) and one dataset per quality (`random/`, `medium/`,
    /// `expert/`).
    #[arg(long, value_enum, default_value_t = GenQuality::Expert)]
    quality: GenQuality,
    /// SAC preset for locomotion medium/expert data: default (CleanRL SAC; per-task mode 100k
    /// steps per task, multi-task mode 25k) or quick (seconds; for tests).
    #[arg(long, default_value = "default", value_parser = SacGenConfig::PRESETS)]
    preset: String,
    /// How SAC learners share the tasks: multi-task (goal-conditioned learners, the task
    /// parameter appended to the observation; see --learners) or per-task (one single-task
    /// learner per task, as the references' data were made).
    #[arg(long, default_value = "multi-task", value_parser = SacGenConfig::MODES)]
    sac_mode: String,
    /// Goal-conditioned learners in multi-task mode, each over every N-th task. A setting, not
    /// a thread count: the data depend on it.
    #[arg(long, default_value_t = 2)]
    learners: usize,
    /// Override the SAC training steps per task.
    #[arg(long)]
    steps_per_task: Option<u64>,
    /// Checkpoint each task's SAC learner every this many environment steps (at the end of
    /// an episode); a killed run resumes from the last checkpoints.
    #[arg(long, default_value_t = 10_000)]
    checkpoint_every: u64,
    /// Episodes per task; default: the paper's (999 cheetah-vel, 1000 ant-dir, 100 the
    /// others). For SAC data, the size of the rollouts (see --sac-datasets).
    #[arg(long)]
    episodes: Option<usize>,
    /// Episodes per task in the separate Trajectory-DT prompt set; default: the paper's (5).
    #[arg(long)]
    prompt_episodes: Option<usize>,
    /// How SAC medium and expert datasets are made: rollouts (of the learners' policy
    /// snapshots, the paper's size; the default preset's) or windows (20 + 5 consecutive
    /// episodes of each learner's own stream; the quick preset's and per-task mode's).
    #[arg(long, value_enum)]
    sac_datasets: Option<SacDatasets>,
    /// Uniform-random episodes per task behind R_random of the normalised score.
    #[arg(long, default_value_t = 100)]
    random_episodes: usize,
    /// Seed fixing every episode.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Reward variant: sparse or dense (maze2d), dense or delayed (cheetah-vel, ant-dir: the
    /// episode's return at its last step, zero elsewhere; SAC still learns from the dense
    /// reward); default: the problem's own.
    #[arg(long, value_enum)]
    reward: Option<RewardVariant>,
    /// How episodes end: success (the first success ends it; the default for Meta-World, as
    /// the paper author's copy does) or time-limit; default: the problem's own. Evaluation
    /// follows the dataset's choice.
    #[arg(long, value_enum)]
    episode_end: Option<EpisodeEnd>,
    /// Output dataset directory (replaced atomically if it holds a dataset).
    #[arg(long)]
    out: PathBuf,
}

/// `--sac-datasets`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum SacDatasets {
    /// Rollouts of the learners' policy snapshots (`data_gen::sac_rollouts`).
    Rollouts,
    /// Windows of the learners' streams (`data_gen::sac_stream`).
    Windows,
}

/// `--quality`: one of the paper's three, or all three of a SAC stream.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum GenQuality {
    /// The problem's expert: scripted, or a SAC learner's final policy.
    Expert,
    /// A SAC learner's policy half-way between random and expert.
    Medium,
    /// Uniform-random actions.
    Random,
    /// Random, medium and expert from one set of SAC streams (cheetah-vel, ant-dir).
    All,
}

impl GenQuality {
    /// The qualities asked for.
    fn qualities(self) -> Vec<Quality> {
        match self {
            GenQuality::Expert => vec![Quality::Expert],
            GenQuality::Medium => vec![Quality::Medium],
            GenQuality::Random => vec![Quality::Random],
            GenQuality::All => vec![Quality::Random, Quality::Medium, Quality::Expert],
        }
    }
}

/// Whether `--quality` on `env` asks for SAC learner data.
fn uses_sac(env: &str, quality: GenQuality) -> anyhow::Result<bool> {
    Ok(learns_with_sac(physics_envs::problem(env)?.spec()) && quality != GenQuality::Random)
}

/// Runs the generation and prints a per-task summary.
pub fn run(args: &GenArgs) -> anyhow::Result<()> {
    let reward = args.reward;
    if uses_sac(&args.env, args.quality)? {
        return run_sac(args, reward);
    }
    let [quality] = args.quality.qualities()[..] else {
        anyhow::bail!(
            "--quality all needs a problem whose data come from SAC learners (cheetah-vel, ant-dir); {} has one expert",
            args.env
        );
    };
    let paper = physics_envs::problem(&args.env)?.spec().paper;
    let mut cfg = GenConfig::new(&args.env, quality)
        .episodes(args.episodes.unwrap_or(paper.trajectories))
        .prompt_episodes(args.prompt_episodes.unwrap_or(paper.prompt_trajectories))
        .random_episodes(args.random_episodes)
        .seed(args.seed);
    if let Some(r) = reward {
        cfg = cfg.reward(r);
    }
    if let Some(end) = args.episode_end {
        cfg = cfg.episode_end(end);
    }
    let progress = bar(0, "episodes");
    let report = generate(&cfg, &args.out, &progress)
        .with_context(|| format!("mpdt gen --env {}", args.env))?;
    progress.finish_and_clear();
    print_report(&report);
    Ok(())
}

/// SAC medium/expert/all data for a locomotion problem.
fn run_sac(args: &GenArgs, reward: Option<RewardVariant>) -> anyhow::Result<()> {
    let qualities = args.quality.qualities();
    let mut cfg = SacGenConfig::preset(&args.env, &args.preset, &args.sac_mode, args.learners)?
        .seed(args.seed)
        .checkpoint_every(args.checkpoint_every);
    if let Some(steps) = args.steps_per_task {
        cfg = cfg.steps_per_task(steps);
    }
    match args.sac_datasets {
        Some(SacDatasets::Windows) => cfg = cfg.rollouts(None),
        Some(SacDatasets::Rollouts) if cfg.rollouts.is_none() => {
            let sizes = RolloutSizes::paper(&args.env, args.random_episodes)?;
            cfg = cfg.rollouts(Some(sizes));
        }
        _ => {}
    }
    if let Some(sizes) = cfg.rollouts.as_mut() {
        sizes.episodes = args.episodes.unwrap_or(sizes.episodes);
        sizes.prompt_episodes = args.prompt_episodes.unwrap_or(sizes.prompt_episodes);
        sizes.random_episodes = args.random_episodes;
    } else if args.episodes.is_some() || args.prompt_episodes.is_some() {
        anyhow::bail!(
            "--episodes and --prompt-episodes size SAC rollout datasets; stream windows have the \
             preset's size (20 + 5 per task, quick 2 + 1)"
        );
    }
    if let Some(r) = reward {
        cfg = cfg.reward(r);
    }
    let progress = sac_bars();
    let reports = generate_sac(&cfg, &qualities, &args.out, &progress)
        .with_context(|| format!("mpdt gen --env {}", args.env))?;
    progress.steps.finish_and_clear();
    progress.tasks.finish_and_clear();
    for report in &reports {
        print_report(report);
    }
    Ok(())
}

fn print_report(report: &GenReport) {
    let m = &report.manifest;
    println!(
        "task  split  param           mean_len  return_mean  return_max  random_return  success"
    );
    for t in &m.tasks {
        println!(
            "{:>4}  {:<5}  {:<14}  {:>8.1}  {:>11.2}  {:>10.2}  {:>13.2}  {:>7.2}",
            t.index,
            t.split.to_string(),
            format!("{:?}", t.param),
            t.transitions as f64 / t.episodes.max(1) as f64,
            t.return_mean,
            t.return_max,
            t.random_return,
            t.success_rate
        );
    }
    let solved = report
        .solved_rate
        .map(|r| format!(", expert solved {:.1} % of episodes", 100.0 * r))
        .unwrap_or_default();
    if report.resumed_tasks > 0 {
        println!(
            "resumed: {} of {} tasks were finished by an earlier run of this command",
            report.resumed_tasks,
            m.tasks.len()
        );
    }
    println!(
        "wrote {} ({} tasks x {} episodes, {} {} reward, episodes end at {}{solved}) in {:.1} s, {:.0} env steps/s",
        report.dir.display(),
        m.tasks.len(),
        m.episodes_per_task,
        m.quality,
        m.reward,
        m.episode_end,
        report.seconds,
        report.env_steps as f64 / report.seconds
    );
}

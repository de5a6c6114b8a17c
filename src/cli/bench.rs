//! `mpdt bench ...`: throughput measurements that print JSON. Benchmarks, not tests: the
//! numbers in docs/performance.md come from here.

use std::time::Instant;

use clap::{Args, Subcommand};
use data_gen::{Dataset, GenConfig, Quality, generate};
use eval::Method;
use model::Precision;
use physics_envs::{Split, problem};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::json;

use mpdt::study::EvalInputs;
use mpdt::study::{TrainOptions, run_config};

/// The benchmarks.
#[derive(Debug, Subcommand)]
pub enum BenchCommand {
    /// Environment steps per second under uniform random actions.
    Env(BenchEnvArgs),
    /// One DT training step (forward + backward + clip + AdamW) and batched inference, at the
    /// configurations of the PyTorch DT-step benchmark it is compared with.
    Train(BenchTrainArgs),
    /// A full batched zero-shot evaluation (every test task × episodes, model inference
    /// included), in environment steps per second.
    Eval(BenchEvalArgs),
    /// SAC updates per second (critic, actor and temperature steps of CleanRL's schedule) at
    /// the locomotion datasets' network size, on a buffer of random transitions.
    Sac(BenchSacArgs),
}

/// Options of `mpdt bench sac`.
#[derive(Debug, Args)]
pub struct BenchSacArgs {
    /// Observation length (cheetah-vel: 20, ant-dir: 27).
    #[arg(long, default_value_t = 20)]
    obs_dim: usize,
    /// Action length (cheetah-vel: 6, ant-dir: 8).
    #[arg(long, default_value_t = 6)]
    act_dim: usize,
    /// Updates to time after the warm-up.
    #[arg(long, default_value_t = 2000)]
    updates: u64,
    /// Worker threads inside each update's products (1 is the per-task setting of `mpdt gen`,
    /// which runs tasks in parallel instead).
    #[arg(long, default_value_t = 1)]
    threads: usize,
    /// Print JSON only.
    #[arg(long)]
    json: bool,
}

/// Options of `mpdt bench eval`.
#[derive(Debug, Args)]
pub struct BenchEvalArgs {
    /// Problem id.
    #[arg(long = "env", default_value = "maze2d", value_parser = mpdt::study::problem_id_parser())]
    env: String,
    /// The DT variant (its weights are a fresh initialisation: throughput does not depend on
    /// them, since every episode runs to the time limit on maze2d).
    #[arg(long, value_enum, default_value_t = Method::TaskLearnedDt)]
    method: Method,
    /// Episodes per test task.
    #[arg(long, default_value_t = 20)]
    episodes: usize,
    /// Embedding size H.
    #[arg(long, default_value_t = 128)]
    hidden: usize,
    /// Transformer blocks.
    #[arg(long, default_value_t = 3)]
    layers: usize,
    /// Context length K.
    #[arg(long, default_value_t = 20)]
    context: usize,
    /// Print JSON only.
    #[arg(long)]
    json: bool,
}

/// Options of `mpdt bench train`.
#[derive(Debug, Args)]
pub struct BenchTrainArgs {
    /// Worker threads (0: all cores).
    #[arg(long, default_value_t = 0)]
    threads: usize,
    /// Precisions to time, comma separated, each on the kernel it resolves to here.
    #[arg(long, value_enum, value_delimiter = ',', default_values_t = [Precision::F32, Precision::Bf16])]
    precision: Vec<Precision>,
    /// Print one JSON object per configuration.
    #[arg(long)]
    json: bool,
}

/// Options of `mpdt bench env`.
#[derive(Debug, Args)]
pub struct BenchEnvArgs {
    /// Problem id.
    #[arg(long = "env", default_value = "maze2d", value_parser = mpdt::study::problem_id_parser())]
    env: String,
    /// Worker threads. 1 steps a single env in this thread; more step a VecEnv on a pool.
    #[arg(long, default_value_t = 1)]
    threads: usize,
    /// Environments in the VecEnv (threads > 1); default 32 per thread.
    #[arg(long)]
    envs: Option<usize>,
    /// Total environment steps to time.
    #[arg(long, default_value_t = 300_000)]
    steps: usize,
    /// The task every environment runs (default: task 0 on one thread, a mix spread over all
    /// tasks on a VecEnv). On ML10, 50·m + k is task k of meta-task m.
    #[arg(long)]
    task: Option<usize>,
    /// Print JSON only.
    #[arg(long)]
    json: bool,
}

/// Runs a benchmark.
pub fn run(cmd: &BenchCommand) -> anyhow::Result<()> {
    match cmd {
        BenchCommand::Env(args) => bench_env(args),
        BenchCommand::Train(args) => bench_train(args),
        BenchCommand::Eval(args) => bench_eval(args),
        BenchCommand::Sac(args) => bench_sac(args),
    }
}

fn bench_env(args: &BenchEnvArgs) -> anyhow::Result<()> {
    anyhow::ensure!(args.threads >= 1, "--threads must be at least 1");
    let p = problem(&args.env)?;
    let m = physics_envs::bench::run(
        p.as_ref(),
        args.steps,
        args.threads,
        args.envs,
        args.task,
        0,
    )?;
    if args.json {
        println!("{}", serde_json::to_string(&m)?);
    } else {
        let tasks = m.task.map_or("mixed tasks".into(), |t| format!("task {t}"));
        println!(
            "{}: {:.0} env steps/s ({} thread(s), {} env(s), {tasks}, {} steps in {:.2} s)",
            m.env, m.steps_per_sec, m.threads, m.envs, m.steps, m.seconds
        );
    }
    Ok(())
}

fn bench_train(args: &BenchTrainArgs) -> anyhow::Result<()> {
    if !args.json {
        println!("CPU features: {}", model::CpuFeatures::detect().names());
    }
    for record in model::bench_suite(args.threads, &args.precision) {
        if args.json {
            println!("{}", serde_json::to_string(&record)?);
        } else {
            println!(
                "{:<13} {:<16} {:<5} batch {:>3}  prompt_len {:>2}  {:>8.1} ms/step (min {:.1})  {:>8.0} tok/s  {:>6.1} GFLOP/s",
                record.kernel,
                record.method,
                record.kind,
                record.batch,
                record.prompt_len,
                record.ms_per_step,
                record.ms_min,
                record.tokens_per_sec,
                record.gflops
            );
        }
    }
    Ok(())
}

fn bench_eval(args: &BenchEvalArgs) -> anyhow::Result<()> {
    // A small expert dataset supplies the score references, target returns and prompt sets.
    let tmp = tempfile::tempdir()?;
    let data = tmp.path().join("data");
    let cfg = GenConfig::new(&args.env, Quality::Expert)
        .episodes(3)
        .random_episodes(3);
    generate(&cfg, &data, &indicatif::ProgressBar::hidden())?;
    let dataset = Dataset::open(&data)?;
    let m = dataset.manifest();
    let train_args = TrainOptions {
        data: data.clone(),
        method: args.method,
        hidden: args.hidden,
        layers: args.layers,
        context: args.context,
        ..TrainOptions::defaults(data.clone(), tmp.path().join("run"))
    };
    let run = run_config(&train_args, &dataset)?;
    let model = model::DecisionTransformer::<f32>::new(
        run.train.model.clone(),
        &mut ChaCha8Rng::seed_from_u64(0),
    )?;
    let (_, stats) = dataset.training_set(run.state_stats)?;
    let policy = model::Policy::new(model, stats, run.train.clone());
    let trajectory = run.train.model.prompt.prompt_steps() > 0;
    let inputs = EvalInputs::load(&dataset, None, Split::Test, trajectory)?;
    let start = Instant::now();
    let out = inputs.rollout(&m.problem, policy, args.episodes, 0, &mut ())?;
    let seconds = start.elapsed().as_secs_f64();
    let rate = out.env_steps as f64 / seconds;
    let record = json!({"env": args.env, "method": args.method.id(), "tasks": out.tasks.len(), "episodes_per_task": args.episodes, "env_steps": out.env_steps, "policy_calls": out.policy_calls, "seconds": seconds, "steps_per_sec": rate.round(), "ms_per_policy_call": 1e3 * seconds / out.policy_calls as f64});
    if args.json {
        println!("{record}");
    } else {
        println!(
            "{}: {:.0} env steps/s over {} episodes ({} batched policy calls, {:.1} ms each)",
            args.env,
            rate,
            out.tasks.len() * args.episodes,
            out.policy_calls,
            1e3 * seconds / out.policy_calls as f64
        );
    }
    Ok(())
}

fn bench_sac(args: &BenchSacArgs) -> anyhow::Result<()> {
    let cfg = model::sac::SacConfig::default();
    let (o, a) = (args.obs_dim, args.act_dim);
    let mut sac = model::sac::Sac::new(cfg.clone(), o, a);
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let mut draw = |n: usize| -> Vec<f32> { (0..n).map(|_| rng.random_range(-1.0..1.0)).collect() };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(args.threads)
        .build()?;
    let seconds = pool.install(|| {
        for _ in 0..=cfg.learning_starts {
            sac.observe(&draw(o), &draw(a), draw(1)[0], &draw(o), false);
        }
        let start = Instant::now();
        for _ in 0..args.updates {
            sac.observe(&draw(o), &draw(a), draw(1)[0], &draw(o), false);
        }
        start.elapsed().as_secs_f64()
    });
    let ms = 1e3 * seconds / args.updates as f64;
    let record = json!({"obs_dim": o, "act_dim": a, "hidden": cfg.hidden, "batch": cfg.batch_size, "threads": args.threads, "updates": args.updates, "ms_per_update": ms, "updates_per_sec": (1e3 / ms).round()});
    if args.json {
        println!("{record}");
    } else {
        println!(
            "SAC {o}→{:?}→{a}, batch {}: {ms:.2} ms per update ({} thread(s))",
            cfg.hidden, cfg.batch_size, args.threads
        );
    }
    Ok(())
}

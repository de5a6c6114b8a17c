//! `mpdt reproduce`: the whole study for a problem — data, every method × seed, zero-shot and
//! seen-task evaluation, the paper's tables and learning curves — resumable and idempotent.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::Context;
use clap::Args;
use data_gen::{
    Dataset, GenConfig, Quality, SacGenConfig, generate, generate_sac, learns_with_sac,
};
use eval::{Curve, EvalResults, LearningCurvePlot, MeanCurve, Method, Report, StudyResults};
use model::Policy;
use physics_envs::Split;

use super::eval_cmd::{EvalInputs, results_path, save_results};
use super::preset::Preset;
use super::progress::{bar, sac_bars};
use super::train::{RunConfig, TrainArgs, run_config, train_run};

/// Options of `mpdt reproduce`.
#[derive(Debug, Args)]
pub struct ReproduceArgs {
    /// Problem id.
    #[arg(long = "env")]
    env: String,
    /// quick (minutes), paper (the paper's protocol) or smoke (the end-to-end test's budget).
    #[arg(long, default_value = "quick")]
    preset: String,
    /// Training seeds, comma separated (default: the preset's).
    #[arg(long, value_delimiter = ',')]
    seeds: Option<Vec<u64>>,
    /// Methods, comma separated (default: all five).
    #[arg(long, value_delimiter = ',')]
    methods: Option<Vec<String>>,
    /// Learned prompt length L of Task-Learned-DT and Pure-Learned-DT (default: the paper's).
    #[arg(long)]
    prompt_len: Option<usize>,
    /// An ablation to run instead of the method comparison: `prompt-length` trains
    /// Task-Learned-DT with L ∈ {0, 3, 15, 30}.
    #[arg(long)]
    ablation: Option<String>,
    /// An existing expert dataset of this problem to study instead of generating one (e.g.
    /// the `expert/` of `mpdt gen --env cheetah-vel --quality all`).
    #[arg(long)]
    data: Option<PathBuf>,
    /// Study directory: data/, runs/, report.md, results.json, plots.
    #[arg(long)]
    out: PathBuf,
}

/// One training run of the study.
struct RunSpec {
    method: Method,
    prompt_len: Option<usize>,
    seed: u64,
    dir: PathBuf,
}

/// Stage wall times, kept in `DIR/stages.json` so a resumed study reports every stage once.
type StageTimes = BTreeMap<String, f64>;

fn load_stages(path: &Path) -> anyhow::Result<StageTimes> {
    if path.exists() {
        Ok(eval::io::load_json(path)?)
    } else {
        Ok(StageTimes::new())
    }
}

fn timed<T>(
    stages: &mut StageTimes,
    path: &Path,
    name: String,
    f: impl FnOnce() -> anyhow::Result<T>,
) -> anyhow::Result<T> {
    let start = Instant::now();
    let out = f()?;
    stages.insert(name, start.elapsed().as_secs_f64());
    eval::io::save_json(path, stages)?;
    Ok(out)
}

/// The training options of one run: the preset's settings over `mpdt train`'s defaults.
fn train_args(spec: &RunSpec, data: &Path, preset: &Preset) -> TrainArgs {
    TrainArgs {
        method: spec.method.id().to_string(),
        prompt_len: spec.prompt_len,
        iters: preset.iterations,
        steps_per_iter: preset.steps_per_iter,
        batch_per_task: preset.batch_per_task,
        seed: spec.seed,
        hidden: preset.hidden,
        layers: preset.layers,
        checkpoint_every: preset.eval_every.max(1),
        eval_every: preset.eval_every,
        eval_episodes: preset.curve_episodes,
        ..TrainArgs::defaults(data.to_path_buf(), spec.dir.clone())
    }
}

/// The run's stored results of both splits, if it finished.
fn finished(dir: &Path) -> anyhow::Result<Option<BTreeMap<String, EvalResults>>> {
    let path = results_path(dir);
    if !path.exists() {
        return Ok(None);
    }
    let all: BTreeMap<String, EvalResults> = eval::io::load_json(&path)?;
    Ok((all.contains_key("test") && all.contains_key("train")).then_some(all))
}

/// The study's expert dataset under `dir`, generated unless a matching one is there; `true` if
/// generated. SAC problems get a whole generation root (`dir/streams`, `dir/{random,medium,
/// expert}`) from the default multi-task preset (`smoke`: the quick one), and study its
/// `expert/`.
fn ensure_data(
    problem: &str,
    preset: &Preset,
    dir: &Path,
) -> anyhow::Result<(Dataset, PathBuf, bool)> {
    let expert = if learns_with_sac(problem) {
        dir.join("expert")
    } else {
        dir.to_path_buf()
    };
    if let Ok(ds) = Dataset::open(&expert) {
        let m = ds.manifest();
        if m.problem == problem
            && m.quality == "expert"
            && (learns_with_sac(problem) || m.episodes_per_task == preset.gen_episodes)
        {
            return Ok((ds, expert, false));
        }
    }
    if learns_with_sac(problem) {
        let sac_preset = if preset.name == "smoke" {
            "quick"
        } else {
            "default"
        };
        let cfg = SacGenConfig::preset(problem, sac_preset, "multi-task", 2)?;
        let progress = sac_bars();
        generate_sac(&cfg, &[Quality::Expert], dir, &progress)?;
        progress.steps.finish_and_clear();
        progress.tasks.finish_and_clear();
    } else {
        let cfg = GenConfig::new(problem, Quality::Expert).episodes(preset.gen_episodes);
        let progress = bar(0, "gen episodes");
        generate(&cfg, dir, &progress)?;
        progress.finish_and_clear();
    }
    Ok((Dataset::open(&expert)?, expert, true))
}

/// A dataset given with `--data`: it must be `problem`'s expert data.
fn given_data(problem: &str, dir: &Path) -> anyhow::Result<Dataset> {
    let ds = Dataset::open(dir).with_context(|| format!("--data {}", dir.display()))?;
    let m = ds.manifest();
    anyhow::ensure!(
        m.problem == problem && m.quality == "expert",
        "--data {}: a {} {} dataset, not {problem} expert data",
        dir.display(),
        m.problem,
        m.quality
    );
    Ok(ds)
}

fn run_one(
    spec: &RunSpec,
    data: &Path,
    preset: &Preset,
    dataset: &Dataset,
    stages: &mut StageTimes,
    stages_path: &Path,
) -> anyhow::Result<BTreeMap<String, EvalResults>> {
    if let Some(done) = finished(&spec.dir)? {
        eprintln!("{}: finished, skipped", spec.dir.display());
        return Ok(done);
    }
    let config: RunConfig = run_config(&train_args(spec, data, preset), dataset)?;
    let name = spec
        .dir
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    timed(stages, stages_path, format!("train {name}"), || {
        train_run(&config, &spec.dir)
    })?;
    timed(stages, stages_path, format!("eval {name}"), || {
        let trajectory = config.train.model.prompt.prompt_steps() > 0;
        for (split, episodes) in [
            (Split::Test, preset.test_episodes),
            (Split::Train, preset.train_episodes),
        ] {
            let policy = Policy::load(&spec.dir.join("checkpoint.safetensors"))?;
            let inputs = EvalInputs::load(dataset, split, trajectory)?;
            let results = inputs.evaluate(&config.problem, policy, episodes, 0)?;
            eprintln!(
                "{name}: {split} normalised score {:.2}",
                results.normalized_score_mean
            );
            save_results(&spec.dir, &results)?;
        }
        Ok(())
    })?;
    finished(&spec.dir)?.context("results of both splits were just written")
}

/// The versions a report records: the crate and the commit the binary was built from.
fn versions() -> Vec<(String, String)> {
    vec![
        ("mpdt".into(), env!("CARGO_PKG_VERSION").into()),
        ("git commit (build)".into(), env!("MPDT_GIT_COMMIT").into()),
    ]
}

/// Runs (or resumes) the study and writes the report.
pub fn run(args: &ReproduceArgs) -> anyhow::Result<()> {
    let mut preset = Preset::named(&args.preset)?;
    if let Some(seeds) = &args.seeds {
        preset.seeds = seeds.clone();
    }
    let problem = physics_envs::problem(&args.env)?;
    let name = problem.spec().name.clone();
    let ablation = match args.ablation.as_deref() {
        None => false,
        Some("prompt-length") => true,
        Some(other) => anyhow::bail!("unknown ablation '{other}' (known: prompt-length)"),
    };
    let methods: Vec<Method> = match &args.methods {
        Some(list) => list.iter().map(|m| m.parse()).collect::<Result<_, _>>()?,
        None => Method::ALL.to_vec(),
    };
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let stages_path = args.out.join("stages.json");
    let mut stages = load_stages(&stages_path)?;
    let start = Instant::now();
    let (dataset, data, generated) = match &args.data {
        Some(dir) => (given_data(&args.env, dir)?, dir.clone(), false),
        None => {
            let suffix = if learns_with_sac(&args.env) {
                "sac"
            } else {
                "expert"
            };
            let dir = args.out.join("data").join(format!("{}-{suffix}", args.env));
            ensure_data(&args.env, &preset, &dir)?
        }
    };
    if generated {
        stages.insert("gen".into(), start.elapsed().as_secs_f64());
        eval::io::save_json(&stages_path, &stages)?;
    }

    let mut specs = Vec::new();
    for &seed in &preset.seeds {
        if ablation {
            for len in eval::PROMPT_LENGTHS {
                let dir = args
                    .out
                    .join("runs")
                    .join(format!("{}__task-learned-dt-L{len}__s{seed}", args.env));
                specs.push(RunSpec {
                    method: Method::TaskLearnedDt,
                    prompt_len: Some(len),
                    seed,
                    dir,
                });
            }
        } else {
            for &method in &methods {
                let dir =
                    args.out
                        .join("runs")
                        .join(format!("{}__{}__s{seed}", args.env, method.id()));
                specs.push(RunSpec {
                    method,
                    prompt_len: args.prompt_len,
                    seed,
                    dir,
                });
            }
        }
    }
    let mut study = StudyResults::default();
    let mut curves: BTreeMap<String, Vec<Curve>> = BTreeMap::new();
    for spec in &specs {
        let results = run_one(spec, &data, &preset, &dataset, &mut stages, &stages_path)?;
        let curve = (preset.eval_every > 0)
            .then(|| Curve::load(&spec.dir.join("metrics.jsonl"), Split::Test))
            .transpose()?;
        let scores = study.problem_mut(&args.env, &name);
        let label = match (ablation, spec.prompt_len) {
            (true, Some(len)) => {
                // The ablation table is the paper's: unseen tasks only.
                scores.add_prompt_length(len, &results["test"]);
                format!("L = {len}")
            }
            _ => {
                for r in results.values() {
                    scores.add(spec.method, r);
                }
                if let Some(curve) = &curve {
                    scores.add_curve(spec.method, curve);
                }
                spec.method.display_name().to_string()
            }
        };
        if let Some(curve) = curve {
            curves.entry(label).or_default().push(curve);
        }
    }

    let title = format!("{name}: zero-shot study, preset '{}'", preset.name);
    let mut plot = LearningCurvePlot::new(format!("{name} (unseen tasks)"));
    let order: Vec<String> = if ablation {
        eval::PROMPT_LENGTHS
            .iter()
            .map(|l| format!("L = {l}"))
            .collect()
    } else {
        methods
            .iter()
            .map(|m| m.display_name().to_string())
            .collect()
    };
    for label in order {
        if let Some(runs) = curves.get(&label) {
            plot = plot.curve(label, MeanCurve::over_seeds(runs)?);
        }
    }
    let stem = args.out.join(if ablation {
        "prompt_length_curves"
    } else {
        "learning_curves"
    });
    let mut report = Report::new(title, study).plot(
        "Zero-shot normalised score on the unseen tasks during training (mean ± 1 std over seeds)",
        plot.write(&stem)?,
    );
    let preset_json = serde_json::to_value(&preset)?;
    for (k, v) in preset_json.as_object().expect("a preset is a struct") {
        report = report.hyperparameter(k.clone(), v.to_string());
    }
    for spec in &specs {
        let config = run_config(&train_args(spec, &data, &preset), &dataset)?;
        let label = spec.prompt_len.filter(|_| ablation).map_or_else(
            || spec.method.display_name().to_string(),
            |l| format!("L = {l}"),
        );
        report = report.hyperparameter(
            format!(
                "{label} (seed {}): context K, prompt tokens, lr, warm-up steps",
                spec.seed
            ),
            format!(
                "{}, {}, {:e}, {}",
                config.train.model.context,
                config.train.model.prompt.prompt_len(),
                config.train.optim.lr,
                config.train.optim.warmup_steps
            ),
        );
    }
    if let Some(spec) = specs.first() {
        let config = run_config(&train_args(spec, &data, &preset), &dataset)?;
        report = report
            .hyperparameter("weight decay", config.train.optim.weight_decay)
            .hyperparameter("grad clip", config.train.optim.grad_clip)
            .hyperparameter("dropout", config.train.model.dropout)
            .hyperparameter("rtg scale", config.train.rtg_scale)
            .hyperparameter("state statistics", "training tasks only");
    }
    let m = dataset.manifest();
    report = report
        .hyperparameter("dataset", data.display())
        .hyperparameter(
            "dataset source",
            format!(
                "{} ({} episodes per task, {} reward, episodes end at {}, at most {} steps)",
                m.generator, m.episodes_per_task, m.reward, m.episode_end, m.episode_len
            ),
        );
    for (stage, secs) in &stages {
        report = report.stage_time(stage.clone(), *secs);
    }
    for (k, v) in versions() {
        report = report.version(k, v);
    }
    let files = report.write(&args.out)?;
    println!(
        "wrote {} and {}",
        files.markdown.display(),
        files.results.display()
    );
    Ok(())
}

//! The whole study of a problem — data, every method × seed, zero-shot and seen-task
//! evaluation, the paper's tables and learning curves — resumable and idempotent (`mpdt
//! reproduce`). [`Part`] runs a piece of it (a shard, one job) for a cluster (`plan.rs`).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::Context;
use clap::Args;
use data_gen::{
    Dataset, GenConfig, Quality, SacGenConfig, generate, generate_sac, learns_with_sac,
};
use eval::record::{RecordChoice, Recorder};
use eval::{EvalResults, Method};
use model::{Policy, Precision};
use physics_envs::{RewardVariant, Split};

use super::deadline::{Deadline, expected_seconds};
use super::evaluate::{EvalInputs, results_path, rollouts_dir, save_results};
use super::lock::DirLock;
use super::plan::{
    ABLATION_QUALITIES, Ablation, Job, Part, RunSpec, data_job_id, jobs, report_job_id, run_name,
    run_specs,
};
use super::preset::Preset;
use super::progress::{bar, sac_bars};
use super::report::{StageTimes, StudyReport, load_stages, run_stage_keys, stages_path};
use super::reuse::copy_run;
use super::train::{
    RunConfig, TrainOptions, check_settings, check_trained_on, run_config, train_run,
};

/// The most iterations a study's run goes between checkpoints. A run killed between two
/// loses at most these: 500 gradient steps, under 25 minutes at the costliest problem's
/// paper-size step on two cores. The presets checkpoint at every learning-curve point, which
/// under `paper` is 500 iterations (about 2 h on maze2d); the other presets' points are closer.
const MAX_CHECKPOINT_ITERS: u64 = 50;

/// The methods the paper compares on `problem` (those with an unseen-task score in its
/// tables), or all five for a problem the paper does not have.
fn paper_methods(problem: &str) -> Vec<Method> {
    let reported: Vec<Method> = Method::ALL
        .into_iter()
        .filter(|&m| eval::paper_score(problem, Split::Test, m).is_some())
        .collect();
    if reported.is_empty() {
        Method::ALL.to_vec()
    } else {
        reported
    }
}

/// What a study is: the problem, the budget, the methods or the ablation, the data and the
/// directory (`mpdt reproduce`'s flags; [`StudyOptions::new`] for the library's defaults).
#[derive(Debug, Clone, Args)]
pub struct StudyOptions {
    /// Problem id.
    #[arg(long = "env", value_parser = super::problem_id_parser())]
    pub env: String,
    /// quick (minutes), pilot (the paper's model on one seed with dense learning curves, to
    /// choose a step count), standard (the paper's model and seeds at that step count, within
    /// eight hours per problem), paper (the paper's protocol) or smoke (the end-to-end test's
    /// budget).
    #[arg(long, default_value = "quick", value_parser = Preset::NAMES)]
    pub preset: String,
    /// Training seeds, comma separated (default: the preset's).
    #[arg(long, value_delimiter = ',')]
    pub seeds: Option<Vec<u64>>,
    /// Methods, comma separated (default: those the paper compares on the problem: all five,
    /// on ML10 Task-Learned-DT, Task-DT and Trajectory-DT).
    #[arg(long, value_enum, value_delimiter = ',')]
    pub methods: Option<Vec<Method>>,
    /// Learned prompt length L of Task-Learned-DT and Pure-Learned-DT (default: the paper's).
    #[arg(long)]
    pub prompt_len: Option<usize>,
    /// An ablation to run instead of the method comparison.
    #[arg(long, value_enum)]
    pub ablation: Option<Ablation>,
    /// Arithmetic of the DT's products: f32, bf16 or auto (default: the preset's; see
    /// `mpdt train --help`).
    #[arg(long, value_enum)]
    pub precision: Option<Precision>,
    /// An existing expert dataset of this problem to study instead of generating one (e.g.
    /// the `expert/` of `mpdt gen --env cheetah-vel --quality all`); for `--ablation
    /// data-quality`, that generation's root (with `expert/`, `medium/` and `random/`).
    #[arg(long)]
    pub data: Option<PathBuf>,
    /// A study directory whose finished runs this study takes instead of training them again:
    /// the run of the same method and seed (`STUDY/runs/PROBLEM__METHOD__sSEED`), copied in if
    /// its settings and training data equal this run's, as the method comparison's runs equal an
    /// ablation's expert-data (data-quality) and dense-reward (sparse-reward) runs. Training is
    /// deterministic, so the copy is what training here would write.
    #[arg(long)]
    pub reuse: Option<PathBuf>,
    /// Study directory: data/, runs/, report.md, results.json, plots.
    #[arg(long)]
    pub out: PathBuf,
}

impl StudyOptions {
    /// The method comparison of `problem` (any registered id) at the quick budget, into `out`.
    pub fn new(problem: &str, out: impl Into<PathBuf>) -> Self {
        Self {
            env: problem.to_string(),
            preset: Preset::quick().name.to_string(),
            seeds: None,
            methods: None,
            prompt_len: None,
            ablation: None,
            precision: None,
            data: None,
            reuse: None,
            out: out.into(),
        }
    }

    /// `methods` compared on `problem` at the smoke budget with seed 1 only: the quickest
    /// study that runs every stage, for a test of a new problem or method.
    pub fn smoke(problem: &str, out: impl Into<PathBuf>, methods: Vec<Method>) -> Self {
        Self {
            preset: Preset::smoke().name.to_string(),
            seeds: Some(vec![1]),
            methods: Some(methods),
            ..Self::new(problem, out)
        }
    }
}

/// A study's settings, resolved from its options.
pub struct Study {
    /// The options.
    args: StudyOptions,
    /// The budget.
    pub preset: Preset,
    /// The problem's display name.
    pub name: String,
    /// The methods of the comparison, in table order.
    pub methods: Vec<Method>,
    /// The ablation this study runs instead of the method comparison, if any.
    pub ablation: Option<Ablation>,
    /// Whether the data come from SAC learners (a generation root with `expert/` inside).
    sac: bool,
    /// The runs, in training and report order.
    pub specs: Vec<RunSpec>,
    /// The directory of the expert dataset studied (given or generated).
    pub data: PathBuf,
    /// When to stop starting runs, if ever (`--stop-by`).
    deadline: Option<Deadline>,
}

impl Study {
    /// Resolves the options: the named preset, the methods, the runs, the data directory.
    pub fn new(args: StudyOptions) -> anyhow::Result<Self> {
        let mut preset = Preset::named(&args.preset, &args.env)?;
        if let Some(seeds) = &args.seeds {
            preset.seeds = seeds.clone();
        }
        if let Some(precision) = args.precision {
            preset.precision = precision;
        }
        let problem = physics_envs::problem(&args.env)?;
        let name = problem.spec().name.clone();
        let sac = learns_with_sac(problem.spec());
        let ablation = args.ablation;
        if ablation == Some(Ablation::DataQuality) {
            anyhow::ensure!(
                sac,
                "--ablation data-quality needs medium and random data from SAC learners \
                 (cheetah-vel, ant-dir); {} has a scripted expert",
                args.env
            );
        }
        if ablation == Some(Ablation::SparseReward) {
            let spec = problem.spec();
            anyhow::ensure!(
                spec.reward_variants.contains(&RewardVariant::Dense)
                    && spec.reward_variants.contains(&RewardVariant::Delayed),
                "--ablation sparse-reward needs a problem with dense and delayed rewards \
                 (ml1-*, ml10, cheetah-vel, ant-dir); {} has {:?}",
                args.env,
                spec.reward_variants
            );
        }
        if let Some(dir) = &args.reuse {
            anyhow::ensure!(
                dir.join("runs").is_dir(),
                "--reuse {}: not a study directory (it has no runs/)",
                dir.display()
            );
        }
        let methods: Vec<Method> = match (&args.methods, ablation) {
            (Some(list), _) => list.clone(),
            (None, Some(Ablation::DataQuality)) => {
                vec![Method::TaskLearnedDt, Method::TaskDt, Method::TrajectoryDt]
            }
            (None, Some(Ablation::SparseReward)) => vec![Method::TaskLearnedDt, Method::TaskDt],
            (None, _) => paper_methods(&args.env),
        };
        let specs = run_specs(
            &args.env,
            &args.out,
            &preset.seeds,
            &methods,
            args.prompt_len,
            ablation,
        );
        let data = match &args.data {
            Some(dir) => dir.clone(),
            None => {
                let suffix = if sac { "sac" } else { "expert" };
                args.out.join("data").join(format!("{}-{suffix}", args.env))
            }
        };
        Ok(Self {
            args,
            preset,
            name,
            methods,
            ablation,
            sac,
            specs,
            data,
            deadline: None,
        })
    }

    /// The same study, starting only runs its finished runs say will end before `deadline`.
    pub fn with_deadline(self, deadline: Deadline) -> Self {
        Self {
            deadline: Some(deadline),
            ..self
        }
    }

    /// The wall seconds (training plus evaluation) of every finished run, by method.
    fn finished_durations(&self) -> anyhow::Result<Vec<(Method, f64)>> {
        let mut out = Vec::new();
        for spec in &self.specs {
            if finished(&spec.dir)?.is_some()
                && let Some(secs) = run_seconds(spec)?
            {
                out.push((spec.method, secs));
            }
        }
        Ok(out)
    }

    /// Copies `spec`'s run from the `--reuse` study if that study finished the run of the same
    /// method and seed with the same settings on the same data. A run already started here goes
    /// on here.
    fn reuse(&self, spec: &RunSpec, expert: &Dataset) -> anyhow::Result<()> {
        let Some(other) = &self.args.reuse else {
            return Ok(());
        };
        let _lock = DirLock::try_acquire(&spec.dir)?;
        // the method comparison's run of this method and seed
        let name = run_name(&self.args.env, spec.method.id(), spec.seed);
        let from = other.join("runs").join(name);
        if spec.dir.exists() || finished(&from)?.is_none() {
            return Ok(());
        }
        let own = own_data(self, spec)?;
        let dataset = own.as_ref().unwrap_or(expert);
        let config = run_config(&self.train_args(spec), dataset)?;
        if let Err(why) =
            check_settings(&from, &config).and_then(|_| check_trained_on(&from, dataset))
        {
            eprintln!(
                "{}: trained here, not reused from {}: {why:#}",
                spec.id(),
                from.display()
            );
            return Ok(());
        }
        copy_run(&from, &spec.dir)?;
        eprintln!(
            "{}: reused {} (the same settings and data)",
            spec.dir.display(),
            from.display()
        );
        Ok(())
    }

    /// Runs `specs` in order; those not started because of the deadline are returned with the
    /// seconds they were expected to take.
    fn run_in_time(
        &self,
        specs: &[&RunSpec],
        dataset: &Dataset,
    ) -> anyhow::Result<Vec<(String, f64)>> {
        let mut deferred = Vec::new();
        let mut durations = match self.deadline {
            Some(_) => self.finished_durations()?,
            None => Vec::new(),
        };
        for spec in specs {
            self.reuse(spec, dataset)?;
            // only a run still to train is weighed against the deadline and informs later ones
            let weighed = match &self.deadline {
                Some(deadline) if finished(&spec.dir)?.is_none() => {
                    let expected = expected_seconds(&durations, spec.method);
                    if !deadline.admits(expected) {
                        deferred.push((spec.id(), expected.unwrap_or_default()));
                        continue;
                    }
                    true
                }
                _ => false,
            };
            run_one(self, spec, dataset)?;
            if weighed && let Some(secs) = run_seconds(spec)? {
                durations.push((spec.method, secs));
            }
        }
        if !deferred.is_empty() {
            let list: Vec<String> = deferred
                .iter()
                .map(|(id, s)| format!("{id} (~{:.0} min)", s / 60.0))
                .collect();
            eprintln!(
                "--stop-by: {} run(s) not started, expected to outlast the {:.0} min left: {}; \
                 the same command without --stop-by (or with a new one) goes on",
                deferred.len(),
                self.deadline.map_or(0.0, |d| d.left().as_secs_f64() / 60.0),
                list.join(", ")
            );
        }
        Ok(deferred)
    }

    /// The problem id.
    pub fn problem(&self) -> &str {
        &self.args.env
    }

    /// The study directory.
    pub fn out(&self) -> &Path {
        &self.args.out
    }

    /// The expert dataset's directory: SAC problems study the `expert/` of a generation root
    /// (the given one in the data-quality ablation).
    fn expert_dir(&self) -> PathBuf {
        let root = self.args.data.is_none() || self.ablation == Some(Ablation::DataQuality);
        if root && self.sac {
            self.data.join("expert")
        } else {
            self.data.clone()
        }
    }

    /// The dataset a run trains on: the expert data, or its quality's in the data-quality
    /// ablation (a generation root's `{quality}/`).
    fn run_data(&self, spec: &RunSpec) -> PathBuf {
        match (spec.quality, spec.reward) {
            (Some(q), _) => self.data.join(q.to_string()),
            (_, Some(RewardVariant::Delayed)) => self.delayed_dir(),
            _ => self.expert_dir(),
        }
    }

    /// The sparse-reward ablation's delayed copy of the expert data, beside the data.
    fn delayed_dir(&self) -> PathBuf {
        let name = self.data.file_name().unwrap_or_default().to_string_lossy();
        self.data.with_file_name(format!("{name}-delayed"))
    }

    /// The training options of one run: the preset's settings over `mpdt train`'s defaults.
    pub fn train_args(&self, spec: &RunSpec) -> TrainOptions {
        let preset = &self.preset;
        let refs = (spec.quality.is_some_and(|q| q != Quality::Expert)).then(|| self.expert_dir());
        TrainOptions {
            refs,
            method: spec.method,
            prompt_len: spec.prompt_len,
            iters: preset.iterations,
            steps_per_iter: preset.steps_per_iter,
            batch_per_task: preset.batch_per_task,
            seed: spec.seed,
            hidden: preset.hidden,
            layers: preset.layers,
            checkpoint_every: preset.eval_every.clamp(1, MAX_CHECKPOINT_ITERS),
            eval_every: preset.eval_every,
            eval_episodes: preset.curve_episodes,
            precision: preset.precision,
            ..TrainOptions::defaults(self.run_data(spec), spec.dir.clone())
        }
    }

    /// The qualities of the SAC generation the study needs.
    fn qualities(&self) -> Vec<Quality> {
        match self.ablation {
            Some(Ablation::DataQuality) => ABLATION_QUALITIES.to_vec(),
            _ => vec![Quality::Expert],
        }
    }

    /// The stored dataset if it is this study's: the given `--data` (which must be the
    /// problem's expert data, or in the data-quality ablation a generation root with every
    /// quality), else a generated one of the preset's size.
    fn stored_data(&self) -> anyhow::Result<Option<Dataset>> {
        let problem = &self.args.env;
        let expert = self.expert_dir();
        if self.args.data.is_some() {
            let given = |dir: &Path, quality: Quality| -> anyhow::Result<Dataset> {
                let ds = Dataset::open(dir).with_context(|| format!("--data {}", dir.display()))?;
                let m = ds.manifest();
                anyhow::ensure!(
                    m.problem == *problem && m.quality == quality.to_string(),
                    "--data {}: a {} {} dataset, not {problem} {quality} data",
                    dir.display(),
                    m.problem,
                    m.quality
                );
                Ok(ds)
            };
            if self.ablation == Some(Ablation::DataQuality) {
                // the expert data are checked below, as in every study
                for q in ABLATION_QUALITIES
                    .into_iter()
                    .filter(|&q| q != Quality::Expert)
                {
                    given(&self.data.join(q.to_string()), q).with_context(|| {
                        format!(
                            "--data {}: the data-quality ablation takes the root of a \
                             generation with every quality (`mpdt gen --quality all`)",
                            self.data.display()
                        )
                    })?;
                }
            }
            return given(&expert, Quality::Expert).map(Some);
        }
        let Ok(ds) = Dataset::open(&expert) else {
            return Ok(None);
        };
        let m = ds.manifest();
        let episodes = self.gen_episodes()?;
        let matches = m.problem == *problem
            && m.quality == "expert"
            && m.episodes_per_task == episodes
            // a SAC generation root holds every quality the study trains on
            && (!self.sac
                || self.qualities().iter().all(|q| {
                    Dataset::open(self.data.join(q.to_string()))
                        .is_ok_and(|d| d.manifest().episodes_per_task == episodes)
                }));
        Ok(matches.then_some(ds))
    }

    /// The SAC generation of this study's locomotion data: the default multi-task preset
    /// (`smoke`: the quick one), rolled out to the paper's size if the preset says so.
    fn sac_config(&self) -> anyhow::Result<SacGenConfig> {
        let sac_preset = if self.preset.name == "smoke" {
            "quick"
        } else {
            "default"
        };
        let cfg = SacGenConfig::preset(&self.args.env, sac_preset, "multi-task", 2)?;
        Ok(if self.preset.sac_rollouts {
            cfg
        } else {
            cfg.rollouts(None)
        })
    }

    /// Expert episodes per task of this study's dataset.
    fn gen_episodes(&self) -> anyhow::Result<usize> {
        if self.sac {
            let cfg = self.sac_config()?;
            return Ok(cfg.rollouts.map_or(cfg.episodes, |r| r.episodes));
        }
        let paper = physics_envs::problem(&self.args.env)?.spec().paper;
        Ok(self.preset.gen_episodes.unwrap_or(paper.trajectories))
    }

    /// The study's data for a job that may not generate it (a shard, one run, the report).
    fn existing_data(&self) -> anyhow::Result<Dataset> {
        self.stored_data()?.with_context(|| {
            format!(
                "the study's data are not in {} yet: run its job first (`mpdt reproduce --env {} \
                 --preset {} --out {} --only {}`)",
                self.expert_dir().display(),
                self.args.env,
                self.preset.name,
                self.args.out.display(),
                data_job_id(&self.args.env)
            )
        })
    }

    /// The sparse-reward ablation's delayed copy of `expert`, written unless it is there.
    fn ensure_delayed(&self, expert: &Dataset) -> anyhow::Result<()> {
        if self.ablation != Some(Ablation::SparseReward) {
            return Ok(());
        }
        let dir = self.delayed_dir();
        let current = Dataset::open(&dir).is_ok_and(|d| {
            let (m, e) = (d.manifest(), expert.manifest());
            m.reward == RewardVariant::Delayed
                && m.tasks.len() == e.tasks.len()
                && m.episodes_per_task == e.episodes_per_task
        });
        if !current {
            data_gen::delayed_copy::delayed_copy(expert, &dir)
                .with_context(|| format!("writing the delayed copy {}", dir.display()))?;
        }
        Ok(())
    }

    /// The study's dataset, generated under the data lock unless a matching one is there.
    /// SAC problems get a whole generation root (`streams/`, `{random,medium,expert}/`) from
    /// [`Self::sac_config`].
    fn ensure_data(&self) -> anyhow::Result<Dataset> {
        let expert = self.ensure_expert_data()?;
        self.ensure_delayed(&expert)?;
        Ok(expert)
    }

    /// The study's expert data (a SAC generation's qualities with it), generated under the
    /// data lock unless matching data are there.
    fn ensure_expert_data(&self) -> anyhow::Result<Dataset> {
        if self.args.data.is_some() {
            return self.existing_data();
        }
        let _lock = DirLock::acquire(&self.data)?;
        if let Some(ds) = self.stored_data()? {
            return Ok(ds);
        }
        let problem = &self.args.env;
        let start = Instant::now();
        if self.sac {
            let cfg = self.sac_config()?;
            let progress = sac_bars();
            generate_sac(&cfg, &self.qualities(), &self.data, &progress)?;
            progress.steps.finish_and_clear();
            progress.tasks.finish_and_clear();
        } else {
            let cfg = GenConfig::new(problem, Quality::Expert).episodes(self.gen_episodes()?);
            let progress = bar(0, "gen episodes");
            generate(&cfg, &self.data, &progress)?;
            progress.finish_and_clear();
        }
        let path = stages_path(&self.args.out);
        let mut stages = load_stages(&path)?;
        stages.insert("gen".into(), start.elapsed().as_secs_f64());
        eval::io::save_json(&path, &stages)?;
        Ok(Dataset::open(self.expert_dir())?)
    }
}

/// A run's training plus evaluation wall seconds from its `stages.json`, if both are stored.
fn run_seconds(spec: &RunSpec) -> anyhow::Result<Option<f64>> {
    let stages = load_stages(&stages_path(&spec.dir))?;
    let [train, eval] = run_stage_keys(&spec.id());
    Ok(stages
        .get(&train)
        .zip(stages.get(&eval))
        .map(|(t, e)| t + e))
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

/// An ablation's run on other data than the study's expert data (medium, random, delayed):
/// that dataset, with its own prompts and reward.
fn own_data(study: &Study, spec: &RunSpec) -> anyhow::Result<Option<Dataset>> {
    let data = study.run_data(spec);
    Ok((data != study.expert_dir())
        .then(|| Dataset::open(&data))
        .transpose()?)
}

/// Trains and evaluates one run unless it finished, holding the run's lock throughout; its
/// stage times go to the run's own `stages.json`, so parallel shards never share a file.
fn run_one(study: &Study, spec: &RunSpec, expert: &Dataset) -> anyhow::Result<()> {
    let _lock = DirLock::try_acquire(&spec.dir)?;
    let own = own_data(study, spec)?;
    let dataset = own.as_ref().unwrap_or(expert);
    let config: RunConfig = run_config(&study.train_args(spec), dataset)?;
    if finished(&spec.dir)?.is_some() {
        // a finished run counts only if it is this study's run (it may have been carried in)
        check_settings(&spec.dir, &config)?;
        check_trained_on(&spec.dir, dataset)?;
        eprintln!("{}: finished, skipped", spec.dir.display());
        return Ok(());
    }
    // the run's references are the study's expert data (`Study::train_args`)
    let refs = config.refs.as_ref().map(|_| expert);
    let name = spec.id();
    let [train_stage, eval_stage] = run_stage_keys(&name);
    let path = stages_path(&spec.dir);
    let mut stages = load_stages(&path)?;
    timed(&mut stages, &path, train_stage, || {
        train_run(&config, &spec.dir)
    })?;
    timed(&mut stages, &path, eval_stage, || {
        let trajectory = config.train.model.prompt.prompt_steps() > 0;
        for (split, episodes) in [
            (Split::Test, study.preset.test_episodes),
            (Split::Train, study.preset.train_episodes),
        ] {
            let policy = Policy::load(&spec.dir.join("checkpoint.safetensors"))?;
            let inputs = EvalInputs::load(dataset, refs, split, trajectory)?;
            // the film of the report: the first seed's first unseen task's first scored
            // episode (the report shows no other seed's, so they are not recorded)
            let first_seed = study.preset.seeds.first() == Some(&spec.seed);
            let mut recorder = match split {
                Split::Test if first_seed => {
                    let choice = RecordChoice {
                        episodes: 1,
                        tasks: Some(inputs.task_indices().into_iter().take(1).collect()),
                    };
                    let problem = physics_envs::problem(&config.problem)?;
                    let label = spec.method.display_name();
                    Some(Recorder::new(
                        problem.spec(),
                        label,
                        &rollouts_dir(&spec.dir),
                        choice,
                    ))
                }
                _ => None,
            };
            let results = inputs.evaluate(&config.problem, policy, episodes, 0, &mut recorder)?;
            eprintln!(
                "{name}: {split} normalised score {:.2}",
                results.normalized_score_mean
            );
            save_results(&spec.dir, &results)?;
        }
        Ok(())
    })?;
    Ok(())
}

/// Every run's results, or an error naming the runs that have not finished.
fn all_finished(study: &Study) -> anyhow::Result<Vec<BTreeMap<String, EvalResults>>> {
    let mut done = Vec::new();
    let mut missing = Vec::new();
    for spec in &study.specs {
        match finished(&spec.dir)? {
            Some(r) => done.push(r),
            None => missing.push(spec.id()),
        }
    }
    anyhow::ensure!(
        missing.is_empty(),
        "the report needs every run; not finished: {}",
        missing.join(", ")
    );
    Ok(done)
}

impl Study {
    /// The study's jobs: the data, one per run, the report (`mpdt reproduce --plan`).
    pub fn jobs(&self) -> Vec<Job> {
        jobs(self.problem(), &self.data, self.out(), &self.specs)
    }

    /// Runs (or resumes) the whole study: the data, every run, the report.
    pub fn run_all(&self) -> anyhow::Result<()> {
        self.run(&Part::All)
    }

    /// Runs (or resumes) `part` of the study; every part skips what has finished.
    pub fn run(&self, part: &Part) -> anyhow::Result<()> {
        let (problem, out) = (self.problem(), self.out());
        std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
        let selected: Vec<&RunSpec> = match part {
            Part::All => {
                let dataset = self.ensure_data()?;
                let all: Vec<&RunSpec> = self.specs.iter().collect();
                if self.run_in_time(&all, &dataset)?.is_empty() {
                    return self.write_report(&dataset);
                }
                eprintln!("the report waits for every run");
                return Ok(());
            }
            Part::Shard(shard) => {
                let selected = shard.select(&self.specs);
                eprintln!(
                    "shard {shard}: {} of {} runs",
                    selected.len(),
                    self.specs.len()
                );
                selected
            }
            Part::Only(id) if *id == data_job_id(problem) => {
                let ds = self.ensure_data()?;
                println!(
                    "{}: {} tasks",
                    self.expert_dir().display(),
                    ds.manifest().tasks.len()
                );
                return Ok(());
            }
            Part::Only(id) if *id == report_job_id(problem) => {
                return self.write_report(&self.existing_data()?);
            }
            Part::Only(id) => {
                let spec = self.specs.iter().find(|s| s.id() == *id).with_context(|| {
                    let ids: Vec<String> = self.specs.iter().map(RunSpec::id).collect();
                    format!(
                        "--only '{id}': not a job of this study (known: {}, {}, {})",
                        data_job_id(problem),
                        ids.join(", "),
                        report_job_id(problem)
                    )
                })?;
                vec![spec]
            }
        };
        let dataset = self.existing_data()?;
        self.run_in_time(&selected, &dataset)?;
        Ok(())
    }

    /// Writes the report of a study whose runs have all finished.
    fn write_report(&self, dataset: &Dataset) -> anyhow::Result<()> {
        let results = all_finished(self)?;
        StudyReport::new(self, dataset, &results).write()
    }
}

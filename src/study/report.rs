//! A study's `report.md`, `results.json` and learning-curve plots, assembled from the finished
//! runs' stored files only, so a report written after a sharded study equals one written by a
//! single process.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::Context;
use data_gen::Dataset;
use eval::record::{Recording, slug};
use eval::{
    AblationTable, Curve, EvalResults, LearningCurvePlot, MeanCurve, Method, Report, StudyResults,
};
use physics_envs::Split;
use serde::{Deserialize, Serialize};

use super::evaluate::rollouts_dir;
use super::plan::{ABLATION_QUALITIES, Ablation, RunSpec};
use super::reproduce::Study;
use super::train::{RunConfig, load_run_config, run_kernel};

/// Stage wall times: the study's (data generation) in `OUT/stages.json`, each run's (train,
/// eval) in the run's own `stages.json`.
pub type StageTimes = BTreeMap<String, f64>;

/// `DIR/stages.json`.
pub fn stages_path(dir: &Path) -> PathBuf {
    dir.join("stages.json")
}

/// The keys of a run's two stages in its `stages.json`: `train ID` and `eval ID`.
pub fn run_stage_keys(id: &str) -> [String; 2] {
    [format!("train {id}"), format!("eval {id}")]
}

/// The stage times stored at `path`, or none yet.
pub fn load_stages(path: &Path) -> anyhow::Result<StageTimes> {
    if path.exists() {
        Ok(eval::io::load_json(path)?)
    } else {
        Ok(StageTimes::new())
    }
}

/// What `mpdt report` needs to know of a study beyond its scores: `OUT/study.json`, written
/// with the report (kept out of `results.json`, which holds scores only and so is the same
/// however the study was split).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudyInfo {
    /// Problem id.
    pub problem: String,
    /// Preset name.
    pub preset: String,
    /// Training seeds.
    pub seeds: Vec<u64>,
    /// Method ids in table order.
    pub methods: Vec<String>,
    /// Whether it is the prompt-length ablation.
    pub ablation: bool,
    /// The ablation over the training data, if it is one (`data-quality`, `sparse-reward`;
    /// absent in studies before they existed).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub data_ablation: Option<String>,
    /// The stem of its learning-curve figure (`STEM.png`, `STEM.svg` in the study directory).
    pub curves: String,
    /// Wall seconds of all stages (data, every run's training and evaluation).
    pub wall_seconds: f64,
    /// The commit the binary that wrote the report was built from.
    pub commit: String,
}

/// The runs' precision and the kernels they started on (each distinct one once); a run started
/// before kernels were recorded is named as resolved on the CPU writing the report.
fn products(configs: &[RunConfig]) -> String {
    let mut rows: Vec<String> = configs
        .iter()
        .map(|c| {
            let precision = c.train.precision;
            match &c.kernel {
                Some(kernel) => format!("{} → {kernel}", precision.name()),
                None => format!(
                    "{} → {} (not recorded by the run; resolved where this report was written)",
                    precision.name(),
                    run_kernel(precision)
                ),
            }
        })
        .collect();
    rows.sort_unstable();
    rows.dedup();
    rows.join("; ")
}

/// The curve labels of an ablation over the training data: each method on each of `data`.
fn labelled<D: std::fmt::Display>(methods: &[Method], data: &[D]) -> Vec<String> {
    data.iter()
        .flat_map(|d| {
            methods
                .iter()
                .map(move |m| format!("{} ({d})", m.display_name()))
        })
        .collect()
}

impl StudyInfo {
    /// `DIR/study.json`.
    pub fn path(dir: &Path) -> PathBuf {
        dir.join("study.json")
    }
}

/// The report of a study whose runs have all finished.
pub struct StudyReport<'a> {
    study: &'a Study,
    dataset: &'a Dataset,
    results: &'a [BTreeMap<String, EvalResults>],
}

/// The versions a report records: the crate and the commit the binary was built from.
pub fn versions() -> Vec<(String, String)> {
    vec![
        ("mpdt".into(), env!("CARGO_PKG_VERSION").into()),
        ("git commit (build)".into(), data_gen::BUILD_COMMIT.into()),
    ]
}

impl<'a> StudyReport<'a> {
    /// `results[i]` are the stored results (by split) of `study.specs[i]`.
    pub fn new(
        study: &'a Study,
        dataset: &'a Dataset,
        results: &'a [BTreeMap<String, EvalResults>],
    ) -> Self {
        Self {
            study,
            dataset,
            results,
        }
    }

    /// The legend label of a run: the method, `L = …` in the prompt-length ablation, the
    /// method and its data's quality in the data-quality ablation.
    fn label(&self, spec: &RunSpec) -> String {
        match (self.study.ablation, spec.prompt_len, spec.quality) {
            (Some(Ablation::PromptLength), Some(len), _) => format!("L = {len}"),
            (Some(Ablation::DataQuality), _, Some(q)) => {
                format!("{} ({q})", spec.method.display_name())
            }
            (Some(Ablation::SparseReward), _, _) => match spec.reward {
                Some(r) => format!("{} ({r})", spec.method.display_name()),
                None => spec.method.display_name().to_string(),
            },
            _ => spec.method.display_name().to_string(),
        }
    }

    /// The scores and the unseen-task learning curves per label.
    fn scores(&self) -> anyhow::Result<(StudyResults, BTreeMap<String, Vec<Curve>>)> {
        let study = self.study;
        let mut scores = StudyResults::default();
        let mut curves: BTreeMap<String, Vec<Curve>> = BTreeMap::new();
        for (spec, results) in study.specs.iter().zip(self.results) {
            let curve = (study.preset.eval_every > 0)
                .then(|| Curve::load(&spec.dir.join("metrics.jsonl"), Split::Test))
                .transpose()?;
            let problem = scores.problem_mut(study.problem(), &study.name);
            match (study.ablation, spec.prompt_len, spec.quality) {
                // The ablation tables are the paper's: unseen tasks only.
                (Some(Ablation::PromptLength), Some(len), _) => {
                    problem.add_prompt_length(len, &results["test"]);
                }
                (Some(Ablation::DataQuality), _, Some(q)) => problem.add_ablation(
                    AblationTable::DataQuality,
                    &q.to_string(),
                    spec.method,
                    &results["test"],
                ),
                (Some(Ablation::SparseReward), _, _) => {
                    let reward = spec.reward.map(|r| r.to_string()).unwrap_or_default();
                    problem.add_ablation(
                        AblationTable::SparseReward,
                        &reward,
                        spec.method,
                        &results["test"],
                    );
                }
                _ => {
                    for r in results.values() {
                        problem.add(spec.method, r);
                    }
                    if let Some(curve) = &curve {
                        problem.add_curve(spec.method, curve);
                    }
                }
            }
            if let Some(curve) = curve {
                curves.entry(self.label(spec)).or_default().push(curve);
            }
        }
        Ok((scores, curves))
    }

    /// The rollout films: each label's first-seed run's recorded unseen-task episode, copied
    /// to `OUT/rollouts/LABEL.gif`, with its caption. Runs evaluated before the recorder
    /// existed have none and are left out.
    fn rollouts(&self) -> anyhow::Result<Vec<(String, PathBuf)>> {
        let study = self.study;
        let dir = study.out().join("rollouts");
        let mut films = Vec::new();
        for spec in study
            .specs
            .iter()
            .filter(|s| study.preset.seeds.first() == Some(&s.seed))
        {
            let run_films = rollouts_dir(&spec.dir);
            let mut sidecars: Vec<PathBuf> = match std::fs::read_dir(&run_films) {
                Ok(entries) => entries
                    .map(|e| e.map(|e| e.path()))
                    .collect::<Result<_, _>>()
                    .with_context(|| format!("reading {}", run_films.display()))?,
                Err(_) => continue,
            };
            sidecars.retain(|p| p.extension().is_some_and(|e| e == "json"));
            sidecars.sort();
            let Some(sidecar) = sidecars.first() else {
                continue;
            };
            let recording: Recording = eval::io::load_json(sidecar)?;
            let label = self.label(spec);
            let source = sidecar.with_extension("gif");
            let bytes =
                std::fs::read(&source).with_context(|| format!("reading {}", source.display()))?;
            let target = dir.join(format!("{}.gif", slug(&label)));
            std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
            eval::io::write_atomic(&target, &bytes)?;
            let o = recording.outcome;
            let end = match (o.fault, o.success) {
                (Some(f), _) => format!(", ended by a physics fault ({f})"),
                (None, true) => ", success".to_string(),
                (None, false) => String::new(),
            };
            films.push((
                format!(
                    "{label}, seed {}: unseen task {}, episode {}, {} steps, return {:.1}{end}",
                    spec.seed, recording.task, recording.episode, o.length, o.ret
                ),
                target,
            ));
        }
        Ok(films)
    }

    /// Writes `OUT/report.md`, `OUT/results.json` and the learning-curve plots.
    pub fn write(&self) -> anyhow::Result<()> {
        let study = self.study;
        let (out, name, preset) = (study.out(), &study.name, &study.preset);
        let (scores, curves) = self.scores()?;
        let title = format!("{name}: zero-shot study, preset '{}'", preset.name);
        let mut plot = LearningCurvePlot::new(format!("{name} (unseen tasks)"));
        let order: Vec<String> = match study.ablation {
            Some(Ablation::PromptLength) => eval::PROMPT_LENGTHS
                .iter()
                .map(|l| format!("L = {l}"))
                .collect(),
            Some(Ablation::DataQuality) => labelled(&study.methods, &ABLATION_QUALITIES),
            Some(Ablation::SparseReward) => labelled(&study.methods, &eval::REWARDS),
            None => study
                .methods
                .iter()
                .map(|m| m.display_name().to_string())
                .collect(),
        };
        for label in order {
            if let Some(runs) = curves.get(&label) {
                plot = plot.curve(label, MeanCurve::over_seeds(runs)?);
            }
        }
        let curves_stem = match study.ablation {
            Some(Ablation::PromptLength) => "prompt_length_curves",
            Some(Ablation::DataQuality) => "data_quality_curves",
            Some(Ablation::SparseReward) => "sparse_reward_curves",
            None => "learning_curves",
        };
        let stem = out.join(curves_stem);
        let mut report = Report::new(title, scores).plot(
            "Zero-shot normalised score on the unseen tasks during training (mean ± 1 std over \
             seeds)",
            plot.write(&stem)?,
        );
        for (caption, gif) in self.rollouts()? {
            report = report.rollout(caption, gif);
        }
        let preset_json = serde_json::to_value(preset)?;
        for (k, v) in preset_json.as_object().expect("a preset is a struct") {
            report = report.hyperparameter(k.clone(), v.to_string());
        }
        // the settings each run was trained with, as stored in its config.toml
        let configs = study
            .specs
            .iter()
            .map(|spec| load_run_config(&spec.dir))
            .collect::<anyhow::Result<Vec<_>>>()?;
        for (spec, config) in study.specs.iter().zip(&configs) {
            report = report.hyperparameter(
                format!(
                    "{} (seed {}): context K, prompt tokens, lr, warm-up steps",
                    self.label(spec),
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
        if let Some(config) = configs.first() {
            report = report
                .hyperparameter("weight decay", config.train.optim.weight_decay)
                .hyperparameter("grad clip", config.train.optim.grad_clip)
                .hyperparameter("dropout", config.train.model.dropout)
                .hyperparameter("rtg scale", config.train.rtg_scale)
                .hyperparameter("state statistics", "training tasks only")
                .hyperparameter(
                    "products: precision → kernel (CPU features)",
                    products(&configs),
                );
        }
        let m = self.dataset.manifest();
        report = report
            .hyperparameter("dataset", study.data.display())
            .hyperparameter(
                "dataset source",
                format!(
                    "{} ({} episodes per task, {} reward, episodes end at {}, at most {} steps)",
                    m.generator, m.episodes_per_task, m.reward, m.episode_end, m.episode_len
                ),
            );
        let mut stages = load_stages(&stages_path(out))?;
        for spec in &study.specs {
            stages.extend(load_stages(&stages_path(&spec.dir))?);
        }
        for (stage, secs) in &stages {
            report = report.stage_time(stage.clone(), *secs);
        }
        let info = StudyInfo {
            problem: study.problem().to_string(),
            preset: preset.name.to_string(),
            seeds: preset.seeds.clone(),
            methods: study.methods.iter().map(|m| m.id().to_string()).collect(),
            ablation: study.ablation == Some(Ablation::PromptLength),
            data_ablation: match study.ablation {
                Some(Ablation::DataQuality) => Some(AblationTable::DataQuality.id().into()),
                Some(Ablation::SparseReward) => Some(AblationTable::SparseReward.id().into()),
                _ => None,
            },
            curves: curves_stem.to_string(),
            wall_seconds: stages.values().sum(),
            commit: data_gen::BUILD_COMMIT.to_string(),
        };
        eval::io::save_json(&StudyInfo::path(out), &info)?;
        for (k, v) in versions() {
            report = report.version(k, v);
        }
        // the builds that trained the runs: the report may be written again by a later one
        let mut trained: Vec<&str> = configs
            .iter()
            .map(|c| c.build_commit.as_deref().unwrap_or("unrecorded"))
            .collect();
        trained.sort_unstable();
        trained.dedup();
        report = report.version("git commit (runs trained by)", trained.join(", "));
        let files = report.write(out)?;
        println!(
            "wrote {} and {}",
            files.markdown.display(),
            files.results.display()
        );
        Ok(())
    }
}

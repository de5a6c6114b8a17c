//! `mpdt data summary`: per task, the returns of every quality in a generation root and the
//! expert's behaviour, as a Markdown table (`docs/results/*-data.md`) or JSON.
//!
//! Returns come from the manifests (`return_mean`, `return_std` of the stored main episodes).
//! The behaviour metric is computed from the expert dataset's observations, so it checks what
//! the files hold, not what the generator believed (issue 6's expert criteria):
//!
//! - cheetah-vel: mean |v − v_goal| over the second half of each episode (steps ⌊T/2⌋..T−1),
//!   averaged over episodes; v = (x_{t+1} − x_t)/dt from the torso x in consecutive
//!   observations (`obs[OBS_TORSO_X]`), the velocity the reward scores. The instantaneous
//!   `obs[OBS_VX]` swings by up to 0.3 m/s within a stride, so it would score the gait's
//!   oscillation rather than the tracking. Pass: ≤ 0.15 m/s.
//! - ant-dir: mean velocity along the task direction, v·(cos θ, sin θ) with v the root's
//!   world-frame linear velocity `obs[OBS_LINEAR_VELOCITY..+2]`, over all steps of each
//!   episode, averaged over episodes. Pass: ≥ 1 m/s.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use physics_envs::tasks::{ant_dir, cheetah_vel};
use physics_envs::{RewardVariant, Split};
use serde::Serialize;

use crate::dataset::MANIFEST;
use crate::sac_gen::SacMode;
use crate::sac_rollouts::RolloutPlan;
use crate::{DataError, Dataset, Episode, Quality, SacGenConfig};

/// Largest passing cheetah-vel tracking error, m/s (issue 6).
pub const CHEETAH_MAX_TRACKING_ERROR: f32 = 0.15;
/// Smallest passing ant-dir speed along the goal direction, m/s (issue 6).
pub const ANT_MIN_SPEED: f32 = 1.0;

/// The qualities in the order a summary lists them.
const QUALITIES: [Quality; 3] = [Quality::Random, Quality::Medium, Quality::Expert];

/// What an expert's behaviour is measured by.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum BehaviourKind {
    /// cheetah-vel: mean |v − v_goal| over each episode's second half, m/s (v from the torso's
    /// displacement per step); lower is better.
    TrackingError,
    /// ant-dir: mean velocity along the goal direction, m/s; higher is better.
    DirectionalSpeed,
}

impl BehaviourKind {
    /// The metric of `problem`, if its [`crate::recipe`] has one.
    pub fn of(problem: &str) -> Option<Self> {
        crate::recipe::recipe(problem).and_then(|r| r.criterion)
    }

    /// The pass threshold, m/s.
    pub fn threshold(self) -> f32 {
        match self {
            Self::TrackingError => CHEETAH_MAX_TRACKING_ERROR,
            Self::DirectionalSpeed => ANT_MIN_SPEED,
        }
    }

    /// Whether `value` meets the threshold.
    pub fn passes(self, value: f32) -> bool {
        match self {
            Self::TrackingError => value <= self.threshold(),
            Self::DirectionalSpeed => value >= self.threshold(),
        }
    }

    /// The metric of one episode of a task with parameter `param` (see the module doc).
    pub fn episode_value(self, param: &[f32], obs_dim: usize, episode: &Episode) -> f32 {
        let rows = episode.observations.chunks_exact(obs_dim);
        let values: Vec<f64> = match self {
            Self::TrackingError => {
                let x: Vec<f32> = rows.map(|o| o[cheetah_vel::OBS_TORSO_X]).collect();
                x.windows(2)
                    .skip(episode.len() / 2)
                    .map(|w| f64::from(((w[1] - w[0]) / cheetah_vel::ENV_DT - param[0]).abs()))
                    .collect()
            }
            Self::DirectionalSpeed => {
                let (c, s) = (param[0].cos(), param[0].sin());
                let v = ant_dir::OBS_LINEAR_VELOCITY;
                rows.map(|o| f64::from(o[v] * c + o[v + 1] * s)).collect()
            }
        };
        mean(&values) as f32
    }

    /// The metric over `episodes`: the mean of their [`Self::episode_value`]s.
    pub fn value(self, param: &[f32], obs_dim: usize, episodes: &[Episode]) -> f32 {
        let per_episode: Vec<f64> = episodes
            .iter()
            .map(|e| f64::from(self.episode_value(param, obs_dim, e)))
            .collect();
        mean(&per_episode) as f32
    }

    /// The table header of the metric column.
    fn header(self) -> String {
        match self {
            Self::TrackingError => format!(
                "expert mean \\|v_x − v_goal\\|, 2nd half (m/s, pass ≤ {})",
                self.threshold()
            ),
            Self::DirectionalSpeed => {
                format!("expert speed along θ (m/s, pass ≥ {})", self.threshold())
            }
        }
    }
}

fn mean(values: &[f64]) -> f64 {
    values.iter().sum::<f64>() / values.len().max(1) as f64
}

/// Mean ± standard deviation of a quality's episode returns on one task.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ReturnStats {
    /// Mean return of the stored main episodes.
    pub mean: f32,
    /// Their standard deviation.
    pub std: f32,
}

/// The expert's measured behaviour on one task.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Behaviour {
    /// Metric value, m/s.
    pub value: f32,
    /// Whether it meets [`BehaviourKind::threshold`].
    pub pass: bool,
}

/// One task's row.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TaskSummary {
    /// Task index.
    pub index: usize,
    /// Task parameter c.
    pub param: Vec<f32>,
    /// Train or test.
    pub split: Split,
    /// Random-quality returns, if that dataset exists.
    pub random: Option<ReturnStats>,
    /// Medium-quality returns, if that dataset exists.
    pub medium: Option<ReturnStats>,
    /// Expert-quality returns, if that dataset exists.
    pub expert: Option<ReturnStats>,
    /// The expert's behaviour, if the problem has a metric and the expert dataset exists.
    pub behaviour: Option<Behaviour>,
}

/// The summary of a generation root.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DataSummary {
    /// The directory summarised.
    pub root: PathBuf,
    /// Problem id.
    pub problem: String,
    /// The qualities found, in the order random, medium, expert.
    pub qualities: Vec<Quality>,
    /// Generators of the datasets, each with its qualities when they differ
    /// (`uniform-random (random), sac-snapshot-rollout (medium, expert)`).
    pub generator: String,
    /// Reward variant.
    pub reward: RewardVariant,
    /// Seed.
    pub seed: u64,
    /// Main episodes per task.
    pub episodes_per_task: usize,
    /// Generation wall time, seconds: the largest one the manifests record.
    pub wall_seconds: Option<f64>,
    /// The expert metric, if the problem has one.
    pub behaviour_kind: Option<BehaviourKind>,
    /// Tasks passing the expert criterion, out of those measured.
    pub passing: Option<(usize, usize)>,
    /// The SAC generation's settings (`ROOT/streams/config.json`), if `root` is a generation
    /// root.
    pub sac: Option<SacGenConfig>,
    /// Which policy snapshots the medium and expert episodes were rolled out from
    /// (`ROOT/rollouts.json`), if the datasets are rollouts.
    pub rollouts: Option<RolloutPlan>,
    /// Per-task rows, in task-index order.
    pub tasks: Vec<TaskSummary>,
}

/// The datasets' generators: one name if all share it, else each with its qualities.
fn generators(datasets: &[(Quality, Dataset)]) -> String {
    let mut by_name: Vec<(&str, Vec<String>)> = Vec::new();
    for (q, d) in datasets {
        let name = d.manifest().generator.as_str();
        match by_name.iter_mut().find(|(n, _)| *n == name) {
            Some((_, qs)) => qs.push(q.to_string()),
            None => by_name.push((name, vec![q.to_string()])),
        }
    }
    if let [(name, _)] = by_name.as_slice() {
        return (*name).to_string();
    }
    by_name
        .iter()
        .map(|(n, qs)| format!("{n} ({})", qs.join(", ")))
        .collect::<Vec<_>>()
        .join(", ")
}

/// `path` parsed as JSON, if the file exists.
fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> Result<Option<T>, DataError> {
    match std::fs::read(path) {
        Ok(bytes) => serde_json::from_slice(&bytes)
            .map(Some)
            .map_err(|e| DataError::malformed(path, e.to_string())),
        Err(_) => Ok(None),
    }
}

/// The datasets of `root`: `root` itself if it holds a manifest, else whichever of
/// `root/{random,medium,expert}/manifest.json` exist.
fn open_datasets(root: &Path) -> Result<Vec<(Quality, Dataset)>, DataError> {
    if root.join(MANIFEST).exists() {
        let data = Dataset::open(root)?;
        let quality = data.manifest().quality.parse()?;
        return Ok(vec![(quality, data)]);
    }
    let mut found = Vec::new();
    for quality in QUALITIES {
        let dir = root.join(quality.to_string());
        if dir.join(MANIFEST).exists() {
            found.push((quality, Dataset::open(&dir)?));
        }
    }
    if found.is_empty() {
        return Err(DataError::malformed(
            root,
            "no dataset here: neither manifest.json nor random/, medium/ or expert/ with one",
        ));
    }
    Ok(found)
}

/// Summarises the datasets under `root` (see `open_datasets` for which): reads every
/// manifest, checks they describe the same problem and tasks, and measures the expert's
/// behaviour from its verified `.npz` files.
pub fn summarize(root: &Path) -> Result<DataSummary, DataError> {
    let datasets = open_datasets(root)?;
    let first = datasets[0].1.manifest();
    for (_, data) in &datasets[1..] {
        let m = data.manifest();
        let same_tasks = m.tasks.len() == first.tasks.len()
            && m.tasks
                .iter()
                .zip(&first.tasks)
                .all(|(a, b)| a.index == b.index);
        if m.problem != first.problem || !same_tasks {
            return Err(DataError::malformed(
                data.dir().join(MANIFEST),
                format!(
                    "problem '{}' with {} tasks does not match {} ('{}', {} tasks)",
                    m.problem,
                    m.tasks.len(),
                    datasets[0].1.dir().join(MANIFEST).display(),
                    first.problem,
                    first.tasks.len()
                ),
            ));
        }
    }
    let kind = BehaviourKind::of(&first.problem);
    let expert = datasets
        .iter()
        .find(|(q, _)| *q == Quality::Expert)
        .map(|(_, d)| d);
    let mut tasks = Vec::with_capacity(first.tasks.len());
    for record in &first.tasks {
        let returns = |quality: Quality| {
            let (_, data) = datasets.iter().find(|(q, _)| *q == quality)?;
            let r = data.manifest().task(record.index)?;
            Some(ReturnStats {
                mean: r.return_mean,
                std: r.return_std,
            })
        };
        let behaviour = match (kind, expert) {
            (Some(kind), Some(data)) => {
                let episodes = data.task(record.index)?.episodes();
                let value = kind.value(&record.param, data.manifest().obs_dim, &episodes);
                Some(Behaviour {
                    value,
                    pass: kind.passes(value),
                })
            }
            _ => None,
        };
        tasks.push(TaskSummary {
            index: record.index,
            param: record.param.clone(),
            split: record.split,
            random: returns(Quality::Random),
            medium: returns(Quality::Medium),
            expert: returns(Quality::Expert),
            behaviour,
        });
    }
    let measured: Vec<bool> = tasks
        .iter()
        .filter_map(|t| t.behaviour.map(|b| b.pass))
        .collect();
    Ok(DataSummary {
        sac: read_json(&root.join("streams").join("config.json"))?,
        rollouts: read_json(&root.join("rollouts.json"))?,
        root: root.to_path_buf(),
        problem: first.problem.clone(),
        qualities: datasets.iter().map(|(q, _)| *q).collect(),
        generator: generators(&datasets),
        reward: first.reward,
        seed: first.seed,
        episodes_per_task: first.episodes_per_task,
        wall_seconds: datasets
            .iter()
            .filter_map(|(_, d)| d.manifest().wall_seconds)
            .reduce(f64::max),
        behaviour_kind: kind.filter(|_| expert.is_some()),
        passing: (!measured.is_empty())
            .then(|| (measured.iter().filter(|&&p| p).count(), measured.len())),
        tasks,
    })
}

/// `h h mm min (s s)` for a duration in seconds.
fn duration(seconds: f64) -> String {
    let minutes = (seconds / 60.0).round() as u64;
    format!(
        "{} h {:02} min ({seconds:.0} s)",
        minutes / 60,
        minutes % 60
    )
}

impl DataSummary {
    /// The summary as Markdown: a heading, the provenance line, the per-task table and the
    /// expert criterion's tally.
    pub fn to_markdown(&self) -> String {
        let mut out = String::new();
        let qualities: Vec<String> = self.qualities.iter().map(ToString::to_string).collect();
        let _ = writeln!(out, "# {} datasets\n", self.problem);
        let _ = writeln!(
            out,
            "`mpdt data summary {}`: {} data from `{}`, {} reward, seed {}, {} episodes per task.",
            self.root.display(),
            qualities.join(" / "),
            self.generator,
            self.reward,
            self.seed,
            self.episodes_per_task
        );
        if let Some(sac) = &self.sac {
            let mode = match sac.mode {
                SacMode::PerTask => "one single-task learner per task".to_string(),
                SacMode::MultiTask { learners } => {
                    format!("{learners} goal-conditioned multi-task learners")
                }
            };
            let _ = writeln!(
                out,
                "SAC: {mode}, {} environment steps per task, {:?} hidden units, batch {}, \
                 {}-step warm-up per learner (`streams/config.json`).",
                sac.steps_per_task, sac.sac.hidden, sac.sac.batch_size, sac.sac.learning_starts
            );
        }
        if let Some(plan) = &self.rollouts {
            let last = plan.tasks.iter().map(|t| t.expert_round).max().unwrap_or(0);
            let _ = writeln!(
                out,
                "Medium and expert episodes are rollouts of the learners' policy snapshots, \
                 sampling π(·|s): expert the final one (after round {last}, counting from 0), \
                 medium the one of the `medium snapshot` column, taken at the middle of the \
                 task's medium stream window (`rollouts.json`)."
            );
        }
        let wall = self
            .wall_seconds
            .map_or_else(|| "not recorded".to_string(), duration);
        let _ = writeln!(out, "Generation wall time: {wall}.");
        let _ = writeln!(
            out,
            "Returns: mean ± std over each dataset's stored main episodes (manifest \
             `return_mean`, `return_std`); the expert metric is computed from the expert `.npz` \
             observations.\n"
        );
        let mut header = vec!["task".to_string(), "param".into(), "split".into()];
        header.extend(self.qualities.iter().map(|q| format!("{q} return")));
        if let Some(kind) = self.behaviour_kind {
            header.push(kind.header());
            header.push("pass".into());
        }
        if self.rollouts.is_some() {
            header.push("medium snapshot (round)".into());
        }
        let _ = writeln!(out, "| {} |", header.join(" | "));
        let _ = writeln!(out, "|{}", "---|".repeat(header.len()));
        for t in &self.tasks {
            let params: Vec<String> = t.param.iter().map(|p| format!("{p:.4}")).collect();
            let mut row = vec![t.index.to_string(), params.join(", "), t.split.to_string()];
            for q in &self.qualities {
                let stats = match q {
                    Quality::Random => t.random,
                    Quality::Medium => t.medium,
                    Quality::Expert => t.expert,
                };
                row.push(
                    stats.map_or_else(|| "—".into(), |s| format!("{:.1} ± {:.1}", s.mean, s.std)),
                );
            }
            if self.behaviour_kind.is_some() {
                match t.behaviour {
                    Some(b) => {
                        row.push(format!("{:.3}", b.value));
                        row.push(if b.pass { "pass" } else { "FAIL" }.into());
                    }
                    None => row.extend(["—".to_string(), "—".to_string()]),
                }
            }
            if let Some(plan) = &self.rollouts {
                let round = plan.tasks.iter().find(|p| p.task == t.index);
                row.push(round.map_or_else(|| "—".into(), |p| p.medium_round.to_string()));
            }
            let _ = writeln!(out, "| {} |", row.join(" | "));
        }
        if let (Some(kind), Some((pass, of))) = (self.behaviour_kind, self.passing) {
            let _ = writeln!(
                out,
                "\nExpert criterion ({}): {pass} of {of} tasks pass.",
                match kind {
                    BehaviourKind::TrackingError => format!(
                        "mean |v_x − v_goal| over the second half of each episode ≤ {} m/s",
                        kind.threshold()
                    ),
                    BehaviourKind::DirectionalSpeed => format!(
                        "mean velocity along (cos θ, sin θ) ≥ {} m/s",
                        kind.threshold()
                    ),
                }
            );
        }
        out
    }
}

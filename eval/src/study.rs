//! The scores of a whole study (several problems × methods × seeds), collected from the runs'
//! stored `results.json` files and saved as the study's own `results.json`, the single source
//! of every number in `report.md`.
//!
//! Each cell is stored as `{"scores": [per seed], "mean": m, "std": s}`; the summary is what the
//! report prints and is checked against the scores when the file is read.

use std::collections::BTreeMap;
use std::path::Path;

use physics_envs::Split;
use serde::{Deserialize, Serialize};

use crate::io::{load_json, save_json};
use crate::{AblationTable, Curve, EvalError, EvalResults, Flatness, MeanStd, Method};

/// Serde for `key → per-seed scores` maps, written with their mean and std.
mod cells {
    use std::collections::BTreeMap;

    use serde::de::Error as _;
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    use crate::MeanStd;

    #[derive(Serialize, Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Cell {
        scores: Vec<f32>,
        mean: f32,
        std: f32,
    }

    pub fn serialize<K: Serialize + Ord, S: Serializer>(
        map: &BTreeMap<K, Vec<f32>>,
        serializer: S,
    ) -> Result<S::Ok, S::Error> {
        let mut cells = BTreeMap::new();
        for (k, scores) in map {
            let stat =
                MeanStd::of(scores).ok_or_else(|| serde::ser::Error::custom("empty cell"))?;
            cells.insert(
                k,
                Cell {
                    scores: scores.clone(),
                    mean: stat.mean,
                    std: stat.std,
                },
            );
        }
        cells.serialize(serializer)
    }

    pub fn deserialize<'de, K: Deserialize<'de> + Ord + std::fmt::Debug, D: Deserializer<'de>>(
        deserializer: D,
    ) -> Result<BTreeMap<K, Vec<f32>>, D::Error> {
        let cells = BTreeMap::<K, Cell>::deserialize(deserializer)?;
        cells
            .into_iter()
            .map(|(k, cell)| {
                let stat = MeanStd::of(&cell.scores)
                    .ok_or_else(|| D::Error::custom(format!("cell {k:?}: no scores")))?;
                let close = |a: f32, b: f32| (a - b).abs() <= 1e-5 * a.abs().max(1.0);
                if !close(stat.mean, cell.mean) || !close(stat.std, cell.std) {
                    return Err(D::Error::custom(format!(
                        "cell {k:?}: stored mean {} ± {} but scores {:?} give {} ± {}",
                        cell.mean, cell.std, cell.scores, stat.mean, stat.std
                    )));
                }
                Ok((k, cell.scores))
            })
            .collect()
    }
}

/// One problem's scores: per seed, the final mean normalised score of each run.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProblemScores {
    /// Problem id, e.g. `maze2d`.
    pub id: String,
    /// Table row label, e.g. "Maze2D" (physics_envs `ProblemSpec::name`).
    pub name: String,
    /// Unseen (test) tasks: method → per-seed scores.
    #[serde(with = "cells")]
    pub unseen: BTreeMap<Method, Vec<f32>>,
    /// Seen (training) tasks: method → per-seed scores.
    #[serde(with = "cells")]
    pub seen: BTreeMap<Method, Vec<f32>>,
    /// Task-Learned-DT on unseen tasks by learned-prompt length; empty when not run.
    #[serde(with = "cells")]
    pub prompt_length: BTreeMap<usize, Vec<f32>>,
    /// The data-quality ablation: training-data quality (`expert`, `medium`, `random`) →
    /// method → per-seed unseen-task score; empty when not run.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub data_quality: BTreeMap<String, MethodCells>,
    /// The sparse-reward ablation: reward (`dense`, `delayed`) → method → per-seed
    /// unseen-task score; empty when not run.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub sparse_reward: BTreeMap<String, MethodCells>,
    /// Unseen tasks: method → per-seed mean success rate.
    #[serde(with = "cells", default)]
    pub unseen_success: BTreeMap<Method, Vec<f32>>,
    /// Unseen tasks: method → per-seed mean score of the last [`LAST_EVALS`] evaluations of
    /// the learning curve, steadier than the final evaluation alone.
    #[serde(with = "cells", default)]
    pub unseen_last: BTreeMap<Method, Vec<f32>>,
    /// Unseen tasks: method → per-seed [`Flatness`] of the learning curve (where it flattens,
    /// by the rule a pilot's step count is read with).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub unseen_flat: BTreeMap<Method, Vec<Flatness>>,
    /// Unseen tasks one by one, by task index.
    #[serde(default)]
    pub unseen_tasks: BTreeMap<usize, TaskScores>,
    /// Evaluation episodes that ended in a physics fault, over all runs added.
    pub faults: usize,
}

/// Method → per-seed scores, as one cell per method.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(transparent)]
pub struct MethodCells {
    /// The scores.
    #[serde(with = "cells")]
    pub scores: BTreeMap<Method, Vec<f32>>,
}

/// How many of the last learning-curve evaluations [`ProblemScores::unseen_last`] averages.
pub const LAST_EVALS: usize = 5;

/// One unseen task's scores.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TaskScores {
    /// The task parameter c.
    pub param: Vec<f32>,
    /// Method → per-seed normalised score of the final evaluation.
    #[serde(with = "cells")]
    pub scores: BTreeMap<Method, Vec<f32>>,
}

impl ProblemScores {
    /// An empty entry.
    pub fn new(id: impl Into<String>, name: impl Into<String>) -> Self {
        Self {
            id: id.into(),
            name: name.into(),
            ..Self::default()
        }
    }

    /// Adds one run's (one seed's) final evaluation to the seen or unseen table by its split.
    pub fn add(&mut self, method: Method, results: &EvalResults) {
        let table = match results.split {
            Split::Test => &mut self.unseen,
            Split::Train => &mut self.seen,
        };
        table
            .entry(method)
            .or_default()
            .push(results.normalized_score_mean);
        self.faults += results.faults;
        if results.split == Split::Test {
            self.unseen_success
                .entry(method)
                .or_default()
                .push(results.success_rate_mean);
            for t in &results.per_task {
                let row = self.unseen_tasks.entry(t.index).or_default();
                row.param.clone_from(&t.param);
                row.scores
                    .entry(method)
                    .or_default()
                    .push(t.normalized_score);
            }
        }
    }

    /// Adds one seed's unseen-task learning curve: the mean of its last [`LAST_EVALS`]
    /// points (all of them if it has fewer) and where it flattens; an empty curve adds nothing.
    pub fn add_curve(&mut self, method: Method, curve: &Curve) {
        let tail = &curve.scores[curve.scores.len().saturating_sub(LAST_EVALS)..];
        if let Some(last) = MeanStd::of(tail) {
            self.unseen_last.entry(method).or_default().push(last.mean);
            self.unseen_flat
                .entry(method)
                .or_default()
                .push(Flatness::of(curve));
        }
    }

    /// Adds one seed's unseen-task score of `method` trained on `data` (a quality or a reward,
    /// by `table`) to that ablation's cells.
    pub fn add_ablation(
        &mut self,
        table: AblationTable,
        data: &str,
        method: Method,
        results: &EvalResults,
    ) {
        let cells = match table {
            AblationTable::DataQuality => &mut self.data_quality,
            AblationTable::SparseReward => &mut self.sparse_reward,
        };
        cells
            .entry(data.to_string())
            .or_default()
            .scores
            .entry(method)
            .or_default()
            .push(results.normalized_score_mean);
        self.faults += results.faults;
    }

    /// Adds one seed's unseen-task score of Task-Learned-DT with learned-prompt length `length`.
    pub fn add_prompt_length(&mut self, length: usize, results: &EvalResults) {
        self.prompt_length
            .entry(length)
            .or_default()
            .push(results.normalized_score_mean);
        self.faults += results.faults;
    }
}

/// The study's `results.json`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudyResults {
    /// Problems in table row order.
    pub problems: Vec<ProblemScores>,
}

impl StudyResults {
    /// The entry of problem `id`, created (as row `name`) if missing.
    pub fn problem_mut(&mut self, id: &str, name: &str) -> &mut ProblemScores {
        let pos = match self.problems.iter().position(|p| p.id == id) {
            Some(pos) => pos,
            None => {
                self.problems.push(ProblemScores::new(id, name));
                self.problems.len() - 1
            }
        };
        &mut self.problems[pos]
    }

    /// The range (fewest, most) of seeds over all cells, for the report's caption.
    pub fn seed_counts(&self) -> Option<(usize, usize)> {
        let counts = self.problems.iter().flat_map(|p| {
            p.unseen
                .values()
                .chain(p.seen.values())
                .chain(p.prompt_length.values())
                .chain(p.data_quality.values().flat_map(|c| c.scores.values()))
                .chain(p.sparse_reward.values().flat_map(|c| c.scores.values()))
                .map(Vec::len)
        });
        counts.fold(None, |acc, n| match acc {
            None => Some((n, n)),
            Some((lo, hi)) => Some((lo.min(n), hi.max(n))),
        })
    }

    /// Writes the file atomically.
    pub fn save(&self, path: &Path) -> Result<(), EvalError> {
        save_json(path, self)
    }

    /// Reads a file written by [`Self::save`], checking each cell's mean and std.
    pub fn load(path: &Path) -> Result<Self, EvalError> {
        load_json(path)
    }
}

//! `report.md`: the study's tables, plots, settings, timings and versions, assembled from stored
//! scores only (style anchors, "eval and CLI": tables and plots come from stored score files,
//! never from live runs). [`Report::write`] also saves the [`StudyResults`] it printed as
//! `results.json` beside it, so the two files cannot disagree.

use std::fmt::Write;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::io::write_atomic;
use physics_envs::Split;

use crate::improvement::improvement_table;
use crate::paper::PaperTable;
use crate::{
    EvalError, LAST_EVALS, MeanStd, Method, PlotFiles, ProblemScores, ScoreTable, StudyResults,
    paper_score,
};

/// A figure to embed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlotLink {
    /// Caption under the image.
    pub caption: String,
    /// The files; paths under the report directory are written relative to it.
    pub files: PlotFiles,
}

/// A rollout GIF to embed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RolloutLink {
    /// Caption under the animation.
    pub caption: String,
    /// The GIF; a path under the report directory is written relative to it.
    pub gif: PathBuf,
}

/// Wall time of one pipeline stage (gen, train, eval, ...).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StageTime {
    /// Stage name.
    pub stage: String,
    /// Seconds of wall time.
    pub seconds: f64,
}

/// Everything the report prints; the caller fills it from stored files.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[must_use = "Builder functions return the updated builder"]
pub struct Report {
    /// The heading.
    pub title: String,
    /// The scores.
    pub study: StudyResults,
    /// Figures in order.
    pub plots: Vec<PlotLink>,
    /// Rollout animations in order.
    #[serde(default)]
    pub rollouts: Vec<RolloutLink>,
    /// (setting, value) pairs of the preset / hyper-parameters, in order.
    pub hyperparameters: Vec<(String, String)>,
    /// Stage timings in order.
    pub stage_times: Vec<StageTime>,
    /// (component, version) pairs: crate version, commit, rustc, ...
    pub versions: Vec<(String, String)>,
    /// (problem, why) for each problem the report leaves out, so a reader of a combined report
    /// sees what is missing and why rather than a shorter table.
    #[serde(default)]
    pub absent: Vec<(String, String)>,
}

/// Where [`Report::write`] put its files.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ReportFiles {
    /// `report.md`.
    pub markdown: PathBuf,
    /// `results.json` of the whole study.
    pub results: PathBuf,
}

fn key_value_table(out: &mut String, header: (&str, &str), rows: &[(String, String)]) {
    writeln!(out, "| {} | {} |\n|:---|:---|", header.0, header.1).expect("writing to a String");
    for (k, v) in rows {
        writeln!(out, "| {k} | {v} |").expect("writing to a String");
    }
}

/// The methods table of `split` with the paper's row under each problem's.
fn with_paper(problems: &[ProblemScores], split: Split) -> ScoreTable {
    problems
        .iter()
        .fold(ScoreTable::methods("Problem"), |t, p| {
            let scores = match split {
                Split::Test => &p.unseen,
                Split::Train => &p.seen,
            };
            t.method_row(p.name.as_str(), scores).paper_row(
                format!("{} (paper)", p.name),
                &p.id,
                split,
            )
        })
}

/// The method comparison: unseen tasks grouped as the paper's tables, the improvement
/// table, seen tasks; each with the paper's rows.
fn comparison(out: &mut String, problems: &[ProblemScores]) {
    out.push_str(
        "## Zero-shot performance on unseen tasks\n\nEach problem's row is followed by the \
         paper's (mean ± std over its seeds 1, 6, 8), grouped as the paper's tables.\n",
    );
    for table in [PaperTable::Main, PaperTable::Ml10, PaperTable::Maze2d] {
        let rows: Vec<ProblemScores> = problems
            .iter()
            .filter(|p| PaperTable::of(&p.id) == table)
            .cloned()
            .collect();
        if !rows.is_empty() {
            writeln!(out, "\n### {}\n", table.caption()).expect("writing to a String");
            out.push_str(&with_paper(&rows, Split::Test).to_markdown());
        }
    }
    if let Some(table) = improvement_table(problems) {
        out.push_str(
            "\n## Performance improvement on unseen tasks\n\nDifferences of mean scores, \
             the paper's beside; *inside spread* when |Δ| is at most the sum of the two \
             methods' stds over seeds (their one-std bands overlap).\n\n",
        );
        out.push_str(&table);
    }
    out.push_str("\n## Performance on seen (training) tasks\n\n");
    out.push_str(&with_paper(problems, Split::Train).to_markdown());
}

/// `mean ± std` of per-seed values, or "–".
fn cell(values: Option<&Vec<f32>>) -> String {
    values
        .and_then(|v| MeanStd::of(v))
        .map_or_else(|| "–".into(), |s| s.cell())
}

/// One problem's unseen-task details: per method the final score, the mean of the last
/// evaluations during training, the success rate and the paper's score; then per task.
fn unseen_details(out: &mut String, p: &ProblemScores) {
    // the flat-from column, for studies whose results record it
    let flat = !p.unseen_flat.is_empty();
    let (flat_head, flat_rule) = if flat {
        (" curve flat from iteration |", "---:|")
    } else {
        ("", "")
    };
    writeln!(
        out,
        "\n## {}: unseen tasks in detail\n\n| Method | final score | mean of the last {LAST_EVALS} \
         evaluations | success rate |{flat_head} paper |\n|:---|---:|---:|---:|{flat_rule}---:|",
        p.name,
    )
    .expect("writing to a String");
    for m in Method::all().iter().filter(|m| p.unseen.contains_key(m)) {
        let paper = paper_score(&p.id, Split::Test, *m).map_or_else(|| "–".into(), |s| s.cell());
        let flat_cell = if flat {
            let seeds = p.unseen_flat.get(m).map_or_else(
                || "–".into(),
                |seeds| {
                    seeds
                        .iter()
                        .map(|f| f.cell())
                        .collect::<Vec<_>>()
                        .join(", ")
                },
            );
            format!(" {seeds} |")
        } else {
            String::new()
        };
        writeln!(
            out,
            "| {} | {} | {} | {} |{flat_cell} {paper} |",
            m.display_name(),
            cell(p.unseen.get(m)),
            cell(p.unseen_last.get(m)),
            cell(p.unseen_success.get(m)),
        )
        .expect("writing to a String");
    }
    if flat {
        writeln!(
            out,
            "\n*Curve flat from*, per seed: the learning curve's plateau is its last half (level: \
             their mean, noise: their std); a curve whose plateau half still trends (least-squares \
             slope beyond two standard errors) is *rising* or *falling*; otherwise it is flat \
             from the end of the first window of three evaluations after which every window's \
             mean lies within the noise of the level (*unsettled* if a window inside the plateau \
             half does not; `eval::plateau`)."
        )
        .expect("writing to a String");
    }
    if p.unseen_tasks.is_empty() {
        return;
    }
    let table = p
        .unseen_tasks
        .iter()
        .fold(ScoreTable::methods("task (c)"), |t, (index, task)| {
            let c: Vec<String> = task.param.iter().map(|x| format!("{x:.3}")).collect();
            t.method_row(format!("{index} ({})", c.join(", ")), &task.scores)
        });
    writeln!(
        out,
        "\nNormalised score per unseen task (final evaluation):\n"
    )
    .expect("writing to a String");
    out.push_str(&table.to_markdown());
}

impl Report {
    /// A report of `study` under `title`, with no figures or metadata yet.
    pub fn new(title: impl Into<String>, study: StudyResults) -> Self {
        Self {
            title: title.into(),
            study,
            plots: Vec::new(),
            rollouts: Vec::new(),
            hyperparameters: Vec::new(),
            stage_times: Vec::new(),
            versions: Vec::new(),
            absent: Vec::new(),
        }
    }

    /// Embeds a figure.
    pub fn plot(mut self, caption: impl Into<String>, files: PlotFiles) -> Self {
        self.plots.push(PlotLink {
            caption: caption.into(),
            files,
        });
        self
    }

    /// Embeds a rollout GIF.
    pub fn rollout(mut self, caption: impl Into<String>, gif: PathBuf) -> Self {
        self.rollouts.push(RolloutLink {
            caption: caption.into(),
            gif,
        });
        self
    }

    /// Adds a setting of the preset.
    pub fn hyperparameter(mut self, name: impl Into<String>, value: impl ToString) -> Self {
        self.hyperparameters.push((name.into(), value.to_string()));
        self
    }

    /// Adds a stage's wall time.
    pub fn stage_time(mut self, stage: impl Into<String>, seconds: f64) -> Self {
        self.stage_times.push(StageTime {
            stage: stage.into(),
            seconds,
        });
        self
    }

    /// Names a problem the report does not cover, with the reason.
    pub fn absent(mut self, problem: impl Into<String>, why: impl Into<String>) -> Self {
        self.absent.push((problem.into(), why.into()));
        self
    }

    /// Adds a component version.
    pub fn version(mut self, component: impl Into<String>, version: impl Into<String>) -> Self {
        self.versions.push((component.into(), version.into()));
        self
    }

    /// The Markdown text; `dir` is where it will live (links are made relative to it).
    pub fn to_markdown(&self, dir: &Path) -> String {
        let mut out = format!("# {}\n\n", self.title);
        let seeds = match self.study.seed_counts() {
            Some((lo, hi)) if lo == hi => format!("{lo} seeds"),
            Some((lo, hi)) => format!("{lo}–{hi} seeds"),
            None => "no seeds".into(),
        };
        writeln!(
            out,
            "Mean normalised score 100·(R − R_random)/(R_expert − R_random), averaged over the \
             tasks of a split, as mean ± population std over {seeds}; the best mean of each row \
             is bold. All numbers are read from `results.json`.\n"
        )
        .expect("writing to a String");
        let faults: usize = self.study.problems.iter().map(|p| p.faults).sum();
        if faults > 0 {
            writeln!(
                out,
                "**Warning:** {faults} evaluation episodes ended in a physics fault and were \
                 left out of the scores.\n"
            )
            .expect("writing to a String");
        }
        let problems = &self.study.problems;
        // the method comparison's tables, for the problems that have one (an ablation-only
        // study has its own tables below)
        let compared: Vec<ProblemScores> = problems
            .iter()
            .filter(|p| !p.unseen.is_empty() || !p.seen.is_empty())
            .cloned()
            .collect();
        if !compared.is_empty() {
            comparison(&mut out, &compared);
        }
        if !self.absent.is_empty() {
            out.push_str("\n## Problems not in this report\n\n");
            key_value_table(&mut out, ("problem", "why"), &self.absent);
        }
        for p in problems.iter().filter(|p| !p.unseen.is_empty()) {
            unseen_details(&mut out, p);
        }
        let ablated: Vec<_> = problems
            .iter()
            .filter(|p| !p.prompt_length.is_empty())
            .map(|p| (p.name.as_str(), &p.prompt_length))
            .collect();
        if !ablated.is_empty() {
            out.push_str("\n## Learned-prompt length ablation (Task-Learned-DT, unseen tasks)\n\n");
            out.push_str(&ScoreTable::by_prompt_length(ablated).to_markdown());
        }
        for p in problems.iter().filter(|p| !p.data_quality.is_empty()) {
            write!(
                out,
                "\n## Data-quality ablation on {} (unseen tasks)\n\nEach method trained on one \
                 quality of the SAC data and scored against the expert data's R_expert and \
                 R_random; Trajectory-DT prompted from the same quality.\n\n",
                p.name
            )
            .expect("writing to a String");
            out.push_str(&ScoreTable::by_data_quality(&p.id, &p.data_quality).to_markdown());
        }
        let sparse: Vec<_> = problems
            .iter()
            .filter(|p| !p.sparse_reward.is_empty())
            .map(|p| (p.id.as_str(), p.name.as_str(), &p.sparse_reward))
            .collect();
        if !sparse.is_empty() {
            out.push_str(
                "\n## Sparse-reward ablation (unseen tasks)\n\nEach method trained on the \
                 expert data with dense rewards and with every episode's return delayed to its \
                 last step, and evaluated under the same reward.\n\n",
            );
            out.push_str(&ScoreTable::by_sparse_reward(sparse).to_markdown());
        }
        let rel = |path: &Path| path.strip_prefix(dir).unwrap_or(path).display().to_string();
        if !self.plots.is_empty() {
            out.push_str("\n## Learning curves\n\n");
            for p in &self.plots {
                writeln!(
                    out,
                    "![{c}]({png})\n\n*{c}* ([SVG]({svg}))\n",
                    c = p.caption,
                    png = rel(&p.files.png),
                    svg = rel(&p.files.svg)
                )
                .expect("writing to a String");
            }
        }
        if !self.rollouts.is_empty() {
            out.push_str(
                "\n## Rollouts\n\nOne scored episode of an unseen task per method (its first \
                 evaluation episode), drawn from the simulator's collision geometry.\n\n",
            );
            for r in &self.rollouts {
                writeln!(
                    out,
                    "![{c}]({gif})\n\n*{c}*\n",
                    c = r.caption,
                    gif = rel(&r.gif)
                )
                .expect("writing to a String");
            }
        }
        if !self.hyperparameters.is_empty() {
            out.push_str("\n## Settings\n\n");
            key_value_table(&mut out, ("setting", "value"), &self.hyperparameters);
        }
        if !self.stage_times.is_empty() {
            out.push_str("\n## Wall time per stage\n\n| stage | seconds |\n|:---|---:|\n");
            for s in &self.stage_times {
                writeln!(out, "| {} | {:.1} |", s.stage, s.seconds).expect("writing to a String");
            }
            let total: f64 = self.stage_times.iter().map(|s| s.seconds).sum();
            writeln!(out, "| **total** | **{total:.1}** |").expect("writing to a String");
        }
        if !self.versions.is_empty() {
            out.push_str("\n## Versions\n\n");
            key_value_table(&mut out, ("component", "version"), &self.versions);
        }
        out
    }

    /// Writes `dir/report.md` and `dir/results.json` (the study scores), both atomically.
    pub fn write(&self, dir: &Path) -> Result<ReportFiles, EvalError> {
        self.write_files(ReportFiles {
            markdown: dir.join("report.md"),
            results: dir.join("results.json"),
        })
    }

    /// Writes the Markdown to `markdown` (e.g. `docs/results/standard.md`) and the scores
    /// beside it with the extension `.json`, both atomically.
    pub fn write_as(&self, markdown: &Path) -> Result<ReportFiles, EvalError> {
        self.write_files(ReportFiles {
            markdown: markdown.to_path_buf(),
            results: markdown.with_extension("json"),
        })
    }

    fn write_files(&self, files: ReportFiles) -> Result<ReportFiles, EvalError> {
        let dir = files.markdown.parent().unwrap_or(Path::new(""));
        self.study.save(&files.results)?;
        write_atomic(&files.markdown, self.to_markdown(dir).as_bytes())?;
        Ok(files)
    }
}

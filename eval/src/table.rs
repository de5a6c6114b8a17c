//! The paper's score tables in Markdown: one row per problem, cells "mean ± std" over seeds with
//! two decimals (population std, see [`crate::stats`]), the best mean of each row in bold
//! (paper Tables 2, 4, 6, 8).

use std::collections::BTreeMap;
use std::fmt::Write;

use physics_envs::{RewardVariant, Split};

use crate::{AblationTable, MeanStd, Method, MethodCells, paper_ablation, paper_score};

/// The learned-prompt lengths of the paper's ablation (Table 4).
pub const PROMPT_LENGTHS: [usize; 4] = [0, 3, 15, 30];

/// The training-data qualities of the paper's data-quality ablation, in its row order.
pub const DATA_QUALITIES: [&str; 3] = ["expert", "medium", "random"];

/// The methods of the paper's data-quality ablation, in its column order.
const DATA_QUALITY_METHODS: [Method; 3] =
    [Method::TaskLearnedDt, Method::TaskDt, Method::TrajectoryDt];

/// The rewards of the paper's sparse-reward ablation, in its column order within a method.
pub const REWARDS: [RewardVariant; 2] = [RewardVariant::Dense, RewardVariant::Delayed];

/// The methods of the paper's sparse-reward ablation, in its column order.
const SPARSE_REWARD_METHODS: [Method; 2] = [Method::TaskLearnedDt, Method::TaskDt];

/// One row: a label and one optional cell per column (`None` prints as "–").
#[derive(Debug, Clone, PartialEq)]
pub struct ScoreRow {
    /// Row label, e.g. "Maze2D".
    pub label: String,
    /// Per column, the mean ± std over seeds.
    pub cells: Vec<Option<MeanStd>>,
}

/// A table of per-seed score summaries.
#[derive(Debug, Clone, PartialEq)]
#[must_use = "Builder functions return the updated builder"]
pub struct ScoreTable {
    /// Header of the label column.
    pub corner: String,
    /// Column headers.
    pub columns: Vec<String>,
    /// Rows in insertion order.
    pub rows: Vec<ScoreRow>,
}

impl ScoreTable {
    /// An empty table with these headers.
    pub fn new(corner: impl Into<String>, columns: Vec<String>) -> Self {
        Self {
            corner: corner.into(),
            columns,
            rows: Vec::new(),
        }
    }

    /// Appends a row of per-column seed scores (an empty list gives an empty cell).
    ///
    /// # Panics
    /// If `seed_scores` does not have one entry per column.
    pub fn row(mut self, label: impl Into<String>, seed_scores: &[&[f32]]) -> Self {
        assert_eq!(
            seed_scores.len(),
            self.columns.len(),
            "ScoreTable::row: one cell per column"
        );
        self.rows.push(ScoreRow {
            label: label.into(),
            cells: seed_scores.iter().map(|s| MeanStd::of(s)).collect(),
        });
        self
    }

    /// The methods table (Tables 2, 6, 8): columns Task-Learned-DT, Task-DT, Trajectory-DT,
    /// Pure-Learned-DT, DT; rows are (problem name, method → per-seed scores).
    pub fn by_method<'a>(
        rows: impl IntoIterator<Item = (&'a str, &'a BTreeMap<Method, Vec<f32>>)>,
    ) -> Self {
        rows.into_iter()
            .fold(Self::methods("Problem"), |table, (label, scores)| {
                table.method_row(label, scores)
            })
    }

    /// An empty table with one column per method, in the paper's order.
    pub fn methods(corner: impl Into<String>) -> Self {
        Self::new(
            corner,
            Method::all()
                .into_iter()
                .map(|m| m.display_name().to_string())
                .collect(),
        )
    }

    /// Appends a row of a methods table from method → per-seed scores.
    pub fn method_row(self, label: impl Into<String>, scores: &BTreeMap<Method, Vec<f32>>) -> Self {
        let cells: Vec<&[f32]> = Method::all()
            .into_iter()
            .map(|m| scores.get(&m).map_or(&[][..], Vec::as_slice))
            .collect();
        self.row(label, &cells)
    }

    /// Appends the paper's row of a methods table for `problem`'s `split` tasks ("–" where
    /// the paper has no number); nothing if the paper has none at all.
    pub fn paper_row(self, label: impl Into<String>, problem: &str, split: Split) -> Self {
        let cells = Method::all()
            .into_iter()
            .map(|m| paper_score(problem, split, m))
            .collect();
        self.published_row(label, cells)
    }

    /// Appends a row of the paper's published cells, unless the paper has none of them.
    fn published_row(mut self, label: impl Into<String>, cells: Vec<Option<MeanStd>>) -> Self {
        if cells.iter().any(Option::is_some) {
            self.rows.push(ScoreRow {
                label: label.into(),
                cells,
            });
        }
        self
    }

    /// The prompt-length ablation (Table 4): columns L ∈ [`PROMPT_LENGTHS`]; rows are (problem
    /// name, L → per-seed scores).
    pub fn by_prompt_length<'a>(
        rows: impl IntoIterator<Item = (&'a str, &'a BTreeMap<usize, Vec<f32>>)>,
    ) -> Self {
        let columns = PROMPT_LENGTHS.map(|l| format!("L = {l}")).to_vec();
        rows.into_iter()
            .fold(Self::new("Problem", columns), |table, (label, scores)| {
                let cells = PROMPT_LENGTHS.map(|l| scores.get(&l).map_or(&[][..], Vec::as_slice));
                table.row(label, &cells)
            })
    }

    /// The data-quality ablation ("Ablating different data qualities on Cheetah-Velocity"):
    /// columns Task-Learned-DT, Task-DT, Trajectory-DT; per quality mpdt's row (quality →
    /// method → per-seed unseen scores of `problem`) and, where the paper has one, its row.
    pub fn by_data_quality(problem: &str, scores: &BTreeMap<String, MethodCells>) -> Self {
        let columns = DATA_QUALITY_METHODS
            .map(|m| m.display_name().to_string())
            .to_vec();
        let mut table = Self::new("Quality", columns);
        for q in DATA_QUALITIES {
            let label = format!("{}{}", q[..1].to_uppercase(), &q[1..]);
            if let Some(cells) = scores.get(q) {
                let seeds = DATA_QUALITY_METHODS
                    .map(|m| cells.scores.get(&m).map_or(&[][..], Vec::as_slice));
                table = table.row(label.clone(), &seeds);
            }
            let paper = DATA_QUALITY_METHODS
                .map(|m| paper_ablation(AblationTable::DataQuality, problem, q, m));
            table = table.published_row(format!("{label} (paper)"), paper.to_vec());
        }
        table
    }

    /// The sparse-reward ablation ("Ablation on sparse rewards"): columns Task-Learned-DT and
    /// Task-DT, each on dense and on delayed data; rows are (problem id, row label, reward →
    /// method → per-seed unseen scores), each followed by the paper's row where it has one.
    pub fn by_sparse_reward<'a>(
        rows: impl IntoIterator<Item = (&'a str, &'a str, &'a BTreeMap<String, MethodCells>)>,
    ) -> Self {
        let columns = SPARSE_REWARD_METHODS
            .iter()
            .flat_map(|m| REWARDS.map(|r| format!("{} ({r})", m.display_name())))
            .collect();
        let mut table = Self::new("Problem", columns);
        for (problem, label, scores) in rows {
            let seeds: Vec<&[f32]> = SPARSE_REWARD_METHODS
                .iter()
                .flat_map(|m| {
                    REWARDS.map(|r| {
                        scores
                            .get(&r.to_string())
                            .and_then(|c| c.scores.get(m))
                            .map_or(&[][..], Vec::as_slice)
                    })
                })
                .collect();
            table = table.row(label, &seeds);
            let paper: Vec<Option<MeanStd>> = SPARSE_REWARD_METHODS
                .iter()
                .flat_map(|&m| {
                    REWARDS.map(|r| {
                        paper_ablation(AblationTable::SparseReward, problem, &r.to_string(), m)
                    })
                })
                .collect();
            table = table.published_row(format!("{label} (paper)"), paper);
        }
        table
    }

    /// GitHub-flavoured Markdown; in each row every cell whose mean equals the row's maximum
    /// is bold.
    pub fn to_markdown(&self) -> String {
        let mut out = format!("| {} |", self.corner);
        for c in &self.columns {
            write!(out, " {c} |").expect("writing to a String");
        }
        out.push_str("\n|:---|");
        out.push_str(&"---:|".repeat(self.columns.len()));
        out.push('\n');
        for row in &self.rows {
            let best = row
                .cells
                .iter()
                .flatten()
                .map(|s| s.mean)
                .fold(f32::NEG_INFINITY, f32::max);
            write!(out, "| {} |", row.label).expect("writing to a String");
            for cell in &row.cells {
                match cell {
                    Some(s) if s.mean == best => write!(out, " **{}** |", s.cell()),
                    Some(s) => write!(out, " {} |", s.cell()),
                    None => write!(out, " – |"),
                }
                .expect("writing to a String");
            }
            out.push('\n');
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn methods_table_has_paper_columns_bold_best_and_dash_for_missing() {
        let scores: BTreeMap<Method, Vec<f32>> = [
            (Method::TaskLearnedDt, vec![20.0, 23.0, 26.0]),
            (Method::TaskDt, vec![17.5, 17.5, 17.5]),
            (Method::Dt, vec![1.0, 3.0]),
        ]
        .into_iter()
        .collect();
        let md = ScoreTable::by_method([("Maze2D", &scores)]).to_markdown();
        let lines: Vec<&str> = md.lines().collect();
        assert_eq!(
            lines[0],
            "| Problem | Task-Learned-DT | Task-DT | Trajectory-DT | Pure-Learned-DT | DT |"
        );
        assert_eq!(lines[1], "|:---|---:|---:|---:|---:|---:|");
        // std of 20, 23, 26 is √6 = 2.449; of 1, 3 it is 1.
        assert_eq!(
            lines[2],
            "| Maze2D | **23.00 ± 2.45** | 17.50 ± 0.00 | – | – | 2.00 ± 1.00 |"
        );
        assert_eq!(lines.len(), 3);
    }

    #[test]
    fn data_quality_table_puts_the_papers_row_under_each_quality() {
        let cells = |tl: f32, t: f32| MethodCells {
            scores: [(Method::TaskLearnedDt, vec![tl]), (Method::TaskDt, vec![t])]
                .into_iter()
                .collect(),
        };
        let scores: BTreeMap<String, MethodCells> = [
            ("expert".to_string(), cells(80.0, 90.0)),
            ("random".to_string(), cells(10.0, 5.0)),
        ]
        .into_iter()
        .collect();
        let md = ScoreTable::by_data_quality("cheetah-vel", &scores).to_markdown();
        let lines: Vec<&str> = md.lines().collect();
        assert_eq!(
            lines[0],
            "| Quality | Task-Learned-DT | Task-DT | Trajectory-DT |"
        );
        assert_eq!(lines[2], "| Expert | 80.00 ± 0.00 | **90.00 ± 0.00** | – |");
        assert_eq!(
            lines[3],
            "| Expert (paper) | 88.43 ± 3.15 | **92.29 ± 3.81** | 91.64 ± 1.83 |"
        );
        // no mpdt medium row, the paper's stays; then random
        assert_eq!(
            lines[4],
            "| Medium (paper) | **20.04 ± 0.16** | 19.30 ± 1.74 | 16.58 ± 3.72 |"
        );
        assert_eq!(lines[5], "| Random | **10.00 ± 0.00** | 5.00 ± 0.00 | – |");
        assert_eq!(lines.len(), 7);
        assert_eq!(ScoreTable::by_data_quality("maze2d", &scores).rows.len(), 2);
    }

    #[test]
    fn sparse_reward_table_pairs_dense_and_delayed_per_method() {
        let cells = MethodCells {
            scores: [(Method::TaskDt, vec![50.0])].into_iter().collect(),
        };
        let scores: BTreeMap<String, MethodCells> =
            [("delayed".to_string(), cells)].into_iter().collect();
        let md =
            ScoreTable::by_sparse_reward([("ant-dir", "Ant-Direction", &scores)]).to_markdown();
        let lines: Vec<&str> = md.lines().collect();
        assert_eq!(
            lines[0],
            "| Problem | Task-Learned-DT (dense) | Task-Learned-DT (delayed) | Task-DT (dense) | Task-DT (delayed) |"
        );
        assert_eq!(lines[2], "| Ant-Direction | – | – | – | **50.00 ± 0.00** |");
        assert_eq!(
            lines[3],
            "| Ant-Direction (paper) | **110.35 ± 9.10** | 102.15 ± 1.92 | 89.96 ± 4.41 | 88.92 ± 2.09 |"
        );
    }

    #[test]
    fn prompt_length_table_bolds_ties() {
        let scores: BTreeMap<usize, Vec<f32>> = [
            (0, vec![5.0]),
            (3, vec![7.0]),
            (15, vec![7.0]),
            (30, vec![6.0]),
        ]
        .into_iter()
        .collect();
        let md = ScoreTable::by_prompt_length([("ML1-Push", &scores)]).to_markdown();
        assert!(
            md.starts_with("| Problem | L = 0 | L = 3 | L = 15 | L = 30 |\n"),
            "{md}"
        );
        assert!(
            md.ends_with(
                "| ML1-Push | 5.00 ± 0.00 | **7.00 ± 0.00** | **7.00 ± 0.00** | 6.00 ± 0.00 |\n"
            ),
            "{md}"
        );
    }
}

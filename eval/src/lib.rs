//! Zero-shot evaluation: batched rollouts of a policy, normalised scores, learning curves,
//! tables, plots and reports.
//!
//! Flow: [`rollout()`] runs a [`BatchPolicy`] on a problem's tasks and gives a [`RolloutOutput`];
//! [`EvalResults::new`] scores it into a run's `results.json`; runs' results are gathered in a
//! [`StudyResults`]; [`ScoreTable`], [`LearningCurvePlot`] (from [`Curve`]s read from
//! `metrics.jsonl`) and [`Report`] turn stored scores into the paper's tables and figures.

pub mod curves;
pub mod dt_policy;
pub mod error;
pub mod film;
pub mod improvement;
pub mod io;
pub mod paper;
pub mod plateau;
pub mod plot;
pub mod policy;
pub mod record;
pub mod report;
pub mod results;
pub mod rollout;
pub mod score;
pub mod stats;
pub mod study;
pub mod table;
pub mod task;

pub use curves::{Curve, EvalLine, MeanCurve};
pub use error::EvalError;
pub use improvement::{Difference, improvement_table, improvements};
pub use model::Method;
pub use paper::{AblationTable, PaperTable, paper_ablation, paper_score};
pub use plateau::Flatness;
pub use plot::{LabelledCurve, LearningCurvePlot, PlotFiles};
pub use policy::{BatchPolicy, EpisodeContext};
pub use report::{PlotLink, Report, ReportFiles, RolloutLink, StageTime};
pub use results::{EvalResults, TaskResult};
pub use rollout::{
    DEFAULT_EPISODES_PER_TASK, EpisodeOutcome, RolloutConfig, RolloutObserver, RolloutOutput,
    TaskOutcome, rollout, rollout_observed,
};
pub use score::{ScoreRefs, normalized_score};
pub use stats::MeanStd;
pub use study::{LAST_EVALS, MethodCells, ProblemScores, StudyResults, TaskScores};
pub use table::{DATA_QUALITIES, PROMPT_LENGTHS, REWARDS, ScoreRow, ScoreTable};
pub use task::EvalTask;

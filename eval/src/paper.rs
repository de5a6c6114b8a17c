//! The paper's published scores (`assets/paper/scores.toml`), printed beside mpdt's in every
//! report so a reader never has to look them up.

use std::collections::BTreeMap;
use std::sync::OnceLock;

use physics_envs::Split;
use serde::Deserialize;

use crate::{MeanStd, Method};

/// The embedded score file.
const SCORES: (&str, &str) = (
    "assets/paper/scores.toml",
    include_str!("../../assets/paper/scores.toml"),
);

/// problem id → method → [mean, std].
type Table = BTreeMap<String, BTreeMap<Method, [f32; 2]>>;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ScoreFile {
    unseen: Table,
    seen: Table,
    /// problem id → training-data quality → method → [mean, std] (unseen tasks).
    data_quality: BTreeMap<String, Table>,
    /// problem id → reward (`dense`, `delayed`) → method → [mean, std] (unseen tasks).
    sparse_reward: BTreeMap<String, Table>,
}

/// The paper's ablation tables that vary the training data.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AblationTable {
    /// "Ablating different data qualities on Cheetah-Velocity": rows `expert`, `medium`,
    /// `random`.
    DataQuality,
    /// "Ablation on sparse rewards": rows `dense`, `delayed`.
    SparseReward,
}

fn file() -> &'static ScoreFile {
    static FILE: OnceLock<ScoreFile> = OnceLock::new();
    FILE.get_or_init(|| {
        toml::from_str(SCORES.1)
            .unwrap_or_else(|e| panic!("{} (embedded at build time): {e}", SCORES.0))
    })
}

/// The paper's score of `method` on `problem`'s `split` tasks (mean ± std over its three
/// seeds), if the paper reports one.
pub fn paper_score(problem: &str, split: Split, method: Method) -> Option<MeanStd> {
    let table = match split {
        Split::Test => &file().unseen,
        Split::Train => &file().seen,
    };
    let [mean, std] = *table.get(problem)?.get(&method)?;
    Some(MeanStd { mean, std, n: 3 })
}

/// The paper's unseen-task score of `method` trained on `problem`'s `data` (a quality or a
/// reward, by `table`), if it reports one.
pub fn paper_ablation(
    table: AblationTable,
    problem: &str,
    data: &str,
    method: Method,
) -> Option<MeanStd> {
    let file = file();
    let cells = match table {
        AblationTable::DataQuality => &file.data_quality,
        AblationTable::SparseReward => &file.sparse_reward,
    };
    let [mean, std] = *cells.get(problem)?.get(data)?.get(&method)?;
    Some(MeanStd { mean, std, n: 3 })
}

impl AblationTable {
    /// The name `mpdt reproduce --ablation` and a study's `data_ablation` give it.
    pub fn id(self) -> &'static str {
        match self {
            Self::DataQuality => "data-quality",
            Self::SparseReward => "sparse-reward",
        }
    }

    /// The table named `id` ([`Self::id`]), if any.
    pub fn from_id(id: &str) -> Option<Self> {
        [Self::DataQuality, Self::SparseReward]
            .into_iter()
            .find(|t| t.id() == id)
    }

    /// The problems the paper's table has rows for, by id.
    pub fn paper_problems(self) -> Vec<&'static str> {
        let file = file();
        let cells = match self {
            Self::DataQuality => &file.data_quality,
            Self::SparseReward => &file.sparse_reward,
        };
        cells.keys().map(String::as_str).collect()
    }
}

/// The paper's table a problem's unseen-task scores appear in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum PaperTable {
    /// "Comparison on five benchmark problems": the three ML1 problems, Ant-Direction and
    /// Cheetah-Velocity (and any problem the paper does not have).
    Main,
    /// "Comparison on ML10 tasks".
    Ml10,
    /// The appendix's "Comparison on Maze2D".
    Maze2d,
}

impl PaperTable {
    /// The table of `problem`.
    pub fn of(problem: &str) -> Self {
        match problem {
            "ml10" => Self::Ml10,
            "maze2d" => Self::Maze2d,
            _ => Self::Main,
        }
    }

    /// The paper's caption.
    pub fn caption(self) -> &'static str {
        match self {
            Self::Main => "Comparison on five benchmark problems",
            Self::Ml10 => "Comparison on ML10 tasks",
            Self::Maze2d => "Comparison on Maze2D",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_score_file_parses_and_holds_the_papers_cells() {
        let tl = paper_score("maze2d", Split::Test, Method::TaskLearnedDt).unwrap();
        assert_eq!((tl.mean, tl.std), (23.00, 2.56));
        let push = paper_score("ml1-push", Split::Train, Method::Dt).unwrap();
        assert_eq!((push.mean, push.std), (101.94, 3.48));
        assert!(paper_score("ml10", Split::Test, Method::Dt).is_none());
        assert!(paper_score("maze2d", Split::Train, Method::TaskDt).is_none());
        let cells: usize = file()
            .unseen
            .values()
            .chain(file().seen.values())
            .map(BTreeMap::len)
            .sum();
        assert_eq!(cells, 7 * 5 - 2 + 5 * 5);
        let dq = AblationTable::DataQuality;
        let medium = paper_ablation(dq, "cheetah-vel", "medium", Method::TrajectoryDt).unwrap();
        assert_eq!((medium.mean, medium.std), (16.58, 3.72));
        assert!(paper_ablation(dq, "cheetah-vel", "random", Method::Dt).is_none());
        let sr = AblationTable::SparseReward;
        assert_eq!(dq.paper_problems(), ["cheetah-vel"]);
        assert_eq!(
            sr.paper_problems(),
            ["ant-dir", "cheetah-vel", "ml1-pick-place"]
        );
        assert_eq!(AblationTable::from_id(sr.id()), Some(sr));
        assert_eq!(AblationTable::from_id("prompt-length"), None);
        let ant = paper_ablation(sr, "ant-dir", "delayed", Method::TaskLearnedDt).unwrap();
        assert_eq!((ant.mean, ant.std), (102.15, 1.92));
    }
}

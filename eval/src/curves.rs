//! Learning curves from `metrics.jsonl`: zero-shot score against training iteration, per seed,
//! then mean ± std over seeds (paper Figure 3).
//!
//! # The `metrics.jsonl` evaluation line
//!
//! A run's `metrics.jsonl` holds one JSON object per line. A line that carries an evaluation has
//! an integer `iter` (training iterations done when the checkpoint was evaluated) and an `eval`
//! object with at least `split` (`"test"` or `"train"`) and `normalized_score_mean`:
//!
//! ```text
//! {"iter":500,"eval":{"split":"test","normalized_score_mean":17.3, ...}}
//! ```
//!
//! [`EvalLine`] writes exactly that with the whole [`EvalResults`] as `eval`. Every other line
//! (training losses, lines without `eval`) and blank lines are skipped; other keys are ignored.
//! Evaluating both splits at one iteration gives two lines; one split twice at one iteration is
//! an error.

use std::path::Path;

use physics_envs::Split;
use serde::{Deserialize, Serialize};

use crate::io::read_text;
use crate::{EvalError, EvalResults, MeanStd};

/// One evaluation line of `metrics.jsonl`, for the trainer to write.
#[derive(Debug, Clone, Serialize)]
pub struct EvalLine<'a> {
    /// Training iterations done.
    pub iter: u64,
    /// The evaluation's results.
    pub eval: &'a EvalResults,
}

impl EvalLine<'_> {
    /// The line as compact JSON, without the trailing newline.
    pub fn to_json(&self) -> String {
        serde_json::to_string(self).expect("EvalResults serialises to JSON")
    }
}

#[derive(Deserialize)]
struct ParsedEval {
    split: Split,
    normalized_score_mean: f32,
}

#[derive(Deserialize)]
struct ParsedLine {
    iter: Option<u64>,
    eval: Option<ParsedEval>,
}

/// One seed's curve: the score of `split` at increasing iterations.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Curve {
    /// Iterations, strictly increasing.
    pub iters: Vec<u64>,
    /// Mean normalised score at each iteration.
    pub scores: Vec<f32>,
}

impl Curve {
    /// Extracts the `split` evaluations from the text of a `metrics.jsonl`; `path` names the
    /// file in errors. Points are sorted by iteration.
    pub fn parse(text: &str, split: Split, path: &Path) -> Result<Self, EvalError> {
        let mut points: Vec<(u64, f32, usize)> = Vec::new();
        for (i, raw) in text.lines().enumerate() {
            if raw.trim().is_empty() {
                continue;
            }
            let line: ParsedLine = serde_json::from_str(raw).map_err(|source| EvalError::Json {
                path: path.to_path_buf(),
                line: Some(i + 1),
                source,
            })?;
            let Some(eval) = line.eval.filter(|e| e.split == split) else {
                continue;
            };
            let iter = line.iter.ok_or_else(|| EvalError::Inconsistent {
                path: path.to_path_buf(),
                field: format!("line {}: iter", i + 1),
                message: "an eval line needs an integer `iter`".into(),
            })?;
            points.push((iter, eval.normalized_score_mean, i + 1));
        }
        points.sort_by_key(|p| p.0);
        if let Some(w) = points.windows(2).find(|w| w[0].0 == w[1].0) {
            return Err(EvalError::Inconsistent {
                path: path.to_path_buf(),
                field: format!("line {}: iter", w[1].2),
                message: format!(
                    "iter {} has a second {split} evaluation (line {})",
                    w[1].0, w[0].2
                ),
            });
        }
        Ok(Self {
            iters: points.iter().map(|p| p.0).collect(),
            scores: points.iter().map(|p| p.1).collect(),
        })
    }

    /// Reads `path` and extracts its `split` curve.
    pub fn load(path: &Path, split: Split) -> Result<Self, EvalError> {
        Self::parse(&read_text(path)?, split, path)
    }
}

/// Several seeds' curves aligned by iteration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MeanCurve {
    /// Iterations at which every seed was evaluated.
    pub iters: Vec<u64>,
    /// Mean over seeds at each iteration.
    pub mean: Vec<f32>,
    /// Population std over seeds at each iteration.
    pub std: Vec<f32>,
    /// Number of seeds.
    pub seeds: usize,
}

impl MeanCurve {
    /// Aligns `curves` on the iterations present in all of them (a seed that stopped early
    /// shortens the curve rather than making later points means over fewer seeds).
    pub fn over_seeds(curves: &[Curve]) -> Result<Self, EvalError> {
        let first = curves
            .first()
            .ok_or_else(|| EvalError::Input("no curves to average".into()))?;
        let mut out = Self {
            iters: Vec::new(),
            mean: Vec::new(),
            std: Vec::new(),
            seeds: curves.len(),
        };
        for &iter in &first.iters {
            let at: Option<Vec<f32>> = curves
                .iter()
                .map(|c| c.iters.binary_search(&iter).ok().map(|k| c.scores[k]))
                .collect();
            if let Some(stat) = at.as_deref().and_then(MeanStd::of) {
                out.iters.push(iter);
                out.mean.push(stat.mean);
                out.std.push(stat.std);
            }
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_eval_lines_of_one_split_and_skips_the_rest() {
        let text = concat!(
            "{\"iter\":10,\"loss\":0.5}\n",
            "{\"iter\":1000,\"eval\":{\"split\":\"test\",\"normalized_score_mean\":30.0}}\n",
            "\n",
            "{\"iter\":500,\"eval\":{\"split\":\"test\",\"normalized_score_mean\":10.0,\"x\":1}}\n",
            "{\"iter\":500,\"eval\":{\"split\":\"train\",\"normalized_score_mean\":99.0}}\n",
        );
        let c = Curve::parse(text, Split::Test, Path::new("m.jsonl")).unwrap();
        assert_eq!(c.iters, [500, 1000]);
        assert_eq!(c.scores, [10.0, 30.0]);
        let t = Curve::parse(text, Split::Train, Path::new("m.jsonl")).unwrap();
        assert_eq!(t.scores, [99.0]);
    }

    #[test]
    fn bad_lines_name_file_and_line() {
        let dup = "{\"iter\":5,\"eval\":{\"split\":\"test\",\"normalized_score_mean\":1}}\n\
                   {\"iter\":5,\"eval\":{\"split\":\"test\",\"normalized_score_mean\":2}}\n";
        let err = Curve::parse(dup, Split::Test, Path::new("run/metrics.jsonl")).unwrap_err();
        assert!(
            err.to_string()
                .contains("run/metrics.jsonl: field line 2: iter"),
            "{err}"
        );
        let broken = "{\"iter\":5}\n{\"iter\":";
        let err = Curve::parse(broken, Split::Test, Path::new("m.jsonl")).unwrap_err();
        assert!(err.to_string().starts_with("m.jsonl line 2:"), "{err}");
    }

    #[test]
    fn seeds_align_on_common_iterations() {
        let a = Curve {
            iters: vec![0, 500, 1000],
            scores: vec![0.0, 10.0, 20.0],
        };
        let b = Curve {
            iters: vec![0, 500],
            scores: vec![2.0, 20.0],
        };
        let m = MeanCurve::over_seeds(&[a, b]).unwrap();
        assert_eq!(m.iters, [0, 500]);
        assert_eq!(m.mean, [1.0, 15.0]);
        assert_eq!(m.std, [1.0, 5.0]);
        assert_eq!(m.seeds, 2);
    }
}

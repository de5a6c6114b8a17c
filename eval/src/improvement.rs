//! The paper's "Performance improvement" table: per problem, max(Task-DT, Task-Learned-DT) −
//! Trajectory-DT (what the minimalist prompt gains over demonstrations) and Task-Learned-DT −
//! Task-DT (what the learned prompt adds), in points of normalised score on unseen tasks, each
//! beside the paper's value and the seed spread.
//!
//! A difference is called *inside the seed spread* when |Δ| ≤ σ₁ + σ₂, the two means' population
//! stds over seeds: the one-std bands of the learning-curve figure overlap. With one seed there
//! is no spread and nothing is claimed.

use std::collections::BTreeMap;
use std::fmt::Write;

use physics_envs::Split;

use crate::{MeanStd, Method, ProblemScores, paper_score};

/// One difference of two method means.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Difference {
    /// Mean of the first minus mean of the second.
    pub delta: f32,
    /// σ₁ + σ₂.
    pub spread: f32,
    /// The fewer seeds of the two.
    pub seeds: usize,
}

impl Difference {
    fn between(a: MeanStd, b: MeanStd) -> Self {
        Self {
            delta: a.mean - b.mean,
            spread: a.std + b.std,
            seeds: a.n.min(b.n),
        }
    }

    /// Whether |Δ| ≤ σ₁ + σ₂; `None` with fewer than two seeds.
    pub fn inside_spread(&self) -> Option<bool> {
        (self.seeds >= 2).then_some(self.delta.abs() <= self.spread)
    }

    fn cell(&self) -> String {
        match self.inside_spread() {
            None => format!("{:+.2} (1 seed)", self.delta),
            Some(true) => format!("{:+.2} (inside spread {:.2})", self.delta, self.spread),
            Some(false) => format!("{:+.2} (beyond spread {:.2})", self.delta, self.spread),
        }
    }
}

/// The two differences of the paper's table, from method → mean ± std.
fn differences(of: impl Fn(Method) -> Option<MeanStd>) -> Option<(Difference, Difference)> {
    let (tl, t, traj) = (
        of(Method::TaskLearnedDt)?,
        of(Method::TaskDt)?,
        of(Method::TrajectoryDt)?,
    );
    let best = if tl.mean >= t.mean { tl } else { t };
    Some((Difference::between(best, traj), Difference::between(tl, t)))
}

/// mpdt's two differences on `p`'s unseen tasks, if it has the three methods.
pub fn improvements(p: &ProblemScores) -> Option<(Difference, Difference)> {
    let unseen: &BTreeMap<Method, Vec<f32>> = &p.unseen;
    differences(|m| unseen.get(&m).and_then(|s| MeanStd::of(s)))
}

/// The table over the problems that have Task-Learned-DT, Task-DT and Trajectory-DT; `None`
/// if none has.
pub fn improvement_table(problems: &[ProblemScores]) -> Option<String> {
    let mut out = String::from(
        "| Problem | max(Task-DT, Task-Learned-DT) − Trajectory-DT | paper | Task-Learned-DT − \
         Task-DT | paper |\n|:---|---:|---:|---:|---:|\n",
    );
    let mut any = false;
    for p in problems {
        let Some((over_traj, learned)) = improvements(p) else {
            continue;
        };
        any = true;
        let paper = differences(|m| paper_score(&p.id, Split::Test, m));
        let paper_cell =
            |d: Option<Difference>| d.map_or_else(|| "–".into(), |d| format!("{:+.2}", d.delta));
        writeln!(
            out,
            "| {} | {} | {} | {} | {} |",
            p.name,
            over_traj.cell(),
            paper_cell(paper.map(|p| p.0)),
            learned.cell(),
            paper_cell(paper.map(|p| p.1)),
        )
        .expect("writing to a String");
    }
    any.then_some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn problem(id: &str, cells: &[(Method, &[f32])]) -> ProblemScores {
        let mut p = ProblemScores::new(id, id);
        for (m, s) in cells {
            p.unseen.insert(*m, s.to_vec());
        }
        p
    }

    #[test]
    fn differences_by_hand_and_the_spread_rule() {
        // TL 10 ± 1, T 6 ± 2, Traj 2 ± 0: max(TL, T) − Traj = 8 beyond 1 + 0; TL − T = 4 beyond 3.
        let p = problem(
            "ml1-push",
            &[
                (Method::TaskLearnedDt, &[9.0, 11.0]),
                (Method::TaskDt, &[4.0, 8.0]),
                (Method::TrajectoryDt, &[2.0, 2.0]),
            ],
        );
        let (a, b) = improvements(&p).unwrap();
        assert_eq!(
            (a.delta, a.spread, a.inside_spread()),
            (8.0, 1.0, Some(false))
        );
        assert_eq!(
            (b.delta, b.spread, b.inside_spread()),
            (4.0, 3.0, Some(false))
        );
        let table = improvement_table(&[p]).unwrap();
        // the paper's ML1-Push row: 159.88 − 132.91 = 26.97, 159.88 − 142.42 = 17.46
        assert!(
            table.contains("| +8.00 (beyond spread 1.00) | +26.97 |"),
            "{table}"
        );
        assert!(
            table.contains("| +4.00 (beyond spread 3.00) | +17.46 |"),
            "{table}"
        );

        // T above TL: the first difference is taken from Task-DT; overlapping bands are inside.
        let q = problem(
            "maze2d",
            &[
                (Method::TaskLearnedDt, &[5.0, 7.0]),
                (Method::TaskDt, &[6.0, 10.0]),
                (Method::TrajectoryDt, &[4.0, 8.0]),
            ],
        );
        let (a, b) = improvements(&q).unwrap();
        assert_eq!(
            (a.delta, a.spread, a.inside_spread()),
            (2.0, 4.0, Some(true))
        );
        assert_eq!((b.delta, b.inside_spread()), (-2.0, Some(true)));

        let one_seed = problem(
            "x",
            &[
                (Method::TaskLearnedDt, &[1.0]),
                (Method::TaskDt, &[1.0]),
                (Method::TrajectoryDt, &[1.0]),
            ],
        );
        assert_eq!(improvements(&one_seed).unwrap().0.inside_spread(), None);
        assert!(improvement_table(&[problem("y", &[(Method::Dt, &[1.0])])]).is_none());
    }
}

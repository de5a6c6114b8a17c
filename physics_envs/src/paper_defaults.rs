//! The paper's per-problem Decision-Transformer settings, kept in each problem's own task file
//! (a `[paper]` table) so that a new problem states them instead of inheriting another's:
//! the appendix tables "Problem-specific hyperparameters of Task-Learned-DT and
//! Pure-Learned-DT", "... of Trajectory-DT", the maximum training iterations of "Common
//! hyperparameters" and "Number of trajectories per task" (Song et al., "A Minimalist Prompt for Zero-Shot Policy Learning").

use serde::{Deserialize, Serialize};

use crate::ProblemError;

/// Where a problem's offline data come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DataSource {
    /// A scripted expert (maze2d's waypoint controller, Meta-World's policies).
    Scripted,
    /// SAC learners' replay streams, cut into random, medium and expert data (the
    /// locomotion problems, as MACAW's buffers were).
    Sac,
}

/// One problem's `[paper]` table.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PaperDefaults {
    /// Learned prompt length L = 3n of Task-Learned-DT and Pure-Learned-DT.
    pub learned_prompt_len: usize,
    /// Trajectory-DT's prompt: J episodes ...
    pub trajectory_episodes: usize,
    /// ... of H steps each.
    pub trajectory_steps: usize,
    /// Maximum training iterations of 10 gradient steps each.
    pub iterations: u64,
    /// Where the offline data come from.
    pub data: DataSource,
    /// Episodes per task in each dataset (999 for Cheetah-Velocity, 1000 for Ant-Direction,
    /// 100 for the others).
    pub trajectories: usize,
    /// Episodes per task in the separate Trajectory-DT prompt set (5 everywhere).
    pub prompt_trajectories: usize,
}

impl PaperDefaults {
    /// [`Self::check`]ed, as an asset error naming `file` and `table`.
    pub fn checked(self, file: &str, table: &str) -> Result<Self, ProblemError> {
        self.check().map_err(|message| ProblemError::Asset {
            file: file.to_string(),
            message: format!("[{table}] {message}"),
        })?;
        Ok(self)
    }

    /// Checks the values a model can be built from: L a positive multiple of 3 (one third
    /// each before the return, state and action tokens), J, H, the iterations and the
    /// dataset sizes positive.
    pub fn check(&self) -> Result<(), String> {
        if self.learned_prompt_len == 0 || !self.learned_prompt_len.is_multiple_of(3) {
            return Err(format!(
                "learned_prompt_len = {}: must be a positive multiple of 3",
                self.learned_prompt_len
            ));
        }
        for (name, v) in [
            ("trajectory_episodes", self.trajectory_episodes as u64),
            ("trajectory_steps", self.trajectory_steps as u64),
            ("iterations", self.iterations),
            ("trajectories", self.trajectories as u64),
            ("prompt_trajectories", self.prompt_trajectories as u64),
        ] {
            if v == 0 {
                return Err(format!("{name} = 0: must be positive"));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::problem::{PROBLEM_IDS, problem};

    #[test]
    fn every_problem_carries_the_papers_table() {
        // (L, J, H, data, trajectories per task) of the appendix tables, by problem.
        let expected = [
            ("cheetah-vel", 15, 1, 5, DataSource::Sac, 999),
            ("ant-dir", 15, 1, 5, DataSource::Sac, 1000),
            ("ml1-reach", 30, 1, 2, DataSource::Scripted, 100),
            ("ml1-push", 30, 1, 2, DataSource::Scripted, 100),
            ("ml1-pick-place", 15, 1, 2, DataSource::Scripted, 100),
            ("ml10", 30, 1, 2, DataSource::Scripted, 100),
            ("maze2d", 30, 1, 2, DataSource::Scripted, 100),
        ];
        assert_eq!(expected.len(), PROBLEM_IDS.len());
        for (id, l, j, h, data, n) in expected {
            let p = problem(id).unwrap().spec().paper;
            assert_eq!(
                (
                    p.learned_prompt_len,
                    p.trajectory_episodes,
                    p.trajectory_steps,
                    p.iterations,
                    p.data,
                    p.trajectories,
                    p.prompt_trajectories,
                ),
                (
                    l,
                    j,
                    h,
                    if id == "ml10" { 15_500 } else { 6000 },
                    data,
                    n,
                    5
                ),
                "{id}"
            );
        }
    }

    #[test]
    fn a_table_with_a_missing_or_bad_value_is_refused() {
        let missing = "learned_prompt_len = 30\ntrajectory_episodes = 1\ntrajectory_steps = 2\n\
                       data = \"sac\"\n";
        let err = toml::from_str::<PaperDefaults>(missing)
            .unwrap_err()
            .to_string();
        assert!(err.contains("iterations"), "{err}");
        let bad = PaperDefaults {
            learned_prompt_len: 14,
            trajectory_episodes: 1,
            trajectory_steps: 2,
            iterations: 10,
            data: DataSource::Scripted,
            trajectories: 100,
            prompt_trajectories: 5,
        };
        let err = bad
            .checked("assets/x/tasks.toml", "paper")
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("assets/x/tasks.toml") && err.contains("[paper] learned_prompt_len = 14"),
            "{err}"
        );
        let zero = PaperDefaults {
            trajectory_steps: 0,
            learned_prompt_len: 3,
            ..bad
        };
        assert!(zero.check().unwrap_err().contains("trajectory_steps = 0"));
    }
}

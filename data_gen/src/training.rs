//! Datasets as the model's training input.

use model::{StateStats, TaskData, Trajectory};
use physics_envs::Split;

use crate::{DataError, Dataset, TaskArrays};

/// Where state normalisation statistics come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum StateStatsSource {
    /// Training tasks only: no test-task data reaches training (mpdt's default).
    TrainTasks,
    /// All tasks, as the reference code does (`average_state_mean: true`): leaks test-task
    /// states into the normalisation; kept to reproduce the reference.
    AllTasks,
}

fn trajectories(arrays: &TaskArrays) -> Vec<Trajectory> {
    arrays
        .episodes()
        .into_iter()
        .map(|e| Trajectory {
            observations: e.observations,
            actions: e.actions,
            rewards: e.rewards,
        })
        .collect()
}

impl Dataset {
    fn record_param(&self, index: usize) -> Result<Vec<f32>, DataError> {
        self.manifest()
            .task(index)
            .map(|r| r.param.clone())
            .ok_or_else(|| {
                DataError::Invalid(format!(
                    "dataset {} has no task {index}",
                    self.dir().display()
                ))
            })
    }

    /// Task `index` as model input: its main episodes and its prompt set.
    pub fn task_data(&self, index: usize) -> Result<TaskData, DataError> {
        Ok(TaskData {
            index,
            param: self.record_param(index)?,
            trajectories: trajectories(&self.task(index)?),
            prompts: trajectories(&self.prompts(index)?),
        })
    }

    /// Only the prompt set of task `index` (what Trajectory-DT may see of a test task).
    pub fn prompt_data(&self, index: usize) -> Result<TaskData, DataError> {
        Ok(TaskData {
            prompts: trajectories(&self.prompts(index)?),
            ..self.param_data(index)?
        })
    }

    /// Only the parameter of task `index` (what the task prompts see of a test task).
    pub fn param_data(&self, index: usize) -> Result<TaskData, DataError> {
        Ok(TaskData {
            index,
            param: self.record_param(index)?,
            trajectories: Vec::new(),
            prompts: Vec::new(),
        })
    }

    /// Indices of the tasks of one split.
    pub fn split_indices(&self, split: Split) -> Vec<usize> {
        self.manifest()
            .tasks
            .iter()
            .filter(|t| t.split == split)
            .map(|t| t.index)
            .collect()
    }

    /// The training tasks' data and the state statistics. Test-task files are read only for
    /// [`StateStatsSource::AllTasks`], and then only for the statistics.
    pub fn training_set(
        &self,
        source: StateStatsSource,
    ) -> Result<(Vec<TaskData>, StateStats), DataError> {
        let train: Vec<TaskData> = self
            .split_indices(Split::Train)
            .into_iter()
            .map(|i| self.task_data(i))
            .collect::<Result<_, _>>()?;
        let obs_dim = self.manifest().obs_dim;
        let stats = match source {
            StateStatsSource::TrainTasks => StateStats::from_tasks(&train, obs_dim),
            StateStatsSource::AllTasks => {
                let test: Vec<TaskData> = self
                    .split_indices(Split::Test)
                    .into_iter()
                    .map(|i| self.task_data(i))
                    .collect::<Result<_, _>>()?;
                StateStats::from_tasks(train.iter().chain(&test), obs_dim)
            }
        };
        Ok((train, stats))
    }
}

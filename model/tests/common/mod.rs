//! Shared tiny dataset for the training tests.

use model::{ModelConfig, PromptKind, StateStats, TaskData, TrainConfig, Trajectory};

/// Two tasks whose actions are a fixed function of state and task parameter.
pub fn tiny_tasks() -> Vec<TaskData> {
    (0..2)
        .map(|i| {
            let c = 0.5 + i as f32;
            let traj = |seed: usize, len: usize| {
                let obs: Vec<f32> = (0..len * 3)
                    .map(|j| (((j + seed * 7) as f32) * 0.37).sin())
                    .collect();
                let actions = obs
                    .chunks(3)
                    .flat_map(|s| [(s[0] * c).tanh() * 0.8, (s[1] - s[2]).tanh() * 0.5])
                    .collect();
                Trajectory {
                    observations: obs,
                    actions,
                    rewards: (0..len).map(|t| (t as f32 * 0.1).cos() * c).collect(),
                }
            };
            TaskData {
                index: i,
                param: vec![c],
                trajectories: vec![traj(i, 30), traj(i + 5, 12)],
                prompts: vec![traj(i + 9, 8), traj(i + 11, 6)],
            }
        })
        .collect()
}

/// Statistics of the tiny tasks.
pub fn tiny_stats(tasks: &[TaskData]) -> StateStats {
    StateStats::from_tasks(tasks, 3)
}

/// A small model and short schedule.
pub fn tiny_config(prompt: PromptKind) -> TrainConfig {
    let model = ModelConfig::new(3, 2, 1)
        .hidden(16)
        .layers(2)
        .heads(2)
        .context(5)
        .max_ep_len(64)
        .prompt(prompt);
    TrainConfig::new(model)
        .batch_per_task(4)
        .steps_per_iter(3)
        .iterations(4)
        .checkpoint_every(2)
        .rtg_scale(10.0)
        .optim(model::AdamWConfig::default().warmup_steps(5).lr(1e-3))
}

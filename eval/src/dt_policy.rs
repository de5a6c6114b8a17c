//! The Decision Transformer as a [`BatchPolicy`]: the rollout engine's raw histories become the
//! model's contexts, each with its task's prompt.

use std::collections::BTreeMap;

use model::{
    Context, Policy, PromptBatch, PromptKind, SegmentSpec, TaskData, sample_trajectory_prompt,
};
use physics_envs::seeding::rng_for;

use crate::{BatchPolicy, EpisodeContext, EvalError};

/// A trained DT with, per evaluated task, its task parameter c and (Trajectory-DT) one
/// demonstration prompt drawn from that task's prompt set.
pub struct DtPolicy {
    policy: Policy,
    params: BTreeMap<usize, Vec<f32>>,
    prompts: BTreeMap<usize, PromptBatch<f32>>,
    actions: Vec<f32>,
    timesteps: Vec<usize>,
}

impl DtPolicy {
    /// Prepares `policy` for `tasks`. `tasks[i].prompts` must hold the task's prompt set when the
    /// model is a Trajectory-DT: one prompt per task is sampled with `seed` and reused for all
    /// of its episodes of this evaluation round (the author's `get_prompt_eval`; a new round
    /// passes a new seed and so draws a new prompt); main trajectories are never read.
    pub fn new(policy: Policy, tasks: &[TaskData], seed: u64) -> Result<Self, EvalError> {
        let kind = policy.model.config.prompt;
        let mut prompts = BTreeMap::new();
        if let PromptKind::TrajectoryDt { episodes, steps } = kind {
            let spec = SegmentSpec {
                stats: &policy.stats,
                rtg_scale: policy.train_config.rtg_scale,
                max_ep_len: policy.model.config.max_ep_len,
            };
            for task in tasks {
                let mut rng = rng_for(seed, &[task.index as u64, 0x70_72_6f_6d]);
                let prompt = sample_trajectory_prompt(task, episodes, steps, &spec, &mut rng)
                    .map_err(|e| EvalError::Policy(format!("task {}: {e}", task.index)))?;
                prompts.insert(task.index, prompt);
            }
        }
        Ok(Self {
            params: tasks.iter().map(|t| (t.index, t.param.clone())).collect(),
            prompts,
            policy,
            actions: Vec::new(),
            timesteps: Vec::new(),
        })
    }
}

impl DtPolicy {
    /// The Trajectory-DT prompt drawn for `task` (`None` for the other methods).
    pub fn prompt(&self, task: usize) -> Option<&PromptBatch<f32>> {
        self.prompts.get(&task)
    }
}

impl BatchPolicy for DtPolicy {
    fn act(&mut self, contexts: &[EpisodeContext<'_>]) -> Result<Vec<f32>, EvalError> {
        let a = self.policy.model.config.act_dim;
        // kzl `get_action` appends a zero placeholder for the action being chosen.
        let (mut act_off, mut ts_off) = (
            Vec::with_capacity(contexts.len()),
            Vec::with_capacity(contexts.len()),
        );
        self.actions.clear();
        self.timesteps.clear();
        for ctx in contexts {
            act_off.push(self.actions.len());
            self.actions.extend_from_slice(ctx.actions);
            self.actions.extend(std::iter::repeat_n(0.0, a));
            ts_off.push(self.timesteps.len());
            self.timesteps
                .extend(ctx.timesteps.iter().map(|&t| t as usize));
        }
        let mut model_contexts = Vec::with_capacity(contexts.len());
        for (i, ctx) in contexts.iter().enumerate() {
            let task = self.params.get(&ctx.task).ok_or_else(|| {
                EvalError::Policy(format!(
                    "task {} was not prepared for this policy",
                    ctx.task
                ))
            })?;
            let n = ctx.len();
            model_contexts.push(Context {
                states: ctx.states,
                actions: &self.actions[act_off[i]..act_off[i] + n * a],
                rtg: ctx.rtg,
                timesteps: &self.timesteps[ts_off[i]..ts_off[i] + n],
                task,
                prompt: self.prompts.get(&ctx.task),
            });
        }
        self.policy
            .act(&model_contexts)
            .map_err(|e| EvalError::Policy(e.to_string()))
    }
}

#[cfg(test)]
mod tests {
    use model::{DecisionTransformer, ModelConfig, StateStats, TrainConfig, Trajectory};
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    use super::*;

    /// A task whose five prompt episodes differ in every action.
    fn task() -> TaskData {
        let episode = |k: usize| Trajectory {
            observations: vec![k as f32; 6 * 2],
            actions: vec![k as f32 / 10.0; 6],
            rewards: vec![1.0; 6],
        };
        TaskData {
            index: 3,
            param: vec![0.5],
            trajectories: Vec::new(),
            prompts: (0..5).map(episode).collect(),
        }
    }

    #[test]
    fn trajectory_dt_draws_a_fresh_prompt_per_round_and_the_same_for_a_seed() {
        let config = ModelConfig::new(2, 1, 1)
            .hidden(8)
            .layers(1)
            .context(4)
            .prompt(PromptKind::TrajectoryDt {
                episodes: 1,
                steps: 2,
            });
        let model =
            DecisionTransformer::new(config.clone(), &mut ChaCha8Rng::seed_from_u64(0)).unwrap();
        let stats = StateStats {
            mean: vec![0.0; 2],
            std: vec![1.0; 2],
        };
        let drawn = |seed: u64| {
            let policy = Policy::new(
                model.clone(),
                stats.clone(),
                TrainConfig::new(config.clone()),
            );
            let dt = DtPolicy::new(policy, &[task()], seed).unwrap();
            dt.prompt(3).unwrap().actions.clone()
        };
        assert_eq!(drawn(7), drawn(7), "one seed, one prompt");
        let rounds: std::collections::BTreeSet<Vec<u32>> = (0..20)
            .map(|round| drawn(round).iter().map(|a| a.to_bits()).collect())
            .collect();
        assert!(
            rounds.len() >= 3,
            "{} distinct prompts in 20 rounds",
            rounds.len()
        );
    }
}

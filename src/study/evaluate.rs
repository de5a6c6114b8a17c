//! Zero-shot (test split) or seen-task (train split) evaluation of a trained run: what it needs
//! from the dataset, the rollouts, the stored results (`mpdt eval`).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use data_gen::Dataset;
use eval::dt_policy::DtPolicy;
use eval::{
    EvalResults, EvalTask, RolloutConfig, RolloutObserver, RolloutOutput, ScoreRefs,
    rollout_observed,
};
use model::{Policy, TaskData};
use physics_envs::{EnvOptions, Split};

/// What an evaluation needs from the dataset: per task its score references and target
/// return, and its parameter and prompt set — never its training trajectories.
pub struct EvalInputs {
    tasks: Vec<EvalTask>,
    prompts: Vec<TaskData>,
    options: EnvOptions,
}

impl EvalInputs {
    /// Reads the manifest (and, for Trajectory-DT, the prompt sets) of `split`'s tasks.
    /// R_expert and the target return are the task's best stored expert return
    /// (`return_max`), R_random the mean of the manifest's uniform-random episodes; the
    /// episodes end as the dataset's did (`episode_end`), as the author's evaluation does.
    /// `refs` is the expert dataset those references come from when `dataset` is of another
    /// quality (the author's `return_info` always comes from the expert data, whatever the
    /// training data: `compute_max_return_random_return` in mengsong16/prompt_dt's
    /// `prompt_utils.py`); the prompts still come from `dataset`.
    pub fn load(
        dataset: &Dataset,
        refs: Option<&Dataset>,
        split: Split,
        with_prompts: bool,
    ) -> anyhow::Result<Self> {
        let m = dataset.manifest();
        let reference = refs.unwrap_or(dataset);
        let r = reference.manifest();
        anyhow::ensure!(
            r.quality == "expert",
            "{}: evaluation scores against an expert dataset's best return; this dataset is \
             '{}' quality (pass the expert dataset with --refs)",
            reference.dir().display(),
            r.quality
        );
        let same_tasks = r
            .tasks
            .iter()
            .map(|t| (t.index, t.split))
            .eq(m.tasks.iter().map(|t| (t.index, t.split)));
        anyhow::ensure!(
            r.problem == m.problem && same_tasks && r.reward == m.reward,
            "{}: references for {} ({} tasks, {} reward), not for the {} data of {} ({} tasks, \
             {} reward)",
            reference.dir().display(),
            r.problem,
            r.tasks.len(),
            r.reward,
            m.problem,
            dataset.dir().display(),
            m.tasks.len(),
            m.reward
        );
        let indices = dataset.split_indices(split);
        let tasks = indices
            .iter()
            .map(|&i| {
                let t = r.task(i).expect("the references hold the same tasks");
                EvalTask::expert(
                    i,
                    ScoreRefs {
                        random: t.random_return,
                        expert: t.return_max,
                    },
                )
            })
            .collect();
        let prompts = indices
            .iter()
            .map(|&i| {
                if with_prompts {
                    dataset.prompt_data(i)
                } else {
                    dataset.param_data(i)
                }
            })
            .collect::<Result<_, _>>()?;
        Ok(Self {
            tasks,
            prompts,
            options: EnvOptions::default()
                .reward(m.reward)
                .episode_end(m.episode_end),
        })
    }

    /// The evaluated task indices, in order.
    pub fn task_indices(&self) -> Vec<usize> {
        self.tasks.iter().map(|t| t.index).collect()
    }

    /// Runs `policy` on the tasks: `episodes` per task, all together, with evaluation seed
    /// `seed`, showing `observer` the episodes it watches.
    pub fn rollout(
        &self,
        problem: &str,
        policy: Policy,
        episodes: usize,
        seed: u64,
        observer: &mut dyn RolloutObserver,
    ) -> anyhow::Result<RolloutOutput> {
        let problem = physics_envs::problem(problem)?;
        let mut dt = DtPolicy::new(policy, &self.prompts, seed)?;
        let config = RolloutConfig::new(seed)
            .episodes_per_task(episodes)
            .env_options(self.options);
        Ok(rollout_observed(
            problem.as_ref(),
            &self.tasks,
            &config,
            &mut dt,
            observer,
        )?)
    }

    /// Evaluates `policy` as [`Self::rollout`] runs it and scores the episodes.
    pub fn evaluate(
        &self,
        problem: &str,
        policy: Policy,
        episodes: usize,
        seed: u64,
        observer: &mut dyn RolloutObserver,
    ) -> anyhow::Result<EvalResults> {
        let output = self.rollout(problem, policy, episodes, seed, observer)?;
        Ok(EvalResults::new(&output, &self.tasks)?)
    }
}

/// The results file of a run: the latest evaluation of each split.
pub fn results_path(run: &Path) -> PathBuf {
    run.join("results.json")
}

/// Where a study's run keeps the GIF of its first unseen-task episode.
pub fn rollouts_dir(run: &Path) -> PathBuf {
    run.join("rollouts")
}

/// Adds `results` to `RUN/results.json` (keyed by split), atomically.
pub fn save_results(run: &Path, results: &EvalResults) -> anyhow::Result<()> {
    let path = results_path(run);
    let mut all: BTreeMap<String, EvalResults> = if path.exists() {
        eval::io::load_json(&path)?
    } else {
        BTreeMap::new()
    };
    all.insert(results.split.to_string(), results.clone());
    eval::io::save_json(&path, &all)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use data_gen::{GenConfig, Quality, generate};
    use indicatif::ProgressBar;

    use super::*;

    /// The author's normaliser on a tiny dataset: R_expert and the target return are the best
    /// stored expert return, R_random the manifest's random mean, and the evaluation ends its
    /// episodes as the dataset's did.
    #[test]
    fn score_references_are_the_best_stored_return_and_the_random_mean() {
        let root = tempfile::tempdir().unwrap();
        let cfg = GenConfig::new("maze2d", Quality::Expert)
            .episodes(3)
            .prompt_episodes(1)
            .random_episodes(5)
            .seed(4);
        generate(&cfg, root.path(), &ProgressBar::hidden()).unwrap();
        let dataset = Dataset::open(root.path()).unwrap();
        let inputs = EvalInputs::load(&dataset, None, Split::Test, false).unwrap();
        assert_eq!(inputs.tasks.len(), 5);
        for t in &inputs.tasks {
            let record = dataset.manifest().task(t.index).unwrap();
            let stored = dataset.task(t.index).unwrap().episodes();
            let best = stored.iter().map(|e| e.ret()).fold(f32::MIN, f32::max);
            assert_eq!((t.refs.expert, t.target_return), (best, best));
            assert_eq!(t.refs.random, record.random_return);
        }
        assert_eq!(
            inputs.options.episode_end,
            Some(dataset.manifest().episode_end)
        );
    }

    /// Medium or random data are scored against the expert dataset's references, with their
    /// own prompts and episode end; refusing references of the wrong quality or problem.
    #[test]
    fn other_qualities_take_the_expert_dataset_s_references() {
        let root = tempfile::tempdir().unwrap();
        let dir = |q: &str| root.path().join(q);
        for (q, problem) in [(Quality::Expert, "maze2d"), (Quality::Random, "maze2d")] {
            let cfg = GenConfig::new(problem, q)
                .episodes(2)
                .prompt_episodes(1)
                .random_episodes(3);
            generate(&cfg, &dir(&q.to_string()), &ProgressBar::hidden()).unwrap();
        }
        let expert = Dataset::open(dir("expert")).unwrap();
        let random = Dataset::open(dir("random")).unwrap();
        let err = EvalInputs::load(&random, None, Split::Test, false)
            .err()
            .unwrap();
        assert!(
            format!("{err:#}").contains("'random' quality (pass the expert dataset with --refs)"),
            "{err:#}"
        );
        let inputs = EvalInputs::load(&random, Some(&expert), Split::Test, true).unwrap();
        for t in &inputs.tasks {
            let r = expert.manifest().task(t.index).unwrap();
            assert_eq!(
                (t.refs.expert, t.refs.random, t.target_return),
                (r.return_max, r.random_return, r.return_max)
            );
        }
        let own = random.prompts(inputs.prompts[0].index).unwrap().episodes();
        assert_eq!(inputs.prompts[0].prompts[0].actions, own[0].actions);
        let err = EvalInputs::load(&expert, Some(&random), Split::Test, false)
            .err()
            .unwrap();
        assert!(format!("{err:#}").contains("'random' quality"), "{err:#}");

        let dense = root.path().join("dense");
        let cfg = GenConfig::new("maze2d", Quality::Expert)
            .episodes(1)
            .prompt_episodes(1)
            .random_episodes(1)
            .reward(physics_envs::RewardVariant::Dense);
        generate(&cfg, &dense, &ProgressBar::hidden()).unwrap();
        let other = Dataset::open(&dense).unwrap();
        let err = EvalInputs::load(&random, Some(&other), Split::Test, false)
            .err()
            .unwrap();
        assert!(
            format!("{err:#}").contains("dense reward), not for the"),
            "{err:#}"
        );
    }
}

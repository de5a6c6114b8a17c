//! A dense-reward dataset rewritten with delayed rewards: every episode's return at its last
//! step, zero elsewhere (the original Decision Transformer paper's sparse variant).
//!
//! The same episodes as `mpdt gen --reward delayed` writes: the experts and SAC learners act on
//! observations and dense rewards only, and the generator delays each episode's rewards with
//! the running sum the delayed environment gives ([`delay_rewards`]). Copying saves the
//! second simulation (for SAC data, a second set of learners).

use std::path::{Path, PathBuf};

use physics_envs::RewardVariant;
use physics_envs::delayed_reward::delay_rewards;

use crate::dataset::Staging;
use crate::generate::{TaskEpisodes, write_task};
use crate::{DataError, Dataset, Episode};

/// Writes `src` (a dense-reward dataset) with delayed rewards to `out`, atomically, and returns
/// where. The manifest is `src`'s with `reward = "delayed"` and the new files' checksums.
pub fn delayed_copy(src: &Dataset, out: &Path) -> Result<PathBuf, DataError> {
    let m = src.manifest();
    if m.reward != RewardVariant::Dense {
        return Err(DataError::Invalid(format!(
            "{}: {} rewards; only a dense-reward dataset is delayed",
            src.dir().display(),
            m.reward
        )));
    }
    let spec = physics_envs::problem(&m.problem)?.spec().clone();
    let staging = Staging::new(out)?;
    let delayed = |mut episodes: Vec<Episode>| {
        episodes
            .iter_mut()
            .for_each(|e| delay_rewards(&mut e.rewards));
        episodes
    };
    let mut tasks = Vec::with_capacity(m.tasks.len());
    for record in &m.tasks {
        let task = spec.task(record.index)?;
        let main = delayed(src.task(record.index)?.episodes());
        let prompts = delayed(src.prompts(record.index)?.episodes());
        let mut written = write_task(
            &staging,
            &spec,
            TaskEpisodes {
                task,
                main: &main,
                prompts: &prompts,
                random_return: record.random_return,
            },
        )?;
        // a delayed episode keeps its return; its success flags are the source's
        written.success_rate = record.success_rate;
        tasks.push(written);
    }
    let mut manifest = m.clone();
    manifest.reward = RewardVariant::Delayed;
    manifest.tasks = tasks;
    staging.commit(&manifest)
}

#[cfg(test)]
mod tests {
    use indicatif::ProgressBar;

    use super::*;
    use crate::{GenConfig, Quality, generate};

    /// The copy equals what `gen --reward delayed` writes from the same seed.
    #[test]
    fn a_delayed_copy_is_the_delayed_generation() {
        let root = tempfile::tempdir().unwrap();
        let cfg = GenConfig::new("ml1-pick-place", Quality::Expert)
            .episodes(1)
            .prompt_episodes(1)
            .random_episodes(1);
        let dense = root.path().join("dense");
        generate(&cfg, &dense, &ProgressBar::hidden()).unwrap();
        let direct = root.path().join("direct");
        let delayed_cfg = cfg.reward(RewardVariant::Delayed);
        generate(&delayed_cfg, &direct, &ProgressBar::hidden()).unwrap();
        let copy = root.path().join("copy");
        let dense_data = Dataset::open(&dense).unwrap();
        delayed_copy(&dense_data, &copy).unwrap();
        let (a, b) = (
            Dataset::open(&copy).unwrap(),
            Dataset::open(&direct).unwrap(),
        );
        assert_eq!(a.manifest().reward, RewardVariant::Delayed);
        for t in [0, 7, 46] {
            let (x, y) = (a.task(t).unwrap().episodes(), b.task(t).unwrap().episodes());
            assert_eq!(x, y, "task {t}");
            assert_eq!(
                a.prompts(t).unwrap().episodes(),
                b.prompts(t).unwrap().episodes()
            );
            let (rx, ry) = (&a.manifest().tasks[t], &b.manifest().tasks[t]);
            assert_eq!(
                (rx.return_max, rx.sha256.as_str()),
                (ry.return_max, ry.sha256.as_str())
            );
        }
        let err = delayed_copy(&a, &root.path().join("again")).unwrap_err();
        assert!(
            err.to_string()
                .contains("only a dense-reward dataset is delayed"),
            "{err}"
        );
    }
}

//! `--reward delayed` datasets: the same episodes as the dense ones (SAC learns from the dense
//! reward either way), each with its whole return at its last step and zero elsewhere; random
//! data from the delayed environment have the same shape.

mod common;

use common::tiny;
use data_gen::{Dataset, GenConfig, Quality, SacProgress, TaskArrays, generate, generate_sac};
use indicatif::ProgressBar;
use physics_envs::RewardVariant;

/// Checks that `delayed` holds `dense`'s episodes with delayed rewards.
fn assert_delayed(dense: &TaskArrays, delayed: &TaskArrays) {
    assert_eq!(dense.observations, delayed.observations);
    assert_eq!(dense.actions, delayed.actions);
    let (d, l) = (dense.episodes(), delayed.episodes());
    assert_eq!(d.len(), l.len());
    for (d, l) in d.iter().zip(&l) {
        let (last, rest) = l.rewards.split_last().unwrap();
        assert!(rest.iter().all(|&r| r == 0.0));
        assert_eq!(*last, d.ret());
        assert_eq!(l.ret(), d.ret());
    }
}

fn assert_all_delayed(data: &Dataset) {
    assert_eq!(data.manifest().reward, RewardVariant::Delayed);
    for t in &data.manifest().tasks {
        for e in data.task(t.index).unwrap().episodes() {
            assert!(e.rewards[..e.len() - 1].iter().all(|&r| r == 0.0));
        }
    }
}

#[test]
fn sac_datasets_delay_the_dense_learners_rewards() {
    let (dense_root, delayed_root) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let qualities = [Quality::Random, Quality::Expert];
    let bar = SacProgress::hidden();
    let dense = generate_sac(&tiny(), &qualities, dense_root.path(), &bar).unwrap();
    let cfg = tiny().reward(RewardVariant::Delayed);
    let delayed = generate_sac(&cfg, &qualities, delayed_root.path(), &bar).unwrap();
    for (d, l) in dense.iter().zip(&delayed) {
        let (d, l) = (
            Dataset::open(&d.dir).unwrap(),
            Dataset::open(&l.dir).unwrap(),
        );
        assert_all_delayed(&l);
        for (dt, lt) in d.manifest().tasks.iter().zip(&l.manifest().tasks) {
            assert_eq!(
                (dt.return_mean, dt.return_std, dt.random_return),
                (lt.return_mean, lt.return_std, lt.random_return)
            );
            assert_delayed(&d.task(dt.index).unwrap(), &l.task(lt.index).unwrap());
            assert_delayed(&d.prompts(dt.index).unwrap(), &l.prompts(lt.index).unwrap());
        }
    }
}

#[test]
fn random_data_from_the_delayed_environment() {
    let out = tempfile::tempdir().unwrap();
    let cfg = GenConfig::new("cheetah-vel", Quality::Random)
        .episodes(1)
        .prompt_episodes(1)
        .random_episodes(1)
        .reward(RewardVariant::Delayed);
    let report = generate(&cfg, &out.path().join("random"), &ProgressBar::hidden()).unwrap();
    let data = Dataset::open(&report.dir).unwrap();
    assert_all_delayed(&data);
    let t = &data.manifest().tasks[0];
    let e = &data.task(0).unwrap().episodes()[0];
    assert_eq!((e.len(), e.ret()), (200, t.return_mean));
}

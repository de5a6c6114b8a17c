//! SAC datasets for cheetah-vel at a seconds-long budget: every quality is written in the
//! dataset format, the random data are the learner's uniform warm-up, and a re-run resumes
//! from the per-task streams with identical files.

mod common;

use common::tiny;
use data_gen::sac_rollouts::{RolloutPlan, snapshot_path};
use data_gen::{Dataset, Quality, RolloutSizes, SacProgress, generate_sac};

#[test]
fn all_qualities_are_written_and_a_rerun_resumes() {
    let root = tempfile::tempdir().unwrap();
    let qualities = [Quality::Random, Quality::Medium, Quality::Expert];
    let bar = SacProgress::hidden();
    let first = generate_sac(&tiny(), &qualities, root.path(), &bar).unwrap();
    assert_eq!(first.len(), 3);
    assert!(first[0].env_steps >= 40 * 800);
    for (report, q) in first.iter().zip(qualities) {
        let data = Dataset::open(&report.dir).unwrap();
        let m = data.manifest();
        assert_eq!(m.quality, q.to_string());
        assert_eq!(m.generator, "sac-learner-stream");
        assert_eq!(m.tasks.len(), 40);
        let t = data.task(7).unwrap();
        assert_eq!(t.episodes().len(), 2);
        assert_eq!(data.prompts(7).unwrap().episodes().len(), 1);
    }
    // the random window is the first 3 episodes = the learner's 600-step warm-up
    let random = Dataset::open(&first[0].dir).unwrap();
    let r = &random.manifest().tasks[7];
    let stream_first_three = r.random_return;
    assert!(
        (r.return_mean * 2.0 + prompt_return(&random, 7) - 3.0 * stream_first_three).abs() < 1e-2
    );

    let expert_bytes = std::fs::read(first[2].dir.join("task_07.npz")).unwrap();
    let again = generate_sac(&tiny(), &[Quality::Expert], root.path(), &bar).unwrap();
    assert_eq!(again[0].env_steps, 0, "every task resumes from its stream");
    assert_eq!(
        std::fs::read(again[0].dir.join("task_07.npz")).unwrap(),
        expert_bytes
    );
    let other = tiny().seed(9);
    assert!(generate_sac(&other, &[Quality::Expert], root.path(), &bar).is_err());
}

fn prompt_return(data: &Dataset, task: usize) -> f32 {
    data.prompts(task)
        .unwrap()
        .episodes()
        .iter()
        .map(|e| e.ret())
        .sum()
}

/// Rollout datasets: each quality's episodes come from one policy per task (the medium
/// snapshot, the final snapshot), of the asked size, with the same R_random in both, and a
/// prompt set of further episodes. (Resuming is the engine's, `generate`'s unit test.)
#[test]
fn rollout_datasets_are_sampled_from_the_learners_snapshots() {
    let root = tempfile::tempdir().unwrap();
    let sizes = RolloutSizes {
        episodes: 2,
        prompt_episodes: 1,
        random_episodes: 1,
    };
    let cfg = tiny().multi_task(2).unwrap().rollouts(Some(sizes));
    let qualities = [Quality::Medium, Quality::Expert];
    let bar = SacProgress::hidden();
    let reports = generate_sac(&cfg, &qualities, root.path(), &bar).unwrap();
    let plan: RolloutPlan =
        serde_json::from_slice(&std::fs::read(root.path().join("rollouts.json")).unwrap()).unwrap();
    assert_eq!(plan.tasks.len(), 40);
    // 800 steps per task = 4 rounds of 200-step episodes; the middle of a 3-episode window
    // in a 4-episode stream is round 1 or 2
    for t in &plan.tasks {
        assert_eq!((t.learner, t.expert_round), (t.task % 2, 3), "{t:?}");
        assert!((1..=2).contains(&t.medium_round), "{t:?}");
        for round in 0..4 {
            assert!(snapshot_path(&root.path().join("streams"), t.learner, round).exists());
        }
    }
    let episodes = |q: usize| {
        let data = Dataset::open(&reports[q].dir).unwrap();
        let m = data.manifest();
        assert_eq!(
            (m.generator.as_str(), m.tasks.len(), m.episodes_per_task),
            ("sac-snapshot-rollout", 40, 2)
        );
        assert!(m.wall_seconds.is_some());
        let prompt = data.prompts(7).unwrap().episodes();
        let main = data.task(7).unwrap().episodes();
        assert_eq!((main.len(), prompt.len()), (2, 1));
        assert!(main.iter().all(|e| e.actions != prompt[0].actions));
        main
    };
    let (medium, expert) = (episodes(0), episodes(1));
    assert_ne!(medium[0].actions, expert[0].actions);
    // sampled from the tanh-squashed policy, not uniform in [-1, 1]
    assert!(expert[0].actions.iter().all(|a| a.abs() < 1.0));
    let random_return = |q: usize| reports[q].manifest.tasks[7].random_return;
    assert_eq!(random_return(0), random_return(1));

    let summary = data_gen::summarize(root.path()).unwrap();
    assert_eq!(summary.generator, "sac-snapshot-rollout");
    assert_eq!(summary.rollouts.as_ref(), Some(&plan));
    let md = summary.to_markdown();
    assert!(
        md.contains("medium snapshot (round)") && md.contains("after round 3"),
        "{md}"
    );

    let per_task = tiny().rollouts(Some(sizes));
    let err = generate_sac(&per_task, &[Quality::Expert], root.path(), &bar).unwrap_err();
    assert!(err.to_string().contains("need multi-task mode"), "{err}");
}

//! SAC datasets for cheetah-vel at a seconds-long budget: every quality is written in the
//! dataset format, the random data are the learner's uniform warm-up, and a re-run resumes
//! from the per-task streams with identical files.

mod common;

use common::tiny;
use data_gen::{Dataset, Quality, SacProgress, generate_sac};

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

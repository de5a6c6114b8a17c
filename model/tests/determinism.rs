//! Same seed → bit-identical weights, for every thread count, and a resumed run equals an
//! uninterrupted one bit for bit.

mod common;

use common::{tiny_config, tiny_stats, tiny_tasks};
use model::{Checkpoint, Precision, PromptKind, train};

fn bits(ck: &Checkpoint) -> Vec<u32> {
    ck.model
        .params
        .iter()
        .chain(&ck.optimizer.m)
        .chain(&ck.optimizer.v)
        .map(|v| v.to_bits())
        .collect()
}

fn run_with_threads(threads: usize, prompt: PromptKind, precision: Precision) -> Vec<u32> {
    let tasks = tiny_tasks();
    let dir = tempfile::tempdir().unwrap();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    let ck = pool.install(|| {
        train(
            &tiny_config(prompt).precision(precision),
            dir.path(),
            &tasks,
            &tiny_stats(&tasks),
            |_| {},
        )
        .unwrap()
    });
    bits(&ck)
}

#[test]
fn weights_are_bit_identical_with_one_and_two_threads() {
    let prompts = [
        PromptKind::TaskLearnedDt { tokens: 2 },
        PromptKind::TrajectoryDt {
            episodes: 1,
            steps: 3,
        },
    ];
    for prompt in prompts {
        for precision in [Precision::F32, Precision::Bf16] {
            let one = run_with_threads(1, prompt, precision);
            assert_eq!(
                one,
                run_with_threads(2, prompt, precision),
                "{prompt:?} {precision:?}: 1 vs 2 threads"
            );
            assert_eq!(
                one,
                run_with_threads(1, prompt, precision),
                "{prompt:?} {precision:?}: repeated run"
            );
        }
    }
    // and the precision is not a no-op
    assert_ne!(
        run_with_threads(1, prompts[0], Precision::F32),
        run_with_threads(1, prompts[0], Precision::Bf16)
    );
}

#[test]
fn stop_and_resume_equals_uninterrupted_training() {
    let tasks = tiny_tasks();
    let stats = tiny_stats(&tasks);
    let cfg = tiny_config(PromptKind::TaskLearnedDt { tokens: 1 });
    let full_dir = tempfile::tempdir().unwrap();
    let full = train(&cfg, full_dir.path(), &tasks, &stats, |_| {}).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let half = train(
        &cfg.clone().iterations(2),
        dir.path(),
        &tasks,
        &stats,
        |_| {},
    )
    .unwrap();
    assert_eq!(half.iteration, 2);
    let mut seen = Vec::new();
    let resumed = train(&cfg, dir.path(), &tasks, &stats, |m| seen.push(m.iter)).unwrap();
    assert_eq!(seen, vec![3, 4], "resume continues after the checkpoint");
    assert_eq!(bits(&resumed), bits(&full));
    assert_eq!(resumed.step, full.step);
    let lines = std::fs::read_to_string(dir.path().join("metrics.jsonl")).unwrap();
    let full_lines = std::fs::read_to_string(full_dir.path().join("metrics.jsonl")).unwrap();
    let losses = |s: &str| {
        s.lines()
            .map(|l| {
                serde_json::from_str::<model::IterMetrics>(l)
                    .unwrap()
                    .loss
                    .to_bits()
            })
            .collect::<Vec<_>>()
    };
    assert_eq!(losses(&lines), losses(&full_lines));
    assert_eq!(
        Checkpoint::load(&dir.path().join("checkpoint.safetensors"))
            .unwrap()
            .optimizer
            .t,
        12
    );
}

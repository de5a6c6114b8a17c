//! A SAC generation stopped mid-task (its learners checkpointed part-way, past the warm-up)
//! resumes from the learners' checkpoints and ends with the bytes of an uninterrupted run, in
//! per-task and in multi-task mode.

mod common;

use std::collections::BTreeMap;
use std::fs;
use std::path::Path;

use common::tiny;
use data_gen::dataset::sha256_hex;
use data_gen::sac_streams::Streams;
use data_gen::{Quality, SacGenConfig, SacProgress, generate_sac};

const QUALITIES: [Quality; 3] = [Quality::Random, Quality::Medium, Quality::Expert];

/// 1000 steps per task, the last 400 of them learning; a checkpoint after every episode.
fn cfg() -> SacGenConfig {
    tiny().steps_per_task(1000).checkpoint_every(200)
}

/// 4 goal-conditioned learners of 10 tasks each, 1000 steps per task, the first 600 of them the
/// round-robin warm-up; a checkpoint after every round.
fn multi_task_cfg() -> SacGenConfig {
    tiny()
        .steps_per_task(1000)
        .checkpoint_every(2000)
        .multi_task(4)
        .unwrap()
}

/// sha256 of every dataset and stream file under `root`, and each manifest without its wall
/// time (which no two runs share).
fn contents(root: &Path) -> BTreeMap<String, String> {
    let mut out = BTreeMap::new();
    let mut dirs: Vec<String> = ["random", "medium", "expert", "streams"]
        .map(String::from)
        .to_vec();
    while let Some(sub) = dirs.pop() {
        for entry in fs::read_dir(root.join(&sub)).unwrap() {
            let path = entry.unwrap().path();
            let name = format!("{sub}/{}", path.file_name().unwrap().to_string_lossy());
            if path.is_dir() {
                // the multi-task learners' policy snapshots
                dirs.push(name);
                continue;
            }
            let bytes = fs::read(&path).unwrap();
            let value = match name.as_str() {
                n if n.ends_with("manifest.json") => {
                    let mut m: serde_json::Value = serde_json::from_slice(&bytes).unwrap();
                    assert!(m["wall_seconds"].as_f64().unwrap() > 0.0);
                    m.as_object_mut().unwrap().remove("wall_seconds");
                    m.to_string()
                }
                "streams/wall.json" => continue,
                _ => sha256_hex(&bytes),
            };
            out.insert(name, value);
        }
    }
    out
}

#[test]
fn a_run_stopped_mid_task_resumes_to_the_same_bytes() {
    let progress = SacProgress::hidden();
    let whole = tempfile::tempdir().unwrap();
    let first = generate_sac(&cfg(), &QUALITIES, whole.path(), &progress).unwrap();
    assert_eq!(first[0].env_steps, 40 * 1000);

    // the state a kill leaves: some tasks part-way with checkpoints, one finished, debris of a
    // write that never completed
    let cut = tempfile::tempdir().unwrap();
    let streams = Streams::open(&cfg(), cut.path()).unwrap();
    let checkpoint = |t: usize| {
        cut.path()
            .join(format!("streams/task_{t:02}.checkpoint.safetensors"))
    };
    for (task, steps) in [(0, 800), (1, 400), (5, 1000)] {
        let advance = streams.advance(task, &[task], steps, &progress).unwrap();
        assert_eq!(advance.env_steps, steps);
        assert_eq!(advance.finished.is_some(), steps == 1000);
        assert_eq!(checkpoint(task).exists(), steps < 1000);
    }
    drop(streams);
    fs::write(cut.path().join("streams/.tmpKILLED"), b"half a checkpoint").unwrap();

    // a corrupt checkpoint is named, and nothing is lost by the failed attempt
    let good = fs::read(checkpoint(1)).unwrap();
    fs::write(checkpoint(1), b"not safetensors").unwrap();
    let err = generate_sac(&cfg(), &QUALITIES, cut.path(), &progress)
        .unwrap_err()
        .to_string();
    assert!(err.contains("task_01.checkpoint.safetensors"), "{err}");
    fs::write(checkpoint(1), good).unwrap();

    let resumed = generate_sac(&cfg(), &QUALITIES, cut.path(), &progress).unwrap();
    assert!(resumed[0].env_steps <= 40 * 1000 - 800 - 400 - 1000);
    assert!((0..40).all(|t| !checkpoint(t).exists()));
    fs::remove_file(cut.path().join("streams/.tmpKILLED")).unwrap();
    assert_eq!(contents(cut.path()), contents(whole.path()));
}

#[test]
fn a_multi_task_run_stopped_mid_way_resumes_to_the_same_bytes() {
    let cfg = multi_task_cfg();
    assert_eq!(cfg.sac.learning_starts, 3 * 200 * 10);
    let groups = cfg.groups(40);
    assert_eq!(groups[1], (1..40).step_by(4).collect::<Vec<_>>());
    let progress = SacProgress::hidden();
    let whole = tempfile::tempdir().unwrap();
    let first = generate_sac(&cfg, &QUALITIES, whole.path(), &progress).unwrap();
    assert_eq!(first[0].env_steps, 40 * 1000);
    // each task's stream is its own: 5 episodes, the first 3 uniform-random warm-up
    let stream_files = fs::read_dir(whole.path().join("streams")).unwrap().count();
    assert_eq!(
        stream_files,
        2 + 2 * 40 + 4 + 1,
        "config, wall time, npz + json per task, a log per learner, the snapshots' directory"
    );
    let rounds = fs::read_dir(whole.path().join("streams/actors/learner_03"))
        .unwrap()
        .count();
    assert_eq!(rounds, 5, "one snapshot per round");

    let cut = tempfile::tempdir().unwrap();
    let streams = Streams::open(&cfg, cut.path()).unwrap();
    let checkpoint = |g: usize| {
        cut.path()
            .join(format!("streams/learner_{g:02}.checkpoint.safetensors"))
    };
    // learner 0 past its warm-up, learner 1 finished, learner 2 inside its warm-up
    for (g, steps) in [(0, 800), (1, 1000), (2, 400)] {
        let advance = streams.advance(g, &groups[g], steps, &progress).unwrap();
        assert_eq!(advance.env_steps, 10 * steps);
        assert_eq!(advance.finished.is_some(), steps == 1000);
        assert_eq!(checkpoint(g).exists(), steps < 1000);
    }
    drop(streams);
    // a checkpoint of another learner's tasks is refused by name
    fs::copy(checkpoint(0), checkpoint(3)).unwrap();
    let err = generate_sac(&cfg, &QUALITIES, cut.path(), &progress)
        .unwrap_err()
        .to_string();
    assert!(err.contains("learner_03.checkpoint.safetensors"), "{err}");
    fs::remove_file(checkpoint(3)).unwrap();

    let resumed = generate_sac(&cfg, &QUALITIES, cut.path(), &progress).unwrap();
    assert!(resumed[0].env_steps <= 40 * 1000 - 10 * (800 + 1000 + 400));
    assert!((0..4).all(|g| !checkpoint(g).exists()));
    assert_eq!(contents(cut.path()), contents(whole.path()));
}

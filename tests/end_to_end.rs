//! The whole study on maze2d at the `smoke` budget: gen → train all five methods → eval on
//! unseen and seen tasks → report; then the report, results.json and the runs are checked.
//! And the same study on Cheetah-Velocity, whose data come from SAC learners.

use std::path::Path;
use std::process::Command;

use data_gen::{Dataset, StateStatsSource};
use eval::{Method, StudyResults};
use model::{Checkpoint, StateStats};
use physics_envs::Split;

fn reproduce(out: &Path) {
    reproduce_with(out, &["--env", "maze2d"]);
}

fn reproduce_with(out: &Path, args: &[&str]) {
    let status = Command::new(env!("CARGO_BIN_EXE_mpdt"))
        .args(["reproduce", "--preset", "smoke"])
        .args(args)
        .arg("--out")
        .arg(out)
        .status()
        .expect("mpdt runs");
    assert!(status.success(), "mpdt reproduce {args:?} failed");
}

#[test]
fn maze2d_study_end_to_end() {
    let root = tempfile::tempdir().unwrap();
    let out = root.path().join("study");
    reproduce(&out);

    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    let study = StudyResults::load(&out.join("results.json")).unwrap();
    let header = "| Problem | Task-Learned-DT | Task-DT | Trajectory-DT | Pure-Learned-DT | DT |";
    assert_eq!(
        report.matches(header).count(),
        2,
        "both tables with the five methods:\n{report}"
    );
    assert!(report.contains("unseen tasks") && report.contains("seen (training) tasks"));
    assert!(out.join("learning_curves.png").exists() && out.join("learning_curves.svg").exists());

    // Every cell of both tables is a finite score whose text in the report is what results.json holds.
    let maze = study
        .problems
        .iter()
        .find(|p| p.id == "maze2d")
        .expect("maze2d in results.json");
    for (split, cells) in [(Split::Test, &maze.unseen), (Split::Train, &maze.seen)] {
        for method in Method::ALL {
            let scores = &cells[&method];
            assert_eq!(scores.len(), 2, "{split} {method:?}: one score per seed");
            assert!(
                scores.iter().all(|s| s.is_finite()),
                "{split} {method:?}: {scores:?}"
            );
            let cell = eval::MeanStd::of(scores).unwrap().cell();
            assert!(
                report.contains(&cell),
                "{split} {method:?}: '{cell}' not in the report"
            );
        }
    }

    // Honest zero-shot: each run's normalisation comes from the training tasks alone, and the
    // run config says so; the all-task statistics (which would include test states) differ.
    let dataset = Dataset::open(out.join("data/maze2d-expert")).unwrap();
    let (train, train_stats) = dataset.training_set(StateStatsSource::TrainTasks).unwrap();
    assert!(
        train
            .iter()
            .all(|t| dataset.manifest().task(t.index).unwrap().split == Split::Train)
    );
    assert_eq!(train.len(), 21);
    let (_, all_stats) = dataset.training_set(StateStatsSource::AllTasks).unwrap();
    assert_ne!(train_stats, all_stats);
    for method in Method::ALL {
        let run = out.join(format!("runs/maze2d__{}__s1", method.id()));
        let ck = Checkpoint::load(&run.join("checkpoint.safetensors")).unwrap();
        let stats: &StateStats = &ck.stats;
        assert_eq!(
            stats, &train_stats,
            "{method:?}: state statistics include non-training data"
        );
        let config = std::fs::read_to_string(run.join("config.toml")).unwrap();
        assert!(config.contains("state_stats = \"train-tasks\""), "{config}");
    }

    // Idempotent: a second run skips every finished run and rewrites the same numbers.
    let before = std::fs::read(out.join("results.json")).unwrap();
    reproduce(&out);
    assert_eq!(std::fs::read(out.join("results.json")).unwrap(), before);
}

#[test]
fn cheetah_vel_study_runs_on_sac_learner_data() {
    let root = tempfile::tempdir().unwrap();
    let out = root.path().join("study");
    reproduce_with(&out, &["--env", "cheetah-vel", "--seeds", "1"]);
    // the data are a SAC generation root (multi-task, quick) and the study reads its expert/
    let expert = out.join("data/cheetah-vel-sac/expert");
    let dataset = Dataset::open(&expert).unwrap();
    assert_eq!(dataset.manifest().generator, "sac-learner-stream");
    assert!(
        out.join("data/cheetah-vel-sac/streams/config.json")
            .exists()
    );
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    let header = "| Problem | Task-Learned-DT | Task-DT | Trajectory-DT | Pure-Learned-DT | DT |";
    assert_eq!(report.matches(header).count(), 2, "{report}");
    assert!(report.contains("sac-learner-stream"), "{report}");
    let study = StudyResults::load(&out.join("results.json")).unwrap();
    let cheetah = &study.problems[0];
    assert_eq!(cheetah.id, "cheetah-vel");
    for method in Method::ALL {
        assert!(cheetah.unseen[&method].iter().all(|s| s.is_finite()));
    }

    // an existing dataset is used as given, and must be the problem's expert data
    let again = root.path().join("again");
    let path = expert.to_str().unwrap();
    reproduce_with(
        &again,
        &[
            "--env",
            "cheetah-vel",
            "--seeds",
            "1",
            "--methods",
            "dt",
            "--data",
            path,
        ],
    );
    assert!(!again.join("data").exists());
    let status = Command::new(env!("CARGO_BIN_EXE_mpdt"))
        .args([
            "reproduce",
            "--env",
            "ant-dir",
            "--preset",
            "smoke",
            "--data",
            path,
        ])
        .arg("--out")
        .arg(root.path().join("wrong"))
        .output()
        .expect("mpdt runs");
    let err = String::from_utf8_lossy(&status.stderr);
    assert!(
        !status.status.success() && err.contains("not ant-dir expert data"),
        "{err}"
    );
}

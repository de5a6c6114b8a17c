//! `scripts/jsonl_to_tensorboard.py` on a real DT run's `metrics.jsonl` (training lines and
//! periodic evaluations) and on SAC learner lines, read back through TensorBoard's own event
//! reader. Needs python3 with `tensorboardX` and `tensorboard`; CI installs them and sets
//! `MPDT_REQUIRE_TENSORBOARD`, so there it cannot be skipped.

mod common;

use std::path::Path;
use std::process::{Command, Output};

use common::{gen_tiny_maze, stderr};

/// Runs `cmd`, failing the test with its stderr unless it succeeds.
fn succeed(cmd: &mut Command) -> Output {
    let out = cmd.output().unwrap();
    assert!(
        out.status.success(),
        "{cmd:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

fn python_has_tensorboard() -> bool {
    Command::new("python3")
        .args(["-c", "import tensorboardX, tensorboard"])
        .status()
        .map(|s| s.success())
        .unwrap_or(false)
}

/// Runs `mpdt` with `args`, failing the test with its stderr unless it succeeds.
fn mpdt(args: &[&str]) {
    let out = common::mpdt(args);
    assert!(out.status.success(), "{args:?}: {}", stderr(&out));
}

/// Every scalar tag of the TensorBoard run in `dir` with its number of events and first step.
fn read_back(dir: &Path) -> serde_json::Value {
    let script = "import json, sys\nfrom tensorboard.backend.event_processing.event_accumulator import EventAccumulator\nea = EventAccumulator(sys.argv[1]); ea.Reload()\nprint(json.dumps({t: [len(ea.Scalars(t)), ea.Scalars(t)[0].step, ea.Scalars(t)[-1].value] for t in ea.Tags()['scalars']}))";
    let out = succeed(Command::new("python3").args(["-c", script]).arg(dir));
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn dt_and_sac_logs_become_tensorboard_scalars() {
    if !python_has_tensorboard() {
        assert!(
            std::env::var_os("MPDT_REQUIRE_TENSORBOARD").is_none(),
            "MPDT_REQUIRE_TENSORBOARD is set but python3 cannot import tensorboardX and tensorboard"
        );
        eprintln!("SKIPPED: python3 has no tensorboardX and tensorboard");
        return;
    }
    let root = tempfile::tempdir().unwrap();
    let data = root.path().join("data");
    let run = root.path().join("run");
    let (d, r) = (data.to_str().unwrap(), run.to_str().unwrap());
    let out = gen_tiny_maze(&[], d);
    assert!(out.status.success(), "gen: {}", stderr(&out));
    let mut train = vec!["train", "--data", d, "--method", "task-dt", "--iters", "3"];
    train.extend(["--steps-per-iter", "1", "--hidden", "16", "--layers", "1"]);
    train.extend(["--batch-per-task", "1", "--eval-every", "2", "--out", r]);
    mpdt(&train);
    let sac = root.path().join("streams");
    std::fs::create_dir_all(&sac).unwrap();
    let lines = [
        r#"{"global_step":200,"task":0,"episode":0,"charts/episodic_return":-108.8,"charts/success":false,"losses/updates":0}"#,
        r#"{"global_step":400,"task":2,"episode":0,"charts/episodic_return":-90.5,"charts/success":true,"losses/updates":200,"losses/alpha":0.5}"#,
    ];
    std::fs::write(
        sac.join("learner_00.metrics.jsonl"),
        lines.join("\n") + "\n",
    )
    .unwrap();

    let tb = root.path().join("tb");
    let out = Command::new("python3")
        .arg(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/scripts/jsonl_to_tensorboard.py"
        ))
        .args([run.as_path(), sac.as_path()])
        .arg("--out")
        .arg(&tb)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );

    let dt = read_back(&tb.join("run__metrics"));
    for tag in [
        "losses/action_loss",
        "charts/learning_rate",
        "losses/grad_norm",
        "charts/tokens_per_sec",
    ] {
        assert_eq!(dt[tag][0], 3, "{tag}: one scalar per iteration: {dt}");
        assert_eq!(dt[tag][1], 1, "{tag}: x is the gradient step");
    }
    assert_eq!(
        dt["eval/normalized_score_mean"][0], 1,
        "the evaluation at iteration 2: {dt}"
    );
    assert_eq!(dt["eval/normalized_score_mean"][1], 2);
    assert!(dt.get("iter").is_none() && dt.get("step").is_none(), "{dt}");

    let sac = read_back(&tb.join("streams__learner_00_metrics"));
    assert_eq!(sac["charts/episodic_return"][0], 2, "{sac}");
    assert_eq!(
        sac["charts/episodic_return"][1], 200,
        "x is the environment step"
    );
    assert_eq!(sac["charts/success"][2], 1.0, "booleans as 0/1");
    assert_eq!(sac["losses/alpha"][0], 1);
    assert!(
        sac.get("task").is_none() && sac.get("episode").is_none(),
        "{sac}"
    );
}

//! Every subcommand of `mpdt` end to end on a tiny budget, and its errors.

mod common;

use std::path::Path;

use common::{gen_tiny_maze, mpdt, stderr};

fn fails_with_one_line(args: &[&str], needle: &str) {
    let out = mpdt(args);
    assert!(!out.status.success(), "{args:?} should fail");
    let err = stderr(&out);
    assert_eq!(
        err.trim_end().lines().count(),
        1,
        "{args:?}: expected one line, got:\n{err}"
    );
    assert!(err.contains(needle), "{args:?}: '{needle}' not in: {err}");
}

#[test]
fn every_subcommand_has_help() {
    for args in [
        &["--help"][..],
        &["info", "--help"],
        &["gen", "--help"],
        &["data", "summary", "--help"],
        &["bench", "--help"],
        &["bench", "env", "--help"],
    ] {
        let out = mpdt(args);
        assert!(out.status.success(), "{args:?}: {}", stderr(&out));
        assert!(
            String::from_utf8_lossy(&out.stdout).contains("Usage"),
            "{args:?}"
        );
    }
}

#[test]
fn info_lists_every_problem() {
    let out = mpdt(&["info", "--json"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let lines: Vec<serde_json::Value> = String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 7);
    let maze = lines.iter().find(|l| l["id"] == "maze2d").unwrap();
    assert_eq!(maze["obs_dim"], 4);
    assert_eq!(maze["episode_len"], 600);
    assert_eq!(maze["test_tasks"], serde_json::json!([1, 6, 10, 12, 25]));
    assert_eq!(maze["train_tasks"].as_array().unwrap().len(), 21);
    assert_eq!(maze["episode_end"], "success");
    // The minimalist-prompt author's ML1 splits and episode lengths (max_path_length + 1).
    for (id, test, len) in [
        ("ml1-reach", [8, 17, 26, 30, 40], 501),
        ("ml1-push", [4, 11, 24, 35, 45], 501),
        ("ml1-pick-place", [2, 19, 28, 32, 46], 101),
    ] {
        let p = lines.iter().find(|l| l["id"] == id).unwrap();
        assert_eq!(p["test_tasks"], serde_json::json!(test), "{id}");
        assert_eq!(
            (p["episode_len"].clone(), p["episode_end"].clone()),
            (len.into(), "success".into())
        );
    }
    // ML10: 500 tasks grouped by meta-task, 5 held out of each of the ten.
    let ml10 = lines.iter().find(|l| l["id"] == "ml10").unwrap();
    assert_eq!(
        (
            ml10["train_tasks"].as_array().unwrap().len(),
            ml10["test_tasks"].as_array().unwrap().len(),
            ml10["episode_len"].clone()
        ),
        (450, 50, 501.into())
    );
    let table = mpdt(&["info"]);
    let table = String::from_utf8_lossy(&table.stdout);
    let row = table.lines().find(|l| l.starts_with("ml10 ")).unwrap();
    assert!(
        row.contains(" 450    50 ") && row.contains("(+40 more)"),
        "{row}"
    );
}

#[test]
fn gen_writes_a_dataset_and_bad_input_is_one_line() {
    let root = tempfile::tempdir().unwrap();
    let out_dir = root.path().join("maze");
    let out = out_dir.to_str().unwrap();
    let ok = gen_tiny_maze(&["--reward", "dense"], out);
    assert!(ok.status.success(), "{}", stderr(&ok));
    let manifest: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out_dir.join("manifest.json")).unwrap()).unwrap();
    assert_eq!(manifest["reward"], "dense");
    assert_eq!(manifest["tasks"].as_array().unwrap().len(), 26);
    assert!(Path::new(out).join("task_25_prompt.npz").exists());
    let summary = mpdt(&["data", "summary", out]);
    assert!(summary.status.success(), "{}", stderr(&summary));
    let table = String::from_utf8_lossy(&summary.stdout);
    assert!(table.starts_with("# maze2d datasets"), "{table}");
    assert_eq!(table.lines().filter(|l| l.starts_with("| ")).count(), 27);
    fails_with_one_line(
        &["data", "summary", root.path().to_str().unwrap()],
        "no dataset here",
    );

    fails_with_one_line(
        &["gen", "--env", "hopper", "--out", out],
        "invalid value 'hopper' for '--env <ENV>' [possible values: cheetah-vel,",
    );
    fails_with_one_line(
        &["gen", "--env", "ml10", "--quality", "medium", "--out", out],
        "ml10 has no medium quality",
    );
    fails_with_one_line(
        &["gen", "--env", "maze2d", "--quality", "great", "--out", out],
        "invalid value 'great' for '--quality <QUALITY>'",
    );
    fails_with_one_line(
        &["gen", "--env", "maze2d", "--reward", "shaped", "--out", out],
        "invalid value 'shaped' for '--reward <REWARD>'",
    );
    fails_with_one_line(
        &[
            "gen", "--env", "maze2d", "--reward", "delayed", "--out", out,
        ],
        "has no 'delayed' reward",
    );
    fails_with_one_line(
        &[
            "gen",
            "--env",
            "cheetah-vel",
            "--quality",
            "all",
            "--preset",
            "fast",
            "--out",
            out,
        ],
        "invalid value 'fast' for '--preset <PRESET>'",
    );
    let sac = |extra: &[&'static str]| -> Vec<&str> {
        let mut args = vec!["gen", "--env", "cheetah-vel", "--quality", "all"];
        args.extend_from_slice(extra);
        args.extend(["--out", out]);
        args
    };
    fails_with_one_line(
        &sac(&["--sac-mode", "shared"]),
        "invalid value 'shared' for '--sac-mode <SAC_MODE>'",
    );
    fails_with_one_line(&sac(&["--learners", "0"]), "--learners 0: must be 1 to 40");
    fails_with_one_line(
        &["gen", "--env", "maze2d", "--quality", "all", "--out", out],
        "--quality all needs a problem whose data come from SAC learners",
    );
    let file = root.path().join("file");
    std::fs::write(&file, "x").unwrap();
    let under_file = file.join("ds");
    fails_with_one_line(
        &[
            "gen",
            "--env",
            "maze2d",
            "--episodes",
            "1",
            "--out",
            under_file.to_str().unwrap(),
        ],
        "file",
    );
}

#[test]
fn bench_env_prints_json() {
    for threads in ["1", "2"] {
        let out = mpdt(&[
            "bench",
            "env",
            "--env",
            "maze2d",
            "--steps",
            "2000",
            "--threads",
            threads,
            "--json",
        ]);
        assert!(out.status.success(), "{}", stderr(&out));
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(v["env"], "maze2d");
        assert!(v["steps_per_sec"].as_f64().unwrap() > 0.0);
    }
}

#[test]
fn train_eval_and_reproduce_refuse_bad_input_in_one_line() {
    let root = tempfile::tempdir().unwrap();
    let data = root.path().join("maze");
    let ok = mpdt(&[
        "gen",
        "--env",
        "maze2d",
        "--episodes",
        "1",
        "--prompt-episodes",
        "1",
        "--random-episodes",
        "1",
        "--out",
        data.to_str().unwrap(),
    ]);
    assert!(ok.status.success(), "{}", stderr(&ok));
    let (d, run) = (data.to_str().unwrap(), root.path().join("run"));
    let r = run.to_str().unwrap();
    fails_with_one_line(
        &["train", "--data", d, "--method", "bc", "--out", r],
        "invalid value 'bc' for '--method <METHOD>'",
    );
    fails_with_one_line(
        &[
            "train",
            "--data",
            d,
            "--method",
            "task-learned-dt",
            "--prompt-len",
            "7",
            "--out",
            r,
        ],
        "prompt_len",
    );
    fails_with_one_line(
        &[
            "train",
            "--data",
            d,
            "--method",
            "dt",
            "--state-stats",
            "some",
            "--out",
            r,
        ],
        "invalid value 'some' for '--state-stats <STATE_STATS>'",
    );
    fails_with_one_line(
        &[
            "train",
            "--data",
            "/nonexistent/ds",
            "--method",
            "dt",
            "--out",
            r,
        ],
        "/nonexistent/ds/manifest.json",
    );
    let tiny = |batch: &'static str| -> Vec<&str> {
        let mut args = vec!["train", "--data", d, "--method", "dt", "--iters", "1"];
        args.extend(["--steps-per-iter", "1", "--hidden", "16", "--layers", "1"]);
        args.extend(["--batch-per-task", batch, "--out", r]);
        args
    };
    let ok = mpdt(&tiny("1"));
    assert!(ok.status.success(), "{}", stderr(&ok));
    fails_with_one_line(&tiny("2"), "different settings");
    fails_with_one_line(
        &["eval", "--run", r, "--split", "val"],
        "invalid value 'val' for '--split <SPLIT>'",
    );
    let ok = mpdt(&[
        "eval",
        "--run",
        r,
        "--split",
        "test",
        "--episodes",
        "1",
        "--json",
    ]);
    assert!(ok.status.success(), "{}", stderr(&ok));
    let v: serde_json::Value = serde_json::from_slice(&ok.stdout).unwrap();
    assert_eq!(v["split"], "test");
    assert_eq!(v["per_task"].as_array().unwrap().len(), 5);
    assert!(v["normalized_score_mean"].as_f64().unwrap().is_finite());
    for key in [
        "index",
        "param",
        "return_mean",
        "normalized_score",
        "success_rate",
    ] {
        assert!(
            v["per_task"][0].get(key).is_some(),
            "per_task entries carry '{key}'"
        );
    }
    assert!(run.join("results.json").exists());
    fails_with_one_line(
        &[
            "reproduce",
            "--env",
            "maze2d",
            "--preset",
            "huge",
            "--out",
            r,
        ],
        "invalid value 'huge' for '--preset <PRESET>'",
    );

    // A run evaluates without its dataset, from the copy it keeps (Trajectory-DT: with the
    // prompt sets), wherever it is moved.
    let prompted = root.path().join("prompted");
    let mut args = tiny("1");
    args[4] = "trajectory-dt";
    *args.last_mut().unwrap() = prompted.to_str().unwrap();
    let ok = mpdt(&args);
    assert!(ok.status.success(), "{}", stderr(&ok));
    let away = root.path().join("away");
    std::fs::rename(&data, &away).unwrap();
    for run in [&run, &prompted] {
        let moved = root.path().join("moved");
        std::fs::rename(run, &moved).unwrap();
        let ok = mpdt(&["eval", "--run", moved.to_str().unwrap(), "--episodes", "1"]);
        assert!(ok.status.success(), "{}", stderr(&ok));
        std::fs::rename(&moved, run).unwrap();
    }
    assert!(prompted.join("eval-data/task_01_prompt.npz").exists());
    assert!(!run.join("eval-data/task_01_prompt.npz").exists());
    std::fs::rename(&away, &data).unwrap();

    // data simulated with another physics revision are refused by name, with the way out
    let path = data.join("manifest.json");
    let text = std::fs::read_to_string(&path).unwrap();
    let mut manifest: serde_json::Value = serde_json::from_str(&text).unwrap();
    let current = manifest["physics_revision"].as_str().unwrap().to_string();
    assert!(current.starts_with("maze2d-s"), "{current}");
    manifest["physics_revision"] = "maze2d-s0-000000000000".into();
    std::fs::write(&path, manifest.to_string()).unwrap();
    fails_with_one_line(
        &["eval", "--run", r, "--data", d, "--episodes", "1"],
        &format!("physics revision maze2d-s0-000000000000, this build simulates {current}"),
    );
    fails_with_one_line(&tiny("1"), "regenerate the data");
}

/// Two identical `mpdt train` runs write byte-identical checkpoints; one byte flipped inside a
/// stored tensor of one: `eval` and a resumed `train` refuse the file by name instead of using
/// damaged weights, and leave it as it was.
#[test]
fn a_corrupted_checkpoint_is_refused_by_eval_and_training_resume() {
    let root = tempfile::tempdir().unwrap();
    let data = root.path().join("maze");
    let d = data.to_str().unwrap();
    // 20 random episodes: enough for R_random (a success rate here) to stay below R_expert = 1
    let ok = mpdt(&[
        "gen",
        "--env",
        "maze2d",
        "--episodes",
        "2",
        "--random-episodes",
        "20",
        "--out",
        d,
    ]);
    assert!(ok.status.success(), "{}", stderr(&ok));
    let run = root.path().join("run");
    let r = run.to_str().unwrap();
    let train = |iters: &'static str| -> Vec<&str> {
        let mut args = vec![
            "train", "--data", d, "--method", "task-dt", "--iters", iters,
        ];
        args.extend(["--steps-per-iter", "1", "--hidden", "16", "--layers", "1"]);
        args.extend(["--batch-per-task", "1", "--out", r]);
        args
    };
    let ok = mpdt(&train("1"));
    assert!(ok.status.success(), "{}", stderr(&ok));
    let checkpoint = run.join("checkpoint.safetensors");
    let mut bytes = std::fs::read(&checkpoint).unwrap();
    // an identical second run writes byte-identical files
    let twin = root.path().join("twin");
    let mut args = train("1");
    *args.last_mut().unwrap() = twin.to_str().unwrap();
    let ok = mpdt(&args);
    assert!(ok.status.success(), "{}", stderr(&ok));
    assert_eq!(
        std::fs::read(twin.join("checkpoint.safetensors")).unwrap(),
        bytes
    );
    // the data section ends the file: its last bytes are a stored tensor's
    let at = bytes.len() - 3;
    bytes[at] ^= 0x10;
    std::fs::write(&checkpoint, &bytes).unwrap();
    let eval = ["eval", "--run", r, "--episodes", "1"];
    fails_with_one_line(&eval, "checkpoint.safetensors");
    fails_with_one_line(&eval, "sha256 mismatch");
    // the same command again resumes the run, which loads the checkpoint first
    fails_with_one_line(
        &train("1"),
        "checkpoint.safetensors: bad checkpoint: sha256 mismatch",
    );
    assert_eq!(
        std::fs::read(&checkpoint).unwrap(),
        bytes,
        "nothing overwritten"
    );
}

/// A run on random data finds the expert dataset beside it in a generation root, keeps a copy
/// of its manifest, and evaluates against it after the data are gone; without one it is refused.
#[test]
fn a_run_on_random_data_is_scored_against_the_expert_references() {
    let root = tempfile::tempdir().unwrap();
    let dir = |q: &str| root.path().join(q).to_str().unwrap().to_string();
    for q in ["expert", "random"] {
        let ok = gen_tiny_maze(&["--quality", q], &dir(q));
        assert!(ok.status.success(), "{}", stderr(&ok));
    }
    let run = root.path().join("run");
    let (data, r) = (dir("random"), run.to_str().unwrap());
    let train = [
        "train",
        "--data",
        &data,
        "--method",
        "task-dt",
        "--iters",
        "2",
        "--steps-per-iter",
        "1",
        "--batch-per-task",
        "1",
        "--hidden",
        "16",
        "--layers",
        "1",
        "--out",
        r,
    ];
    let ok = mpdt(&train);
    assert!(ok.status.success(), "{}", stderr(&ok));
    let config = std::fs::read_to_string(run.join("config.toml")).unwrap();
    assert!(
        config.contains("refs = ") && config.contains("expert"),
        "{config}"
    );
    assert!(run.join("eval-refs/manifest.json").exists());
    let away = root.path().join("away");
    std::fs::rename(dir("expert"), &away).unwrap();
    let ok = mpdt(&["eval", "--run", r, "--episodes", "1", "--json"]);
    assert!(ok.status.success(), "{}", stderr(&ok));
    let v: serde_json::Value = serde_json::from_slice(&ok.stdout).unwrap();
    let refs: serde_json::Value =
        serde_json::from_slice(&std::fs::read(run.join("eval-refs/manifest.json")).unwrap())
            .unwrap();
    let task = v["per_task"][0]["index"].as_u64().unwrap() as usize;
    assert_eq!(
        v["per_task"][0]["target_return"].as_f64().unwrap() as f32,
        refs["tasks"][task]["return_max"].as_f64().unwrap() as f32
    );
    let other = root.path().join("other");
    let mut args = train.to_vec();
    *args.last_mut().unwrap() = other.to_str().unwrap();
    fails_with_one_line(
        &args,
        "random data are scored against an expert dataset's returns",
    );
}

/// `mpdt eval --record` writes a GIF and its sidecar per chosen episode, and refuses episodes
/// or tasks the evaluation does not run.
#[test]
fn eval_records_the_chosen_episodes() {
    let root = tempfile::tempdir().unwrap();
    let data = root.path().join("data");
    let ok = gen_tiny_maze(&[], data.to_str().unwrap());
    assert!(ok.status.success(), "{}", stderr(&ok));
    let run = root.path().join("run");
    let (d, r) = (data.to_str().unwrap(), run.to_str().unwrap());
    let mut train = vec!["train", "--data", d, "--method", "task-dt", "--iters", "1"];
    train.extend(["--steps-per-iter", "1", "--hidden", "16", "--layers", "1"]);
    train.extend(["--batch-per-task", "1", "--out", r]);
    let ok = mpdt(&train);
    assert!(ok.status.success(), "{}", stderr(&ok));
    let films = root.path().join("films");
    let f = films.to_str().unwrap();
    let eval = ["eval", "--run", r, "--episodes", "2", "--record", f];
    let with = |extra: &[&'static str]| [&eval[..], extra].concat();
    fails_with_one_line(
        &with(&["--record-episodes", "3"]),
        "--record-episodes 3: the evaluation runs 2 episodes per task",
    );
    fails_with_one_line(&with(&["--record-tasks", "0"]), "task 0 is not a test task");
    let ok = mpdt(&with(&["--record-tasks", "1,6"]));
    assert!(ok.status.success(), "{}", stderr(&ok));
    let mut names: Vec<String> = std::fs::read_dir(&films)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(
        names,
        [
            "Task-DT-task01-ep0.gif",
            "Task-DT-task01-ep0.json",
            "Task-DT-task06-ep0.gif",
            "Task-DT-task06-ep0.json"
        ]
    );
    let sidecar: serde_json::Value =
        serde_json::from_slice(&std::fs::read(films.join("Task-DT-task06-ep0.json")).unwrap())
            .unwrap();
    assert_eq!(sidecar["task"], 6);
    assert!(sidecar["frames"].as_u64().unwrap() >= 2, "{sidecar}");
}

/// Output into a pipe whose reader is gone (`mpdt … | head` after head exits) ends mpdt by
/// SIGPIPE, as other Unix tools, not with a panic.
#[cfg(unix)]
#[test]
fn a_closed_stdout_ends_quietly() {
    use std::os::unix::process::ExitStatusExt;
    let (reader, writer) = std::io::pipe().unwrap();
    drop(reader);
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_mpdt"))
        .arg("info")
        .stdout(writer)
        .stderr(std::process::Stdio::piped())
        .output()
        .unwrap();
    let err = stderr(&out);
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(out.status.signal(), Some(libc::SIGPIPE), "{err}");
}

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
    // one film per method of the first seed, each embedded in the report
    for method in [
        "Task-Learned-DT",
        "Task-DT",
        "Trajectory-DT",
        "Pure-Learned-DT",
        "DT",
    ] {
        let gif = format!("rollouts/{method}.gif");
        assert!(out.join(&gif).exists(), "{gif}");
        assert!(
            report.contains(&format!("]({gif})")),
            "{gif} embedded:\n{report}"
        );
    }
    assert_eq!(
        report.matches("](rollouts/").count(),
        5,
        "the first seed's only"
    );
    assert!(
        out.join("runs/maze2d__dt__s1/rollouts").is_dir()
            && !out.join("runs/maze2d__dt__s6/rollouts").exists(),
        "only the first seed's runs record a film"
    );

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

    // Carried to a fresh machine without checkpoints or data: the study regenerates its data,
    // counts the carried runs as finished and rewrites the same numbers.
    let carried = root.path().join("carried");
    carry(&["save", out.to_str().unwrap(), carried.to_str().unwrap()]);
    let moved = root.path().join("study-before");
    std::fs::rename(&out, &moved).unwrap();
    carry(&["restore", carried.to_str().unwrap(), out.to_str().unwrap()]);
    assert!(
        !out.join("runs/maze2d__dt__s1/checkpoint.safetensors")
            .exists()
    );
    reproduce(&out);
    assert_eq!(std::fs::read(out.join("results.json")).unwrap(), before);
    assert!(
        !out.join("runs/maze2d__dt__s1/checkpoint.safetensors")
            .exists()
    );
    std::fs::remove_dir_all(&out).unwrap();
    std::fs::rename(&moved, &out).unwrap();

    // Split into jobs as a cluster runs it — data, two shards at once, report — the study's
    // scores and every checkpoint equal the single process's byte for byte.
    let sharded = root.path().join("sharded");
    let plan = mpdt_in(&sharded, &["--plan"]);
    let jobs: Vec<serde_json::Value> = plan
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let kinds: Vec<&str> = jobs.iter().map(|j| j["kind"].as_str().unwrap()).collect();
    assert_eq!(kinds.len(), 12, "{plan}");
    assert_eq!((kinds[0], kinds[11]), ("data", "report"), "{plan}");
    assert!(kinds[1..11].iter().all(|k| *k == "run"), "{plan}");
    assert!(!sharded.exists(), "--plan only prints");
    let early = mpdt_fails(&sharded, &["--shard", "1/2"]);
    assert!(early.contains("--only maze2d__data"), "{early}");
    mpdt_in(&sharded, &["--only", "maze2d__data"]);
    let missing = mpdt_fails(&sharded, &["--only", "maze2d__report"]);
    assert!(
        missing.contains("not finished: maze2d__task-learned-dt__s1"),
        "{missing}"
    );
    // A deadline already passed: the first run starts (no finished run says how long one
    // takes), the other nine wait, no report is written, and the shards train only the rest.
    let o = reproduce_cmd(&sharded, &["--stop-by", "0s"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("--stop-by: 9 run(s) not started"), "{err}");
    assert!(
        sharded
            .join("runs/maze2d__task-learned-dt__s1/results.json")
            .exists()
    );
    assert!(!sharded.join("runs/maze2d__task-dt__s1").exists(), "{err}");
    assert!(!sharded.join("results.json").exists());
    let shards: Vec<_> = ["1/2", "2/2"]
        .iter()
        .map(|k| reproduce_cmd(&sharded, &["--shard", k]).spawn().unwrap())
        .collect();
    for mut child in shards {
        assert!(child.wait().unwrap().success());
    }
    mpdt_in(&sharded, &["--only", "maze2d__report"]);
    assert_eq!(std::fs::read(sharded.join("results.json")).unwrap(), before);
    for job in &jobs[1..11] {
        let id = job["id"].as_str().unwrap();
        let ck =
            |dir: &Path| std::fs::read(dir.join("runs").join(id).join("checkpoint.safetensors"));
        assert_eq!(ck(&sharded).unwrap(), ck(&out).unwrap(), "{id}");
    }
}

/// `scripts/carry_runs.sh ARGS`, which must succeed.
fn carry(args: &[&str]) {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/carry_runs.sh");
    let status = Command::new("bash")
        .arg(script)
        .args(args)
        .status()
        .unwrap();
    assert!(status.success(), "carry_runs.sh {args:?} failed");
}

/// `mpdt reproduce --preset smoke --env maze2d --out OUT ARGS` as a command.
fn reproduce_cmd(out: &Path, args: &[&str]) -> Command {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_mpdt"));
    cmd.args(["reproduce", "--preset", "smoke", "--env", "maze2d", "--out"])
        .arg(out)
        .args(args)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped());
    cmd
}

/// Runs it, asserts success and returns its stdout.
fn mpdt_in(out: &Path, args: &[&str]) -> String {
    let o = reproduce_cmd(out, args).output().unwrap();
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8(o.stdout).unwrap()
}

/// Runs it, asserts failure and returns its stderr.
fn mpdt_fails(out: &Path, args: &[&str]) -> String {
    let o = reproduce_cmd(out, args).output().unwrap();
    assert!(!o.status.success(), "{args:?} should fail");
    String::from_utf8(o.stderr).unwrap()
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

    // `mpdt report` merges this study and a small maze2d one into the paper's tables.
    let maze = root.path().join("maze");
    let three = "task-learned-dt,task-dt,trajectory-dt";
    reproduce_with(
        &maze,
        &["--env", "maze2d", "--seeds", "1", "--methods", three],
    );
    let merged = root.path().join("docs/standard.md");
    let report = |studies: &[&Path]| {
        Command::new(env!("CARGO_BIN_EXE_mpdt"))
            .arg("report")
            .arg("--out")
            .arg(&merged)
            .args(studies)
            .output()
            .expect("mpdt runs")
    };
    let ok = report(&[&out, &maze]);
    assert!(
        ok.status.success(),
        "{}",
        String::from_utf8_lossy(&ok.stderr)
    );
    let text = std::fs::read_to_string(&merged).unwrap();
    for heading in [
        "### Comparison on five benchmark problems",
        "### Comparison on Maze2D",
        "## Performance improvement on unseen tasks",
        "## Performance on seen (training) tasks",
        // two curve points per smoke run: too few for the plateau rule, which says so
        "| success rate | curve flat from iteration | paper |",
    ] {
        assert!(text.contains(heading), "{heading}:\n{text}");
    }
    assert!(
        text.contains("| Cheetah-Velocity (paper) | 88.43 ± 3.15 |"),
        "{text}"
    );
    assert!(
        text.contains("| Maze2D (paper) | **23.00 ± 2.56** |"),
        "{text}"
    );
    // the paper's improvements: cheetah 92.29 − 91.64, 88.43 − 92.29; maze2d 23.00 − 18.34
    assert!(
        text.contains("| +0.65 |") && text.contains("| -3.86 |"),
        "{text}"
    );
    assert!(text.contains("| +4.66 |"), "{text}");
    // the five problems without a study are named, each with the command that makes one
    assert!(text.contains("## Problems not in this report"), "{text}");
    assert!(
        text.contains(
            "| ML10 | no `smoke` study of it was given (`mpdt reproduce --env ml10 --preset \
             smoke --out DIR`, then pass DIR) |"
        ),
        "{text}"
    );
    assert!(
        !text.contains("| Maze2D | no"),
        "a problem with a study is not absent"
    );
    let scores = StudyResults::load(&merged.with_extension("json")).unwrap();
    let ids: Vec<&str> = scores.problems.iter().map(|p| p.id.as_str()).collect();
    assert_eq!(ids, ["cheetah-vel", "maze2d"]);
    let alone = StudyResults::load(&maze.join("results.json")).unwrap();
    assert_eq!(scores.problems[1], alone.problems[0], "merged as stored");
    for problem in ids {
        let png = root
            .path()
            .join(format!("docs/standard-{problem}-curves.png"));
        assert!(png.exists() && text.contains(&format!("standard-{problem}-curves.png")));
    }
    // each study's films, copied beside the merged report and embedded
    for method in ["Task-Learned-DT", "Task-DT", "Trajectory-DT"] {
        let gif = format!("standard-maze2d-rollouts/{method}.gif");
        assert!(root.path().join("docs").join(&gif).exists(), "{gif}");
        assert!(
            text.contains(&format!("]({gif})")),
            "{gif} embedded:\n{text}"
        );
    }
    // a problem twice is refused, naming the directory
    let twice = report(&[&maze, &maze]);
    let err = String::from_utf8_lossy(&twice.stderr);
    assert!(
        !twice.status.success() && err.contains("a second study of maze2d"),
        "{err}"
    );
}

/// A cheetah-vel study of Task-DT on seed 1 (with `--preset smoke`).
const CHEETAH_TASK_DT: [&str; 6] = [
    "--env",
    "cheetah-vel",
    "--seeds",
    "1",
    "--methods",
    "task-dt",
];

/// A smoke-budget `--ablation KIND` study of cheetah-vel, seed 1, with these methods.
fn cheetah_ablation(out: &Path, kind: &str, methods: &str) {
    let args = [
        "--env",
        "cheetah-vel",
        "--seeds",
        "1",
        "--ablation",
        kind,
        "--methods",
        methods,
    ];
    reproduce_with(out, &args);
}

/// `mpdt ARGS --out OUT`, which must fail; its stderr.
fn refused(args: &[&str], out: &Path) -> String {
    let status = Command::new(env!("CARGO_BIN_EXE_mpdt"))
        .args(args)
        .arg("--out")
        .arg(out)
        .output()
        .expect("mpdt runs");
    assert!(!status.status.success(), "mpdt {args:?} succeeded");
    String::from_utf8_lossy(&status.stderr).into_owned()
}

/// `--ablation data-quality`: two of its methods on each quality of one SAC generation, scored
/// against the expert data, in the paper's table beside the paper's rows.
#[test]
fn cheetah_vel_data_quality_ablation_on_the_smoke_budget() {
    let root = tempfile::tempdir().unwrap();
    let out = root.path().join("study");
    cheetah_ablation(&out, "data-quality", "task-dt,trajectory-dt");
    let data = out.join("data/cheetah-vel-sac");
    for q in ["random", "medium", "expert"] {
        assert!(data.join(q).join("manifest.json").exists(), "{q}");
    }
    let medium = out.join("runs/cheetah-vel__task-dt__medium__s1");
    let config = std::fs::read_to_string(medium.join("config.toml")).unwrap();
    assert!(
        config.contains("cheetah-vel-sac/medium") && config.contains("cheetah-vel-sac/expert"),
        "{config}"
    );
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(
        report.contains("## Data-quality ablation on Cheetah-Velocity (unseen tasks)"),
        "{report}"
    );
    assert!(
        report.contains("| Quality | Task-Learned-DT | Task-DT | Trajectory-DT |"),
        "{report}"
    );
    assert!(
        report.contains("| Medium (paper) | **20.04 ± 0.16** |"),
        "{report}"
    );
    assert!(out.join("data_quality_curves.png").exists());
    let study = StudyResults::load(&out.join("results.json")).unwrap();
    let cells = &study.problems[0].data_quality;
    assert_eq!(
        cells.keys().collect::<Vec<_>>(),
        ["expert", "medium", "random"]
    );
    for c in cells.values() {
        assert_eq!(c.scores.len(), 2);
        assert!(c.scores.values().flatten().all(|s| s.is_finite()));
    }
    // `--data ROOT` studies that generation instead of making one: the same runs, the same scores
    let root_arg = data.to_str().unwrap();
    let given = root.path().join("given");
    let task_dt = CHEETAH_TASK_DT;
    let args = [
        &task_dt[..],
        &["--ablation", "data-quality", "--data", root_arg],
    ]
    .concat();
    reproduce_with(&given, &args);
    assert!(!given.join("data").exists());
    for q in ["random", "medium", "expert"] {
        let run = format!("runs/cheetah-vel__task-dt__{q}__s1/results.json");
        let read = |dir: &Path| std::fs::read(dir.join(&run)).unwrap();
        assert_eq!(read(&given), read(&out), "{q}");
    }
    let expert_only = data.join("expert");
    let err = refused(
        &[
            &["reproduce", "--preset", "smoke"][..],
            &task_dt,
            &[
                "--ablation",
                "data-quality",
                "--data",
                expert_only.to_str().unwrap(),
            ],
        ]
        .concat(),
        &root.path().join("expert-only"),
    );
    assert!(
        err.contains("takes the root of a generation with every quality"),
        "{err}"
    );
    let err = refused(
        &[
            "reproduce",
            "--env",
            "maze2d",
            "--preset",
            "smoke",
            "--ablation",
            "data-quality",
        ],
        &root.path().join("maze"),
    );
    assert!(
        err.contains("needs medium and random data from SAC"),
        "{err}"
    );
}

/// `--ablation sparse-reward`: Task-DT on the expert data and on its delayed copy, each
/// evaluated under its own reward, in the paper's table.
#[test]
fn cheetah_vel_sparse_reward_ablation_on_the_smoke_budget() {
    let root = tempfile::tempdir().unwrap();
    let out = root.path().join("study");
    cheetah_ablation(&out, "sparse-reward", "task-dt");
    let delayed = Dataset::open(out.join("data/cheetah-vel-sac-delayed")).unwrap();
    let expert = Dataset::open(out.join("data/cheetah-vel-sac/expert")).unwrap();
    assert_eq!(
        delayed.manifest().reward,
        physics_envs::RewardVariant::Delayed
    );
    let (d, e) = (
        delayed.task(3).unwrap().episodes(),
        expert.task(3).unwrap().episodes(),
    );
    assert_eq!(d[0].ret(), e[0].ret());
    assert!(
        d[0].rewards[..d[0].rewards.len() - 1]
            .iter()
            .all(|&r| r == 0.0)
    );
    let run = out.join("runs/cheetah-vel__task-dt__delayed__s1");
    let config = std::fs::read_to_string(run.join("config.toml")).unwrap();
    assert!(config.contains("cheetah-vel-sac-delayed"), "{config}");
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(
        report.contains("## Sparse-reward ablation (unseen tasks)"),
        "{report}"
    );
    assert!(
        report.contains("| Cheetah-Velocity (paper) | 88.43 ± 3.15 | 89.63 ± 1.28 |"),
        "{report}"
    );
    let study = StudyResults::load(&out.join("results.json")).unwrap();
    let cells = &study.problems[0].sparse_reward;
    assert_eq!(cells.keys().collect::<Vec<_>>(), ["delayed", "dense"]);

    // `--reuse`: the method comparison's Task-DT run on the same expert data is the ablation's
    // dense-reward run, copied instead of trained; the delayed-reward run is trained.
    let expert_dir = out.join("data/cheetah-vel-sac/expert");
    let data = expert_dir.to_str().unwrap();
    let plain = root.path().join("plain");
    let one = CHEETAH_TASK_DT;
    reproduce_with(&plain, &[&one[..], &["--data", data]].concat());
    let again = root.path().join("again");
    let o = Command::new(env!("CARGO_BIN_EXE_mpdt"))
        .args([
            "reproduce",
            "--preset",
            "smoke",
            "--ablation",
            "sparse-reward",
        ])
        .args(one)
        .args(["--data", data, "--reuse"])
        .arg(&plain)
        .arg("--out")
        .arg(&again)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("reused"), "{err}");
    let results = |dir: &Path| std::fs::read(dir.join("results.json")).unwrap();
    let reused = again.join("runs/cheetah-vel__task-dt__dense__s1");
    let trained = plain.join("runs/cheetah-vel__task-dt__s1");
    assert_eq!(results(&reused), results(&trained));
    // the copy is what training here writes: the first ablation trained the same run itself
    assert_eq!(
        results(&reused),
        results(&out.join("runs/cheetah-vel__task-dt__dense__s1"))
    );
    assert!(
        again
            .join("runs/cheetah-vel__task-dt__delayed__s1/results.json")
            .exists()
    );
    assert!(
        !err.contains("cheetah-vel__task-dt__delayed__s1: reused"),
        "{err}"
    );
    let bad = refused(
        &[
            "reproduce",
            "--env",
            "cheetah-vel",
            "--reuse",
            "/nonexistent/study",
        ],
        &root.path().join("bad"),
    );
    assert!(bad.contains("not a study directory"), "{bad}");
    let err = refused(
        &[
            "reproduce",
            "--env",
            "maze2d",
            "--ablation",
            "sparse-reward",
        ],
        &root.path().join("maze"),
    );
    assert!(
        err.contains("needs a problem with dense and delayed"),
        "{err}"
    );
}

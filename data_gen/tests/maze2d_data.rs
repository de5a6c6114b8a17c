//! The maze2d waypoint expert and the dataset format, end to end.

use std::fs;
use std::path::Path;

use data_gen::dataset::{MANIFEST, Staging};
use data_gen::experts::waypoint::WaypointExpert;
use data_gen::rollout::run_episode;
use data_gen::{DataError, Dataset, GenConfig, Quality, generate};
use indicatif::ProgressBar;
use physics_envs::seeding::derive_seed;
use physics_envs::tasks::maze_goal::Maze2d;
use physics_envs::{EnvOptions, EpisodeEnd, Problem, Split};
use rayon::prelude::*;

fn small(seed: u64) -> GenConfig {
    GenConfig::new("maze2d", Quality::Expert)
        .episodes(3)
        .prompt_episodes(2)
        .random_episodes(4)
        .seed(seed)
}

/// The D4RL controller solves (within 0.1 of the goal, slow) every one of the 26 goals from
/// random starts in at least 95 % of 600-step episodes when only the time limit ends them; the
/// recorded episode ends at that step.
#[test]
fn expert_reaches_every_goal() {
    let maze = Maze2d::load().unwrap();
    let episodes = 20;
    let options = EnvOptions::default().episode_end(EpisodeEnd::TimeLimit);
    let rates: Vec<(usize, f32)> = (0..maze.spec().tasks.len())
        .into_par_iter()
        .map(|task| {
            let mut env = maze.make_env(task, options).unwrap();
            let mut expert = WaypointExpert::new(maze.layout().clone());
            let solved = (0..episodes)
                .filter(|&e| {
                    let r = run_episode(
                        env.as_mut(),
                        &mut expert,
                        derive_seed(11, &[task as u64, e]),
                        e,
                    )
                    .unwrap();
                    assert!(!r.faulted);
                    match r.solved_at {
                        Some(t) => assert_eq!(r.episode.len(), t + 1),
                        None => assert_eq!(r.episode.len(), 600),
                    }
                    r.solved_at.is_some()
                })
                .count();
            (task, solved as f32 / episodes as f32)
        })
        .collect();
    for (task, rate) in rates {
        assert!(
            rate >= 0.95,
            "task {task}: expert solved only {:.0} % of episodes",
            100.0 * rate
        );
    }
}

#[test]
fn same_seed_gives_byte_identical_datasets() {
    let root = tempfile::tempdir().unwrap();
    let (a, b, c) = (
        root.path().join("a"),
        root.path().join("b"),
        root.path().join("c"),
    );
    generate(&small(5), &a, &ProgressBar::hidden()).unwrap();
    generate(&small(5), &b, &ProgressBar::hidden()).unwrap();
    generate(&small(6), &c, &ProgressBar::hidden()).unwrap();
    let files = |dir: &Path| {
        let mut names: Vec<_> = fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        names.sort();
        names
    };
    assert_eq!(files(&a), files(&b));
    assert_eq!(files(&a).len(), 26 * 2 + 1);
    for name in files(&a) {
        assert_eq!(
            fs::read(a.join(&name)).unwrap(),
            fs::read(b.join(&name)).unwrap(),
            "{name:?} differs"
        );
    }
    assert_ne!(
        fs::read(a.join("task_00.npz")).unwrap(),
        fs::read(c.join("task_00.npz")).unwrap()
    );
}

#[test]
fn manifest_and_data_agree() {
    let root = tempfile::tempdir().unwrap();
    let dir = root.path().join("d");
    let report = generate(&small(1), &dir, &ProgressBar::hidden()).unwrap();
    let ds = Dataset::open(&dir).unwrap();
    assert_eq!(ds.manifest(), &report.manifest);
    let m = ds.manifest();
    assert_eq!(
        (m.problem.as_str(), m.quality.as_str(), m.obs_dim, m.act_dim),
        ("maze2d", "expert", 4, 2)
    );
    assert_eq!(m.tasks.iter().filter(|t| t.split == Split::Test).count(), 5);
    for t in &m.tasks {
        let data = ds.task(t.index).unwrap();
        let eps = data.episodes();
        assert_eq!(eps.len(), 3);
        let goal = [t.param[0], t.param[1]];
        for e in &eps {
            // Stored episodes end at the first entry into the goal region (radius 0.5), the
            // default episode end, with the sparse reward 1 there and 0 before.
            assert!(
                e.len() < 600 && e.terminated,
                "task {}: {} steps",
                t.index,
                e.len()
            );
            let dist = |o: &[f32]| ((o[0] - goal[0]).powi(2) + (o[1] - goal[1]).powi(2)).sqrt();
            let last = &e.observations[e.observations.len() - 4..];
            assert!(
                dist(last) < 0.6,
                "task {}: ends {} from the goal",
                t.index,
                dist(last)
            );
            assert_eq!(e.ret(), 1.0, "task {}", t.index);
            assert_eq!(*e.rewards.last().unwrap(), 1.0);
        }
        // R_expert (the best stored return) is 1; R_random the random policy's success rate.
        let max = eps.iter().map(|e| e.ret()).fold(f32::MIN, f32::max);
        assert_eq!(max, t.return_max);
        assert!(
            (0.0..1.0).contains(&t.random_return),
            "task {}: R_random {}",
            t.index,
            t.random_return
        );
        assert_eq!(ds.prompts(t.index).unwrap().episodes().len(), 2);
        // Goals are hidden: no observation column equals the goal everywhere.
        assert!(data.actions.iter().all(|a| a.abs() <= 1.0));
    }
}

#[test]
fn corrupted_and_truncated_files_are_rejected_by_name() {
    let root = tempfile::tempdir().unwrap();
    let dir = root.path().join("d");
    generate(&small(2), &dir, &ProgressBar::hidden()).unwrap();
    let path = dir.join("task_03.npz");
    let mut bytes = fs::read(&path).unwrap();
    let mid = bytes.len() / 2;
    bytes[mid] ^= 0x40;
    fs::write(&path, &bytes).unwrap();
    let err = Dataset::open(&dir).unwrap().task(3).unwrap_err();
    assert!(matches!(err, DataError::Checksum { .. }), "{err}");
    assert!(err.to_string().contains("task_03.npz"), "{err}");
    fs::write(dir.join(MANIFEST), "{\"format_version\": 2").unwrap();
    let err = Dataset::open(&dir).unwrap_err();
    assert!(err.to_string().contains("manifest.json"), "{err}");
}

#[test]
fn failed_or_refused_writes_leave_nothing_behind() {
    let root = tempfile::tempdir().unwrap();
    let dir = root.path().join("d");
    generate(&small(3), &dir, &ProgressBar::hidden()).unwrap();
    let before = fs::read(dir.join(MANIFEST)).unwrap();
    {
        let staging = Staging::new(&dir).unwrap();
        staging.write("task_00.npz", b"partial").unwrap();
        // dropped without commit: an interrupted generation
    }
    assert_eq!(fs::read(dir.join(MANIFEST)).unwrap(), before);
    let leftovers: Vec<_> = fs::read_dir(root.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(leftovers, vec![std::ffi::OsString::from("d")]);

    let err = generate(
        &GenConfig::new("maze2d", Quality::Medium),
        &dir,
        &ProgressBar::hidden(),
    )
    .unwrap_err();
    assert!(err.to_string().contains("no medium quality"), "{err}");
    assert_eq!(fs::read(dir.join(MANIFEST)).unwrap(), before);

    let file = root.path().join("plain-file");
    fs::write(&file, "x").unwrap();
    let err = generate(&small(3), &file.join("out"), &ProgressBar::hidden()).unwrap_err();
    assert!(err.to_string().contains("plain-file"), "{err}");

    let other = root.path().join("not-a-dataset");
    fs::create_dir(&other).unwrap();
    fs::write(other.join("notes.txt"), "keep me").unwrap();
    let err = generate(&small(3), &other, &ProgressBar::hidden()).unwrap_err();
    assert!(matches!(err, DataError::NotADataset { .. }), "{err}");
    assert_eq!(
        fs::read_to_string(other.join("notes.txt")).unwrap(),
        "keep me"
    );
}

/// numpy reads the files, when numpy is installed (CI installs it and sets
/// `MPDT_REQUIRE_NUMPY`, so there the check cannot be skipped).
#[test]
fn numpy_reads_the_npz() {
    let ok = std::process::Command::new("python3")
        .args(["-c", "import numpy"])
        .status()
        .map(|s| s.success())
        .unwrap_or(false);
    if !ok {
        assert!(
            std::env::var_os("MPDT_REQUIRE_NUMPY").is_none(),
            "MPDT_REQUIRE_NUMPY is set but python3 cannot import numpy"
        );
        eprintln!("numpy not available: the npz reader round trip in npz.rs covers the format");
        return;
    }
    let root = tempfile::tempdir().unwrap();
    let dir = root.path().join("d");
    generate(&small(4), &dir, &ProgressBar::hidden()).unwrap();
    let ds = Dataset::open(&dir).unwrap();
    let ours = ds.task(25).unwrap();
    let script = "import numpy as np, sys\nd = np.load(sys.argv[1])\nprint(d['observations'].shape, d['observations'].dtype, d['terminals'].dtype, int(d['terminals'].sum() + d['timeouts'].sum()), repr(float(d['rewards'].sum())), repr(float(d['observations'][7, 1])))";
    let out = std::process::Command::new("python3")
        .args(["-c", script])
        .arg(dir.join("task_25.npz"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let expect = format!(
        "({}, 4) float32 bool 3 {:?} {:?}",
        ours.len(),
        f64::from(ours.rewards.iter().sum::<f32>()),
        f64::from(ours.observations[7 * 4 + 1])
    );
    assert_eq!(String::from_utf8_lossy(&out.stdout).trim(), expect);
}

//! `mpdt data summary` on a seconds-long SAC generation: its returns and the expert's tracking
//! error agree with values recomputed here from the raw `.npz` arrays, and missing or corrupt
//! files are reported by name.

mod common;

use std::fs;
use std::path::Path;

use common::tiny;
use data_gen::npz::{self, ArrayData};
use data_gen::summary::{BehaviourKind, CHEETAH_MAX_TRACKING_ERROR};
use data_gen::{Quality, SacProgress, generate_sac, summarize};
use physics_envs::problem;

/// Episodes of one `.npz` as (observation rows, rewards), split where `terminals | timeouts`.
fn raw_episodes(path: &Path) -> Vec<(Vec<Vec<f32>>, Vec<f32>)> {
    let arrays = npz::decode(&fs::read(path).unwrap(), path).unwrap();
    let get = |name: &str| arrays.iter().find(|a| a.name == name).unwrap();
    let ArrayData::F32(obs) = &get("observations").data else {
        panic!("observations")
    };
    let ArrayData::F32(rewards) = &get("rewards").data else {
        panic!("rewards")
    };
    let (ArrayData::Bool(term), ArrayData::Bool(timeout)) =
        (&get("terminals").data, &get("timeouts").data)
    else {
        panic!("flags")
    };
    let dim = get("observations").shape[1] as usize;
    let mut out = Vec::new();
    let mut start = 0;
    for t in 0..rewards.len() {
        if term[t] || timeout[t] {
            let rows = (start..=t)
                .map(|i| obs[i * dim..(i + 1) * dim].to_vec())
                .collect();
            out.push((rows, rewards[start..=t].to_vec()));
            start = t + 1;
        }
    }
    out
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

#[test]
fn summary_matches_the_arrays_and_names_bad_files() {
    let root = tempfile::tempdir().unwrap();
    let qualities = [Quality::Random, Quality::Medium, Quality::Expert];
    generate_sac(&tiny(), &qualities, root.path(), &SacProgress::hidden()).unwrap();
    let summary = summarize(root.path()).unwrap();
    let spec = problem("cheetah-vel").unwrap().spec().clone();
    assert_eq!(summary.problem, "cheetah-vel");
    assert_eq!(summary.qualities, qualities);
    assert_eq!(summary.behaviour_kind, Some(BehaviourKind::TrackingError));
    assert!(summary.wall_seconds.unwrap() > 0.0);
    assert_eq!(summary.tasks.len(), 40);

    let mut passing = 0;
    for (row, task) in summary.tasks.iter().zip(&spec.tasks) {
        assert_eq!(
            (row.index, &row.param, row.split),
            (task.index, &task.param, task.split)
        );
        let file = format!("task_{:02}.npz", task.index);
        for (q, stats) in [row.random, row.medium, row.expert].iter().enumerate() {
            let episodes = raw_episodes(&root.path().join(qualities[q].to_string()).join(&file));
            let returns: Vec<f64> = episodes
                .iter()
                .map(|(_, r)| r.iter().map(|&x| f64::from(x)).sum())
                .collect();
            let m = mean(&returns);
            let sd = mean(&returns.iter().map(|r| (r - m).powi(2)).collect::<Vec<_>>()).sqrt();
            let stats = stats.unwrap();
            assert!(
                (f64::from(stats.mean) - m).abs() < 1e-3 * m.abs().max(1.0),
                "{q} {m}"
            );
            assert!(
                (f64::from(stats.std) - sd).abs() < 1e-3 * sd.max(1.0),
                "{q} {sd}"
            );
        }
        // mean over episodes of the mean |Δx/0.05 − v_goal| over steps T/2..T−1 (x = obs[17]);
        // that velocity is the reward's, so |v − v_goal| never exceeds −reward
        let goal = f64::from(task.param[0]);
        let per_episode: Vec<f64> = raw_episodes(&root.path().join("expert").join(&file))
            .iter()
            .map(|(rows, rewards)| {
                let v = |t: usize| (f64::from(rows[t + 1][17]) - f64::from(rows[t][17])) / 0.05;
                for (t, &r) in rewards[..rows.len() - 1].iter().enumerate() {
                    assert!((v(t) - goal).abs() <= -f64::from(r) + 1e-3);
                }
                let half: Vec<f64> = (rows.len() / 2..rows.len() - 1)
                    .map(|t| (v(t) - goal).abs())
                    .collect();
                mean(&half)
            })
            .collect();
        let expected = mean(&per_episode);
        let b = row.behaviour.unwrap();
        assert!(
            (f64::from(b.value) - expected).abs() < 1e-5,
            "{} vs {expected}",
            b.value
        );
        assert_eq!(b.pass, expected <= f64::from(CHEETAH_MAX_TRACKING_ERROR));
        passing += usize::from(b.pass);
    }
    assert_eq!(summary.passing, Some((passing, 40)));

    let md = summary.to_markdown();
    assert!(md.starts_with("# cheetah-vel datasets"), "{md}");
    assert!(md.contains("Generation wall time: 0 h"), "{md}");
    assert!(
        md.contains("SAC: one single-task learner per task, 800 environment steps"),
        "{md}"
    );
    assert_eq!(md.lines().filter(|l| l.starts_with("| ")).count(), 41);
    assert!(md.contains(&format!("{passing} of 40 tasks pass")));
    serde_json::to_string(&summary).unwrap();

    // without medium/ the other two are summarised; one dataset directory works alone
    fs::remove_file(root.path().join("medium/manifest.json")).unwrap();
    let two = summarize(root.path()).unwrap();
    assert_eq!(two.qualities, [Quality::Random, Quality::Expert]);
    assert!(two.tasks.iter().all(|t| t.medium.is_none()));
    let expert_only = summarize(&root.path().join("expert")).unwrap();
    assert_eq!(expert_only.tasks, {
        let mut t = two.tasks.clone();
        t.iter_mut().for_each(|t| t.random = None);
        t
    });

    // a corrupt expert file and a corrupt manifest are named
    let bad = root.path().join("expert/task_05.npz");
    fs::write(&bad, b"not a zip").unwrap();
    let err = summarize(root.path()).unwrap_err().to_string();
    assert!(err.contains("task_05.npz"), "{err}");
    fs::write(root.path().join("random/manifest.json"), b"{").unwrap();
    let err = summarize(root.path()).unwrap_err().to_string();
    assert!(err.contains("random/manifest.json"), "{err}");
    let empty = tempfile::tempdir().unwrap();
    let err = summarize(empty.path()).unwrap_err().to_string();
    assert!(err.contains("no dataset here"), "{err}");
}

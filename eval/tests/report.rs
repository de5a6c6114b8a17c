//! From stored scores to the study's files: a run's `results.json` round-trips with the required
//! keys, curves become PNG + SVG figures, and `report.md` shows both five-method tables with
//! exactly the numbers of the study's `results.json`.

use std::fs;
use std::path::Path;

use eval::{
    Curve, EvalLine, EvalResults, LearningCurvePlot, MeanCurve, MeanStd, Method, Report,
    StudyResults, TaskResult,
};
use physics_envs::Split;

fn results(split: Split, score: f32, faults: usize) -> EvalResults {
    let task = TaskResult {
        index: 3,
        param: vec![1.0, 6.0],
        return_mean: 120.0,
        return_std: 4.0,
        normalized_score: score,
        success_rate: 0.5,
        length_mean: 600.0,
        episodes: 20,
        faults,
        target_return: 300.0,
        random_return: 10.0,
        expert_return: 300.0,
    };
    EvalResults {
        split,
        normalized_score_mean: score,
        normalized_score_std: 0.0,
        success_rate_mean: 0.5,
        faults,
        per_task: vec![task],
    }
}

#[test]
fn run_results_round_trip_with_the_required_keys() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("results.json");
    let res = results(Split::Test, 42.5, 0);
    res.save(&path).unwrap();
    assert_eq!(EvalResults::load(&path).unwrap(), res);
    let json: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(&path).unwrap()).unwrap();
    assert_eq!(json["split"], "test");
    assert_eq!(json["normalized_score_mean"], 42.5);
    for key in [
        "index",
        "param",
        "return_mean",
        "normalized_score",
        "success_rate",
    ] {
        assert!(
            json["per_task"][0].get(key).is_some(),
            "per_task[0].{key} missing"
        );
    }
    // The trainer's metrics line parses back into a curve point.
    let line = EvalLine {
        iter: 500,
        eval: &res,
    }
    .to_json();
    let curve = Curve::parse(&line, Split::Test, Path::new("metrics.jsonl")).unwrap();
    assert_eq!((curve.iters, curve.scores), (vec![500], vec![42.5]));
}

fn is_png(bytes: &[u8]) -> bool {
    bytes.starts_with(b"\x89PNG\r\n\x1a\n")
}

#[test]
fn learning_curves_are_written_as_png_and_svg() {
    let dir = tempfile::tempdir().unwrap();
    let seeds = |offset: f32| -> Vec<Curve> {
        (0..3)
            .map(|s| Curve {
                iters: vec![0, 500, 1000, 1500],
                scores: vec![
                    0.0,
                    10.0 + offset,
                    18.0 + offset + s as f32,
                    22.0 + offset - s as f32,
                ],
            })
            .collect()
    };
    let mut plot = LearningCurvePlot::new("Maze2D (unseen tasks)");
    for (k, m) in Method::ALL.into_iter().enumerate() {
        plot = plot.curve(
            m.display_name(),
            MeanCurve::over_seeds(&seeds(-4.0 * k as f32)).unwrap(),
        );
    }
    let files = plot.write(&dir.path().join("plots/maze2d_test")).unwrap();
    let png = fs::read(&files.png).unwrap();
    assert!(is_png(&png), "not a PNG: {:?}", &png[..8.min(png.len())]);
    let decoder = png::Decoder::new(std::io::Cursor::new(png));
    let mut reader = decoder.read_info().unwrap();
    let mut pixels = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut pixels).unwrap();
    assert_eq!((info.width, info.height), (800, 500));
    let colours: std::collections::BTreeSet<&[u8]> = pixels.chunks(3).collect();
    assert!(
        colours.len() > 20,
        "only {} colours: nothing was drawn",
        colours.len()
    );
    let svg = fs::read_to_string(&files.svg).unwrap();
    assert!(svg.starts_with("<svg"), "{}", &svg[..40.min(svg.len())]);
    assert!(svg.contains("Task-Learned-DT") && svg.contains("training iteration"));
}

fn study() -> StudyResults {
    let mut study = StudyResults::default();
    let maze = study.problem_mut("maze2d", "Maze2D");
    for (k, m) in Method::ALL.into_iter().enumerate() {
        for seed in 0..3 {
            let test = 23.0 - 4.0 * k as f32 + seed as f32;
            maze.add(m, &results(Split::Test, test, 0));
            maze.add(
                m,
                &results(Split::Train, 90.0 - k as f32 - 0.5 * seed as f32, 1),
            );
        }
    }
    for (l, score) in [(0, 17.0), (3, 19.5), (15, 23.0), (30, 21.25)] {
        maze.add_prompt_length(l, &results(Split::Test, score, 0));
    }
    study
        .problem_mut("cheetah-vel", "Cheetah-Velocity")
        .add(Method::Dt, &results(Split::Test, 48.7, 0));
    study
}

fn table_rows<'a>(md: &'a str, heading: &str) -> Vec<&'a str> {
    md.split(heading)
        .nth(1)
        .unwrap_or_else(|| panic!("no section {heading}"))
        .lines()
        .skip_while(|l| !l.starts_with('|'))
        .take_while(|l| l.starts_with('|'))
        .collect()
}

#[test]
fn report_shows_both_tables_with_the_numbers_of_results_json() {
    let dir = tempfile::tempdir().unwrap();
    let files = eval::PlotFiles {
        png: dir.path().join("plots/maze2d_test.png"),
        svg: dir.path().join("plots/maze2d_test.svg"),
    };
    let report = Report::new("mpdt maze2d quick", study())
        .plot("Maze2D, unseen tasks", files)
        .hyperparameter("context length K", 20)
        .stage_time("gen", 12.0)
        .stage_time("train", 30.5)
        .version("mpdt", "0.1.0");
    let out = report.write(dir.path()).unwrap();
    let md = fs::read_to_string(&out.markdown).unwrap();
    let loaded = StudyResults::load(&out.results).unwrap();
    assert_eq!(loaded, report.study, "results.json round-trips");

    let header = "| Problem | Task-Learned-DT | Task-DT | Trajectory-DT | Pure-Learned-DT | DT |";
    // unseen tasks: one table per paper table (Maze2D has its own); seen tasks: one table.
    // Each problem's row is followed by the paper's where the paper has one (it reports no
    // seen-task numbers for Maze2D).
    let unseen_main = table_rows(&md, "### Comparison on five benchmark problems\n");
    let unseen_maze = table_rows(&md, "### Comparison on Maze2D\n");
    let seen = table_rows(&md, "seen (training) tasks\n");
    assert_eq!(
        unseen_main.len(),
        4,
        "header, rule, Cheetah-Velocity + paper: {unseen_main:?}"
    );
    assert_eq!(
        unseen_maze.len(),
        4,
        "header, rule, Maze2D + paper: {unseen_maze:?}"
    );
    assert_eq!(
        seen.len(),
        5,
        "header, rule, Maze2D, Cheetah-Velocity + paper: {seen:?}"
    );
    assert_eq!(
        unseen_maze[3],
        "| Maze2D (paper) | **23.00 ± 2.56** | 17.58 ± 2.49 | 18.34 ± 2.89 | 2.04 ± 0.37 | 2.21 ± 1.30 |"
    );
    for (split, maze_rows, cheetah_rows) in [
        (Split::Test, &unseen_maze, &unseen_main),
        (Split::Train, &seen, &seen),
    ] {
        assert_eq!(maze_rows[0], header, "{split}");
        assert_eq!(cheetah_rows[0], header, "{split}");
        assert_eq!(
            *cheetah_rows.last().unwrap(),
            match split {
                Split::Test =>
                    "| Cheetah-Velocity (paper) | 88.43 ± 3.15 | **92.29 ± 3.81** | 91.64 ± 1.83 | 53.42 ± 2.17 | 48.72 ± 1.02 |",
                Split::Train =>
                    "| Cheetah-Velocity (paper) | 96.88 ± 0.60 | **97.53 ± 0.53** | 96.41 ± 1.21 | 48.70 ± 1.10 | 47.19 ± 3.68 |",
            }
        );
        let maze = &loaded.problems[0];
        let cells = match split {
            Split::Test => &maze.unseen,
            Split::Train => &maze.seen,
        };
        let expected: Vec<String> = Method::ALL
            .iter()
            .enumerate()
            .map(|(k, m)| {
                let cell = MeanStd::of(&cells[m]).unwrap().cell();
                if k == 0 { format!("**{cell}**") } else { cell }
            })
            .collect();
        assert_eq!(
            maze_rows[2],
            format!("| Maze2D | {} |", expected.join(" | "))
        );
    }
    assert_eq!(
        unseen_maze[2],
        "| Maze2D | **24.00 ± 0.82** | 20.00 ± 0.82 | 16.00 ± 0.82 | 12.00 ± 0.82 | 8.00 ± 0.82 |"
    );
    assert!(
        md.contains("| Cheetah-Velocity | – | – | – | – | **48.70 ± 0.00** |"),
        "{md}"
    );
    let lengths = table_rows(&md, "ablation (Task-Learned-DT, unseen tasks)\n");
    assert_eq!(
        lengths[2],
        "| Maze2D | 17.00 ± 0.00 | 19.50 ± 0.00 | **23.00 ± 0.00** | 21.25 ± 0.00 |"
    );
    assert_eq!(lengths.len(), 3, "only problems with an ablation get a row");
    assert!(
        md.contains("![Maze2D, unseen tasks](plots/maze2d_test.png)"),
        "{md}"
    );
    assert!(md.contains("([SVG](plots/maze2d_test.svg))"));
    assert!(md.contains("| context length K | 20 |"));
    assert!(md.contains("| **total** | **42.5** |"));
    assert!(md.contains("| mpdt | 0.1.0 |"));
    assert!(
        md.contains("15 evaluation episodes ended in a physics fault"),
        "{md}"
    );
    assert!(md.contains("over 1–3 seeds"), "{md}");
}

#[test]
fn a_study_file_whose_summary_disagrees_with_its_scores_is_rejected() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("results.json");
    study().save(&path).unwrap();
    let text = fs::read_to_string(&path).unwrap();
    let mut json: serde_json::Value = serde_json::from_str(&text).unwrap();
    json["problems"][0]["unseen"]["task-dt"]["mean"] = serde_json::json!(99.0);
    fs::write(&path, serde_json::to_string(&json).unwrap()).unwrap();
    let err = StudyResults::load(&path).unwrap_err().to_string();
    assert!(
        err.contains("results.json") && err.contains("TaskDt") && err.contains("stored mean 99"),
        "{err}"
    );
}

/// An ablation-only study (the sparse-reward ablation) prints its ablation table and no
/// method-comparison tables, whose cells would all be empty.
#[test]
fn an_ablation_only_report_has_no_empty_comparison_tables() {
    let mut study = StudyResults::default();
    let ant = study.problem_mut("ant-dir", "Ant-Direction");
    for (reward, score) in [("dense", 15.0), ("delayed", 14.0)] {
        ant.add_ablation(
            eval::AblationTable::SparseReward,
            reward,
            Method::TaskDt,
            &results(Split::Test, score, 0),
        );
    }
    let dir = tempfile::tempdir().unwrap();
    let out = Report::new("ant-dir sparse", study)
        .write(dir.path())
        .unwrap();
    let md = fs::read_to_string(&out.markdown).unwrap();
    assert!(md.contains("## Sparse-reward ablation"), "{md}");
    for heading in [
        "## Zero-shot performance on unseen tasks",
        "## Performance on seen (training) tasks",
    ] {
        assert!(!md.contains(heading), "{heading} in {md}");
    }
}

//! `mpdt report`: several finished studies (one problem each) merged into one report — the
//! paper's tables with its rows beside mpdt's, the improvement table, every study's learning
//! curves — read from the studies' stored files only.

use std::path::{Path, PathBuf};

use anyhow::Context;
use clap::Args;
use eval::record::slug;
use eval::{AblationTable, Method, PlotFiles, Report, StudyResults};

use mpdt::study::preset::Preset;
use mpdt::study::report::{StudyInfo, versions};

/// Options of `mpdt report`.
#[derive(Debug, Args)]
pub struct ReportArgs {
    /// The Markdown report to write; its scores go beside it with the extension `.json`, each
    /// study's figures as `NAME-PROBLEM-curves.{png,svg}`.
    #[arg(long)]
    out: PathBuf,
    /// Heading of the report.
    #[arg(
        long,
        default_value = "Zero-shot policy learning with minimalist prompts"
    )]
    title: String,
    /// Finished study directories of `mpdt reproduce` (one problem each), in table order.
    #[arg(required = true)]
    studies: Vec<PathBuf>,
}

/// A study directory's info and scores, checked to be one problem's.
fn load_study(dir: &Path) -> anyhow::Result<(StudyInfo, StudyResults)> {
    let info_path = StudyInfo::path(dir);
    let info: StudyInfo = eval::io::load_json(&info_path).with_context(|| {
        format!(
            "{} is not a finished study of this version (write its report again with `mpdt \
             reproduce ... --out {} --only PROBLEM__report`)",
            dir.display(),
            dir.display()
        )
    })?;
    let results = StudyResults::load(&dir.join("results.json"))?;
    let ids: Vec<&str> = results.problems.iter().map(|p| p.id.as_str()).collect();
    anyhow::ensure!(
        ids == [info.problem.as_str()],
        "{}: results.json holds {ids:?}, study.json says '{}'",
        dir.display(),
        info.problem
    );
    Ok((info, results))
}

/// Copies `src` to `dst` atomically.
fn copy(src: &Path, dst: &Path) -> anyhow::Result<()> {
    let bytes = std::fs::read(src).with_context(|| format!("reading {}", src.display()))?;
    eval::io::write_atomic(dst, &bytes)?;
    Ok(())
}

/// The films a study's report embeds (`DIR/rollouts/METHOD.gif`, written by `mpdt reproduce`),
/// as (method name, GIF) in the study's method order; none for a study recorded before them or
/// for an ablation, whose films are named by their runs' labels.
fn study_films(dir: &Path, info: &StudyInfo) -> anyhow::Result<Vec<(String, PathBuf)>> {
    let mut films = Vec::new();
    for id in &info.methods {
        let method: Method = id
            .parse()
            .with_context(|| format!("{}: method '{id}'", StudyInfo::path(dir).display()))?;
        let name = method.display_name();
        let gif = dir.join("rollouts").join(format!("{}.gif", slug(name)));
        if gif.exists() {
            films.push((name.to_string(), gif));
        }
    }
    Ok(films)
}

/// Every problem `study` lacks, as (name, why): of the registered problems, or of the paper's
/// table when every study is one data ablation (`ablation`). Why: the preset's refusal where
/// the studies' one preset has no budget for it (ML10 under `standard`), else the command that
/// would make its study.
fn absent(
    study: &StudyResults,
    presets: &[String],
    ablation: Option<AblationTable>,
) -> anyhow::Result<Vec<(String, String)>> {
    let expected = match ablation {
        Some(table) => table.paper_problems(),
        None => physics_envs::problem_ids(),
    };
    let flag = ablation.map_or(String::new(), |t| format!(" --ablation {}", t.id()));
    let mut rows = Vec::new();
    for id in expected {
        if study.problems.iter().any(|p| p.id == id) {
            continue;
        }
        let name = physics_envs::problem(id)?.spec().name.clone();
        let why = match presets {
            [preset] => match Preset::named(preset, id) {
                Err(refusal) => format!("{refusal:#}"),
                Ok(_) => format!(
                    "no `{preset}` study of it was given (`mpdt reproduce --env {id} --preset \
                     {preset}{flag} --out DIR`, then pass DIR)"
                ),
            },
            _ => "no study of it was given".to_string(),
        };
        rows.push((name, why));
    }
    Ok(rows)
}

/// `mpdt report`.
pub fn run(args: &ReportArgs) -> anyhow::Result<()> {
    let out_dir = args
        .out
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    std::fs::create_dir_all(out_dir).with_context(|| format!("creating {}", out_dir.display()))?;
    let stem = args
        .out
        .file_stem()
        .with_context(|| format!("--out {}: not a file name", args.out.display()))?
        .to_string_lossy()
        .into_owned();
    // The report's figures, settings, timings and versions are separate lists, so one pass
    // over the studies fills each in study order.
    let mut report = Report::new(args.title.clone(), StudyResults::default());
    for (k, v) in versions() {
        report = report.version(k, v);
    }
    let mut presets = Vec::new();
    let mut ablations = Vec::new();
    for dir in &args.studies {
        let (info, results) = load_study(dir)?;
        if !presets.contains(&info.preset) {
            presets.push(info.preset.clone());
        }
        if !ablations.contains(&info.data_ablation) {
            ablations.push(info.data_ablation.clone());
        }
        let problem = results
            .problems
            .into_iter()
            .next()
            .expect("checked: one problem");
        if let Some(p) = report.study.problems.iter().find(|p| p.id == problem.id) {
            anyhow::bail!(
                "{}: a second study of {} ({}); merge its seeds into one study directory",
                dir.display(),
                p.id,
                p.name
            );
        }
        let files = PlotFiles {
            png: out_dir.join(format!("{stem}-{}-curves.png", info.problem)),
            svg: out_dir.join(format!("{stem}-{}-curves.svg", info.problem)),
        };
        for (ext, dst) in [("png", &files.png), ("svg", &files.svg)] {
            copy(&dir.join(format!("{}.{ext}", info.curves)), dst)?;
        }
        let name = &problem.name;
        for (method, gif) in study_films(dir, &info)? {
            let dst = out_dir
                .join(format!("{stem}-{}-rollouts", info.problem))
                .join(gif.file_name().expect("a GIF file"));
            std::fs::create_dir_all(dst.parent().expect("inside the rollouts folder"))
                .with_context(|| format!("creating {}", dst.display()))?;
            copy(&gif, &dst)?;
            report = report.rollout(format!("{name}, {method}"), dst);
        }
        let seeds: Vec<String> = info.seeds.iter().map(u64::to_string).collect();
        let seeds = seeds.join(", ");
        report = report
            .plot(
                format!(
                    "{name}: zero-shot normalised score on the unseen tasks during training \
                     (mean ± 1 std over seeds {seeds})"
                ),
                files,
            )
            .hyperparameter(
                format!("{name}: study, preset, seeds"),
                format!("`{}`, {}, {seeds}", dir.display(), info.preset),
            )
            .stage_time(
                format!("{name} ({}, {} seeds)", info.preset, info.seeds.len()),
                info.wall_seconds,
            )
            .version(format!("{name} study (build commit)"), info.commit);
        report.study.problems.push(problem);
    }
    // a report of one data ablation misses only the problems of the paper's ablation table
    let ablation = match ablations.as_slice() {
        [Some(id)] => AblationTable::from_id(id),
        _ => None,
    };
    for (problem, why) in absent(&report.study, &presets, ablation)? {
        report = report.absent(problem, why);
    }
    let files = report.write_as(&args.out)?;
    println!(
        "wrote {} and {} from {} studies",
        files.markdown.display(),
        files.results.display(),
        report.study.problems.len()
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn absent_problems_carry_the_presets_refusal_or_the_command() {
        let standard = absent(&StudyResults::default(), &["standard".into()], None).unwrap();
        assert_eq!(standard.len(), physics_envs::problem_ids().len());
        let (name, why) = standard.iter().find(|(n, _)| n == "ML10").unwrap();
        assert!(
            why.contains("no eight-hour budget for ml10"),
            "{name}: {why}"
        );
        let (_, maze) = standard.iter().find(|(n, _)| n == "Maze2D").unwrap();
        assert!(maze.contains("--env maze2d --preset standard"), "{maze}");
        let mixed = absent(
            &StudyResults::default(),
            &["quick".into(), "smoke".into()],
            None,
        )
        .unwrap();
        assert!(
            mixed
                .iter()
                .all(|(_, why)| why == "no study of it was given")
        );
        // one data ablation: only the paper's table's problems, with the ablation's command
        let sparse = absent(
            &StudyResults::default(),
            &["quick".into()],
            Some(AblationTable::SparseReward),
        )
        .unwrap();
        let names: Vec<&str> = sparse.iter().map(|(n, _)| n.as_str()).collect();
        assert_eq!(
            names,
            ["Ant-Direction", "Cheetah-Velocity", "ML1-Pick-Place"]
        );
        assert!(
            sparse[0]
                .1
                .contains("--env ant-dir --preset quick --ablation sparse-reward --out DIR"),
            "{}",
            sparse[0].1
        );
    }
}

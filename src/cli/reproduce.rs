//! `mpdt reproduce`: [`mpdt::study::Study`] from the flags; `--plan` prints its jobs,
//! `--shard` and `--only` run a part of it.

use std::time::Duration;

use clap::Args;
use mpdt::study::{Deadline, Part, Shard, Study, StudyOptions};

/// Options of `mpdt reproduce`: the study, and which part of it to run.
#[derive(Debug, Args)]
pub struct ReproduceArgs {
    #[command(flatten)]
    study: StudyOptions,
    /// Print the study's jobs as JSON lines (data, one per run, report) and do nothing else.
    #[arg(long, conflicts_with_all = ["shard", "only"])]
    plan: bool,
    /// Train and evaluate only the K-th of N interleaved parts of the runs (1 ≤ K ≤ N), into
    /// the usual layout; the data must exist (`--only PROBLEM__data`) and no report is written
    /// (`--only PROBLEM__report`).
    #[arg(long, conflicts_with = "only")]
    shard: Option<Shard>,
    /// Run only the job with this id from `--plan`: `PROBLEM__data`, a run such as
    /// `maze2d__dt__s1`, or `PROBLEM__report` (which requires every run to have finished).
    #[arg(long)]
    only: Option<String>,
    /// Start no run that would not finish within this time from now (e.g. `2h30m`), judged by
    /// the mean time of the study's finished runs of the same method (else of any method; the
    /// first run always starts). Runs not started are named, the report waits for them, and
    /// the same command goes on later.
    #[arg(long, value_parser = humantime::parse_duration)]
    stop_by: Option<Duration>,
}

/// Runs (or resumes) the study, or the part of it `--plan`, `--shard` or `--only` asks for.
pub fn run(args: ReproduceArgs) -> anyhow::Result<()> {
    let mut study = Study::new(args.study)?;
    if let Some(budget) = args.stop_by {
        study = study.with_deadline(Deadline::after(budget));
    }
    if args.plan {
        for job in study.jobs() {
            println!("{}", serde_json::to_string(&job)?);
        }
        return Ok(());
    }
    let part = match (args.shard, args.only) {
        (Some(shard), _) => Part::Shard(shard),
        (None, Some(id)) => Part::Only(id),
        (None, None) => Part::All,
    };
    study.run(&part)
}

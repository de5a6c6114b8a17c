//! `mpdt data`: inspect generated datasets.

use std::path::PathBuf;

use anyhow::Context;
use clap::{Args, Subcommand};
use data_gen::dataset::write_atomic;
use data_gen::summarize;

/// Subcommands of `mpdt data`.
#[derive(Debug, Subcommand)]
pub enum DataCommand {
    /// Per task: the random / medium / expert returns of a generation root (from the
    /// manifests) and the expert's behaviour (cheetah-vel tracking error, ant-dir speed along
    /// the goal direction, from the expert `.npz` files), with the generation wall time.
    Summary(SummaryArgs),
}

/// Options of `mpdt data summary`.
#[derive(Debug, Args)]
pub struct SummaryArgs {
    /// A `mpdt gen` root holding `random/`, `medium/`, `expert/` (whichever exist), or one
    /// dataset directory.
    dir: PathBuf,
    /// Print JSON instead of the Markdown table.
    #[arg(long)]
    json: bool,
    /// Also write the Markdown table to this file (e.g. docs/results/cheetah-vel-data.md).
    #[arg(long)]
    out: Option<PathBuf>,
}

/// Runs a `mpdt data` subcommand.
pub fn run(cmd: &DataCommand) -> anyhow::Result<()> {
    match cmd {
        DataCommand::Summary(args) => summary(args),
    }
}

fn summary(args: &SummaryArgs) -> anyhow::Result<()> {
    let summary = summarize(&args.dir)
        .with_context(|| format!("mpdt data summary {}", args.dir.display()))?;
    let markdown = summary.to_markdown();
    if args.json {
        println!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        print!("{markdown}");
    }
    if let Some(out) = &args.out {
        write_atomic(out, markdown.as_bytes())?;
    }
    Ok(())
}

//! Subcommands; each is a clap-derive struct that is also the command's configuration.

mod bench;
mod data;
mod eval_cmd;
mod gen_cmd;
mod info;
mod report_cmd;
mod reproduce;
mod train;

use clap::{Parser, Subcommand};

/// Minimalist-prompt Decision Transformers, zero-shot, in pure Rust.
#[derive(Debug, Parser)]
#[command(name = "mpdt", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// List the problems with their dimensions, episode lengths, tasks and splits.
    Info(info::InfoArgs),
    /// Generate a dataset: run an expert (or random actions) on every task of a problem.
    Gen(gen_cmd::GenArgs),
    /// Inspect generated datasets: `mpdt data summary DIR`.
    #[command(subcommand)]
    Data(data::DataCommand),
    /// Train one method on a dataset's training tasks (resumable).
    Train(mpdt::study::TrainOptions),
    /// Evaluate a trained run on unseen (test) or seen (train) tasks.
    Eval(eval_cmd::EvalArgs),
    /// Run the whole study for a problem: data, all methods and seeds, tables and plots.
    Reproduce(reproduce::ReproduceArgs),
    /// Merge finished studies (one problem each) into one report of the paper's tables.
    Report(report_cmd::ReportArgs),
    /// Measure throughput; prints JSON with --json.
    #[command(subcommand)]
    Bench(bench::BenchCommand),
}

/// Runs the parsed command.
pub fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Info(args) => info::run(&args),
        Command::Gen(args) => gen_cmd::run(&args),
        Command::Data(cmd) => data::run(&cmd),
        Command::Train(args) => train::run(&args),
        Command::Eval(args) => eval_cmd::run(&args),
        Command::Reproduce(args) => reproduce::run(args),
        Command::Report(args) => report_cmd::run(&args),
        Command::Bench(cmd) => bench::run(&cmd),
    }
}

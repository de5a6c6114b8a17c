//! `mpdt`: the command line of the minimalist-prompt Decision Transformer sandbox.

mod cli;

use std::process::ExitCode;

use clap::Parser;

/// The error and its causes on one line, `a: b: c`; a cause whose text its parent's message
/// already ends with (errors that print their source) is not repeated.
fn one_line(e: &anyhow::Error) -> String {
    let mut out = String::new();
    for cause in e.chain() {
        let text = cause.to_string();
        if out.ends_with(&text) {
            continue;
        }
        if !out.is_empty() {
            out.push_str(": ");
        }
        out.push_str(&text);
    }
    out
}

fn main() -> ExitCode {
    let args = cli::Cli::parse();
    match cli::run(args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", one_line(&e));
            ExitCode::FAILURE
        }
    }
}

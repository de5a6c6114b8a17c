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

/// A command-line error on one line, as every other error: clap's message and its value list
/// or tip, without the pointer to `--help`.
fn clap_one_line(e: &clap::Error) -> String {
    e.render()
        .to_string()
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with("For more information"))
        .collect::<Vec<_>>()
        .join(" ")
}

/// Ends the process quietly on SIGPIPE when its output is closed early, as other Unix tools do
/// (`mpdt reproduce --plan | head`), instead of panicking in `println!`: the Rust runtime
/// ignores SIGPIPE, so a write to a closed pipe returns an error.
#[cfg(unix)]
fn die_on_sigpipe() {
    // SAFETY: resets one signal's disposition to the default before any other thread exists.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}

fn main() -> ExitCode {
    #[cfg(unix)]
    die_on_sigpipe();
    let args = match cli::Cli::try_parse() {
        Ok(args) => args,
        Err(e) if e.use_stderr() => {
            eprintln!("{}", clap_one_line(&e));
            return ExitCode::from(2);
        }
        Err(e) => e.exit(),
    };
    match cli::run(args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", one_line(&e));
            ExitCode::FAILURE
        }
    }
}

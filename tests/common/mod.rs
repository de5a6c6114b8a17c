//! What the CLI test binaries share: the `mpdt` binary they were built with, and the tiny
//! maze dataset several of them train on.

use std::process::{Command, Output};

/// Runs the `mpdt` binary of this build with `args`.
pub fn mpdt(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_mpdt"))
        .args(args)
        .output()
        .expect("mpdt runs")
}

/// A command's stderr as text.
pub fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// `mpdt gen --env maze2d` of 2 + 1 episodes per task and 2 random ones, with `extra`.
pub fn gen_tiny_maze(extra: &[&str], out: &str) -> Output {
    let mut args = vec![
        "gen",
        "--env",
        "maze2d",
        "--episodes",
        "2",
        "--prompt-episodes",
        "1",
        "--random-episodes",
        "2",
    ];
    args.extend_from_slice(extra);
    args.extend(["--out", out]);
    mpdt(&args)
}

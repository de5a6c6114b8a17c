//! Records the git commit the workspace is built from (`MPDT_GIT_COMMIT`, exposed as
//! `data_gen::BUILD_COMMIT`), so manifests, run configurations and reports name the code that
//! ran, not whatever the working directory holds when they are read.

use std::path::PathBuf;
use std::process::Command;

/// `git <args>`'s output, trimmed, if git ran and succeeded.
fn git(args: &[&str]) -> Option<String> {
    Command::new("git")
        .args(args)
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
}

fn main() {
    let commit = git(&["rev-parse", "--short", "HEAD"]).unwrap_or_else(|| "unknown".into());
    println!("cargo:rustc-env=MPDT_GIT_COMMIT={commit}");
    if let Some(dir) = git(&["rev-parse", "--git-dir"]).map(PathBuf::from) {
        for file in ["HEAD", "refs/heads", "packed-refs"] {
            let path = dir.join(file);
            if path.exists() {
                println!("cargo:rerun-if-changed={}", path.display());
            }
        }
    }
}

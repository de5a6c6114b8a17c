//! `mpdt reproduce --reuse STUDY`: a run another study finished with the same settings on the
//! same data is copied in instead of trained again. Training is deterministic given its
//! settings, data and seed, so the copy is what training here would write; it spares an
//! ablation the runs it shares with the method comparison (the expert-data runs of the
//! data-quality ablation, the dense-reward runs of the sparse-reward one).

use std::fs;
use std::path::{Path, PathBuf};

use anyhow::Context;
use walkdir::WalkDir;

/// Copies the run directory `from` to `to`, which must not exist yet: into `to.partial` first,
/// renamed at the end, so that an interrupted copy never looks like a run (the next attempt
/// starts the copy over).
pub fn copy_run(from: &Path, to: &Path) -> anyhow::Result<()> {
    anyhow::ensure!(!to.exists(), "{} exists already", to.display());
    let mut name = to.as_os_str().to_owned();
    name.push(".partial");
    let partial = PathBuf::from(name);
    if partial.exists() {
        fs::remove_dir_all(&partial)
            .with_context(|| format!("removing the interrupted copy {}", partial.display()))?;
    }
    for entry in WalkDir::new(from) {
        let entry = entry.with_context(|| format!("reading {}", from.display()))?;
        let dest = partial.join(entry.path().strip_prefix(from)?);
        if entry.file_type().is_dir() {
            fs::create_dir_all(&dest).with_context(|| format!("creating {}", dest.display()))?;
        } else {
            fs::copy(entry.path(), &dest).with_context(|| {
                format!("copying {} to {}", entry.path().display(), dest.display())
            })?;
        }
    }
    fs::rename(&partial, to)
        .with_context(|| format!("renaming {} to {}", partial.display(), to.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_run_is_copied_whole_and_an_interrupted_copy_is_redone() {
        let root = tempfile::tempdir().unwrap();
        let from = root.path().join("a/runs/r");
        fs::create_dir_all(from.join("rollouts")).unwrap();
        fs::write(from.join("results.json"), "{}").unwrap();
        fs::write(from.join("rollouts/film.gif"), [1u8, 2, 3]).unwrap();
        let to = root.path().join("b/runs/r");
        fs::create_dir_all(root.path().join("b/runs/r.partial")).unwrap();
        fs::write(root.path().join("b/runs/r.partial/stale"), "x").unwrap();
        copy_run(&from, &to).unwrap();
        assert_eq!(fs::read_to_string(to.join("results.json")).unwrap(), "{}");
        assert_eq!(fs::read(to.join("rollouts/film.gif")).unwrap(), [1, 2, 3]);
        assert!(!to.join("stale").exists());
        assert!(!root.path().join("b/runs/r.partial").exists());
        let again = copy_run(&from, &to).unwrap_err().to_string();
        assert!(again.contains("exists already"), "{again}");
    }
}

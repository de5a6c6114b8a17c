//! An exclusive lock on a directory's work, so that two processes (two Slurm shards, or a
//! resubmitted job beside the old one) never write the same run or dataset at once.
//!
//! The lock is an OS file lock (`flock` on Unix) on `NAME.lock` beside the directory: the OS
//! drops it when the process ends, however it ends, so a killed job never leaves a stale lock.
//! On a shared filesystem it holds across machines where the filesystem supports `flock`
//! (NFSv4, Lustre and GPFS do; see `docs/cluster.md`).

use std::fs::{File, OpenOptions, TryLockError};
use std::path::{Path, PathBuf};

use anyhow::Context;

/// A held lock; released when dropped.
#[derive(Debug)]
pub struct DirLock {
    _file: File,
}

/// The lock file of `dir`: `dir` with `.lock` appended, beside it (not inside, so it never
/// becomes part of a dataset or run that is copied or hashed).
pub fn lock_path(dir: &Path) -> PathBuf {
    let mut name = dir.file_name().unwrap_or_default().to_os_string();
    name.push(".lock");
    dir.with_file_name(name)
}

fn open(dir: &Path) -> anyhow::Result<(File, PathBuf)> {
    let path = lock_path(dir);
    if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent)
            .with_context(|| format!("creating {}", parent.display()))?;
    }
    let file = OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(&path)
        .with_context(|| format!("opening lock file {}", path.display()))?;
    Ok((file, path))
}

impl DirLock {
    /// Takes the lock of `dir` or fails at once, naming the lock file, if another process
    /// holds it.
    pub fn try_acquire(dir: &Path) -> anyhow::Result<Self> {
        let (file, path) = open(dir)?;
        match file.try_lock() {
            Ok(()) => Ok(Self { _file: file }),
            Err(TryLockError::WouldBlock) => anyhow::bail!(
                "{} is in use by another process (it holds {}); wait for it to finish or stop it",
                dir.display(),
                path.display()
            ),
            Err(TryLockError::Error(e)) => {
                Err(e).with_context(|| format!("locking {}", path.display()))
            }
        }
    }

    /// Takes the lock of `dir`, waiting for another process to release it.
    pub fn acquire(dir: &Path) -> anyhow::Result<Self> {
        let (file, path) = open(dir)?;
        file.lock()
            .with_context(|| format!("locking {}", path.display()))?;
        Ok(Self { _file: file })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_second_lock_on_the_same_dir_is_refused_until_the_first_is_dropped() {
        let root = tempfile::tempdir().unwrap();
        let run = root.path().join("runs").join("maze2d__dt__s1");
        let first = DirLock::try_acquire(&run).unwrap();
        assert_eq!(
            lock_path(&run),
            root.path().join("runs/maze2d__dt__s1.lock")
        );
        let err = DirLock::try_acquire(&run).unwrap_err().to_string();
        assert!(err.contains("maze2d__dt__s1.lock"), "{err}");
        drop(first);
        DirLock::try_acquire(&run).unwrap();
        DirLock::acquire(&run).unwrap();
    }
}

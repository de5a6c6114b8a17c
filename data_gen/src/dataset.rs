//! Reading and atomically writing dataset directories.

use std::fs;
use std::path::{Path, PathBuf};

use sha2::{Digest, Sha256};

use crate::manifest::FORMAT_VERSION;
use crate::{DataError, Manifest, TaskArrays, npz};

/// The manifest's file name.
pub const MANIFEST: &str = "manifest.json";

/// Hex sha256 of bytes.
pub fn sha256_hex(bytes: &[u8]) -> String {
    hex::encode(Sha256::digest(bytes))
}

/// Writes `bytes` to `path` via a temporary file in the same directory and a rename, so a
/// reader never sees half a file.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), DataError> {
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let mut tmp = tempfile::NamedTempFile::new_in(dir).map_err(DataError::io(dir))?;
    std::io::Write::write_all(&mut tmp, bytes).map_err(DataError::io(path))?;
    tmp.as_file().sync_all().map_err(DataError::io(path))?;
    tmp.persist(path).map_err(|e| DataError::Io {
        path: path.to_path_buf(),
        source: e.error,
    })?;
    Ok(())
}

/// A dataset directory being assembled next to its final place.
pub struct Staging {
    dir: tempfile::TempDir,
    out: PathBuf,
}

impl Staging {
    /// Prepares to write `out`: creates its parent and a hidden staging directory beside it.
    /// Refuses an existing `out` that is not a dataset.
    pub fn new(out: &Path) -> Result<Self, DataError> {
        if out.exists() && !out.join(MANIFEST).exists() {
            let empty = fs::read_dir(out)
                .map_err(DataError::io(out))?
                .next()
                .is_none();
            if !empty {
                return Err(DataError::NotADataset {
                    path: out.to_path_buf(),
                });
            }
        }
        let parent = out
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        fs::create_dir_all(parent).map_err(DataError::io(parent))?;
        let dir = tempfile::Builder::new()
            .prefix(".mpdt-staging-")
            .tempdir_in(parent)
            .map_err(DataError::io(parent))?;
        Ok(Self {
            dir,
            out: out.to_path_buf(),
        })
    }

    /// Writes one file into the staging directory; returns its sha256.
    pub fn write(&self, name: &str, bytes: &[u8]) -> Result<String, DataError> {
        let path = self.dir.path().join(name);
        fs::write(&path, bytes).map_err(DataError::io(&path))?;
        Ok(sha256_hex(bytes))
    }

    /// Writes the manifest and moves the staged directory into place. Until the final rename
    /// the previous dataset (if any) stays intact; the old one is removed only afterwards.
    pub fn commit(self, manifest: &Manifest) -> Result<PathBuf, DataError> {
        let json = serde_json::to_vec_pretty(manifest).expect("manifest serialises");
        self.write(MANIFEST, &json)?;
        let staged = self.dir.keep();
        let old = self.out.with_extension("mpdt-old");
        if self.out.exists() {
            if old.exists() {
                fs::remove_dir_all(&old).map_err(DataError::io(&old))?;
            }
            fs::rename(&self.out, &old).map_err(DataError::io(&self.out))?;
        }
        fs::rename(&staged, &self.out).map_err(DataError::io(&self.out))?;
        if old.exists() {
            fs::remove_dir_all(&old).map_err(DataError::io(&old))?;
        }
        Ok(self.out)
    }
}

/// An opened dataset directory: the manifest, with per-task files loaded on demand and
/// verified against it.
#[derive(Debug, Clone)]
pub struct Dataset {
    dir: PathBuf,
    manifest: Manifest,
}

impl Dataset {
    /// Reads and checks `DIR/manifest.json`.
    pub fn open(dir: impl AsRef<Path>) -> Result<Self, DataError> {
        let dir = dir.as_ref().to_path_buf();
        let path = dir.join(MANIFEST);
        let text = fs::read_to_string(&path).map_err(DataError::io(&path))?;
        let manifest: Manifest =
            serde_json::from_str(&text).map_err(|e| DataError::malformed(&path, e.to_string()))?;
        if manifest.format_version != FORMAT_VERSION {
            return Err(DataError::malformed(
                &path,
                format!(
                    "format_version = {}, this build reads {FORMAT_VERSION}",
                    manifest.format_version
                ),
            ));
        }
        Ok(Self { dir, manifest })
    }

    /// The directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The manifest.
    pub fn manifest(&self) -> &Manifest {
        &self.manifest
    }

    fn load(&self, file: &str, sha256: &str, episodes: usize) -> Result<TaskArrays, DataError> {
        let path = self.dir.join(file);
        let bytes = fs::read(&path).map_err(DataError::io(&path))?;
        let actual = sha256_hex(&bytes);
        if actual != sha256 {
            return Err(DataError::Checksum {
                path,
                expected: sha256.to_string(),
                actual,
            });
        }
        let arrays = npz::decode(&bytes, &path)?;
        let data =
            TaskArrays::from_arrays(arrays, self.manifest.obs_dim, self.manifest.act_dim, &path)?;
        let found = data.episodes().len();
        if found != episodes {
            return Err(DataError::malformed(
                &path,
                format!("holds {found} episodes, the manifest records {episodes}"),
            ));
        }
        Ok(data)
    }

    fn record(&self, index: usize) -> Result<&crate::TaskRecord, DataError> {
        self.manifest.task(index).ok_or_else(|| {
            DataError::malformed(
                self.dir.join(MANIFEST),
                format!("no task with index {index}"),
            )
        })
    }

    /// Loads and verifies task `index`'s main data.
    pub fn task(&self, index: usize) -> Result<TaskArrays, DataError> {
        let r = self.record(index)?;
        self.load(&r.file, &r.sha256, r.episodes)
    }

    /// Loads and verifies task `index`'s prompt set.
    pub fn prompts(&self, index: usize) -> Result<TaskArrays, DataError> {
        let r = self.record(index)?;
        self.load(&r.prompt_file, &r.prompt_sha256, r.prompt_episodes)
    }
}

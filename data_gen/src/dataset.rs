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
    dir: StagingDir,
    out: PathBuf,
}

/// Where a [`Staging`] assembles its files.
enum StagingDir {
    /// Removed when dropped: an interrupted generation leaves nothing behind.
    Temp(tempfile::TempDir),
    /// `.NAME.mpdt-partial` beside the output, kept when dropped so that a restarted
    /// generation with the same settings reuses the files it finished.
    Kept(PathBuf),
}

/// The file of a resumable staging directory that names the generation it belongs to.
const GENERATION: &str = "generation.json";

impl Staging {
    /// Prepares to write `out`: creates its parent and a hidden staging directory beside it
    /// that vanishes unless committed. Refuses an existing `out` that is not a dataset.
    pub fn new(out: &Path) -> Result<Self, DataError> {
        let parent = Self::prepare(out)?;
        let dir = tempfile::Builder::new()
            .prefix(".mpdt-staging-")
            .tempdir_in(&parent)
            .map_err(DataError::io(&parent))?;
        Ok(Self {
            dir: StagingDir::Temp(dir),
            out: out.to_path_buf(),
        })
    }

    /// Like [`Staging::new`], but the staging directory `.NAME.mpdt-partial` survives the
    /// process: if it exists and was started for the same `generation` (a description of every
    /// setting that fixes the files), its finished files are kept for [`Staging::read`];
    /// otherwise it is emptied. The second value says whether an earlier run was resumed.
    pub fn resumable(out: &Path, generation: &str) -> Result<(Self, bool), DataError> {
        let parent = Self::prepare(out)?;
        let name = out
            .file_name()
            .ok_or_else(|| DataError::Invalid(format!("{}: no directory name", out.display())))?;
        let dir = parent.join(format!(".{}.mpdt-partial", name.to_string_lossy()));
        let key = dir.join(GENERATION);
        let resumed = fs::read_to_string(&key).is_ok_and(|k| k == generation);
        if resumed {
            // a killed write's temporary file
            for entry in fs::read_dir(&dir).map_err(DataError::io(&dir))? {
                let path = entry.map_err(DataError::io(&dir))?.path();
                if path
                    .file_name()
                    .is_some_and(|n| n.to_string_lossy().starts_with(".tmp"))
                {
                    fs::remove_file(&path).map_err(DataError::io(&path))?;
                }
            }
        } else {
            if dir.exists() {
                fs::remove_dir_all(&dir).map_err(DataError::io(&dir))?;
            }
            fs::create_dir_all(&dir).map_err(DataError::io(&dir))?;
            write_atomic(&key, generation.as_bytes())?;
        }
        let staging = Self {
            dir: StagingDir::Kept(dir),
            out: out.to_path_buf(),
        };
        Ok((staging, resumed))
    }

    /// The staging directory.
    fn path(&self) -> &Path {
        match &self.dir {
            StagingDir::Temp(d) => d.path(),
            StagingDir::Kept(p) => p,
        }
    }

    /// Removes a staged file (bookkeeping that does not belong in the dataset).
    pub fn remove(&self, name: &str) -> Result<(), DataError> {
        let path = self.path().join(name);
        fs::remove_file(&path).map_err(DataError::io(&path))
    }

    /// A staged file's bytes, if it is there.
    pub fn read(&self, name: &str) -> Option<Vec<u8>> {
        fs::read(self.path().join(name)).ok()
    }

    /// Creates `out`'s parent; refuses an existing `out` that is neither a dataset nor empty.
    fn prepare(out: &Path) -> Result<PathBuf, DataError> {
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
        Ok(parent.to_path_buf())
    }

    /// Writes one file into the staging directory (atomically, so a resumed generation never
    /// finds half a file); returns its sha256.
    pub fn write(&self, name: &str, bytes: &[u8]) -> Result<String, DataError> {
        write_atomic(&self.path().join(name), bytes)?;
        Ok(sha256_hex(bytes))
    }

    /// Writes the manifest and moves the staged directory into place. Until the final rename
    /// the previous dataset (if any) stays intact; the old one is removed only afterwards.
    pub fn commit(self, manifest: &Manifest) -> Result<PathBuf, DataError> {
        let json = serde_json::to_vec_pretty(manifest).expect("manifest serialises");
        self.write(MANIFEST, &json)?;
        let staged = match self.dir {
            StagingDir::Temp(d) => d.keep(),
            StagingDir::Kept(p) => {
                let key = p.join(GENERATION);
                fs::remove_file(&key).map_err(DataError::io(&key))?;
                p
            }
        };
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

    /// A file of the dataset, checked against the manifest's sha256.
    fn read_verified(&self, file: &str, sha256: &str) -> Result<(PathBuf, Vec<u8>), DataError> {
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
        Ok((path, bytes))
    }

    fn load(&self, file: &str, sha256: &str, episodes: usize) -> Result<TaskArrays, DataError> {
        let (path, bytes) = self.read_verified(file, sha256)?;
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

    /// Copies what an evaluation reads into `dir`, atomically: the manifest (tasks, splits,
    /// score references, episode end) and, `with_prompts`, every task's prompt set, each
    /// checked against its sha256 first. The copy opens as a [`Dataset`] whose training files
    /// are absent: it evaluates a run, it does not train one.
    pub fn copy_for_evaluation(&self, dir: &Path, with_prompts: bool) -> Result<(), DataError> {
        let staging = Staging::new(dir)?;
        if with_prompts {
            for r in &self.manifest.tasks {
                let (_, bytes) = self.read_verified(&r.prompt_file, &r.prompt_sha256)?;
                staging.write(&r.prompt_file, &bytes)?;
            }
        }
        staging.commit(&self.manifest)?;
        Ok(())
    }
}

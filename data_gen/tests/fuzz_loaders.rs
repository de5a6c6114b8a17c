//! The loaders of user files under seeded byte mutations (`physics_envs::mutation`): the
//! `.npz` reader, `manifest.json` and SAC learner checkpoints answer every mutated file with an
//! error or a correct load, never a panic or an allocation sized by a corrupted length; and a
//! checkpoint or finished stream with one flipped byte is refused by name.

mod common;

use std::fs;
use std::path::Path;

use common::tiny;
use data_gen::sac_streams::Streams;
use data_gen::{
    Dataset, GenConfig, Quality, SacProgress, generate, generate_sac, npz, sac_checkpoint,
};
use indicatif::ProgressBar;
use physics_envs::mutation::Mutator;

/// Runs `load` on `cases` mutations of `original`: errors are expected, panics are not.
fn survive<T, E>(name: &str, original: &[u8], cases: u64, load: impl Fn(&[u8]) -> Result<T, E>) {
    Mutator::new(original, 0x10ad).each_case(name, cases, |_, bytes| {
        let _ = load(bytes);
    });
}

fn small_dataset(dir: &Path) {
    let cfg = GenConfig::new("maze2d", Quality::Expert)
        .episodes(2)
        .prompt_episodes(1)
        .random_episodes(2)
        .seed(1);
    generate(&cfg, dir, &ProgressBar::hidden()).unwrap();
}

#[test]
fn npz_and_manifest_mutations_give_errors_not_panics() {
    let root = tempfile::tempdir().unwrap();
    let dir = root.path().join("d");
    small_dataset(&dir);
    let task = fs::read(dir.join("task_00.npz")).unwrap();
    survive("task_00.npz", &task, 4000, |b| {
        npz::decode(b, Path::new("task_00.npz"))
    });
    let manifest = fs::read(dir.join("manifest.json")).unwrap();
    let path = dir.join("manifest.json");
    survive("manifest.json", &manifest, 3000, |b| {
        fs::write(&path, b).unwrap();
        Dataset::open(&dir).and_then(|ds| ds.task(0))
    });
}

#[test]
fn sac_checkpoint_mutations_give_errors_not_panics_and_a_flipped_byte_is_named() {
    let cfg = tiny().steps_per_task(1000).checkpoint_every(200);
    let root = tempfile::tempdir().unwrap();
    let progress = SacProgress::hidden();
    let streams = Streams::open(&cfg, root.path()).unwrap();
    streams.advance(1, &[1], 400, &progress).unwrap();
    streams.advance(2, &[2], 1000, &progress).unwrap();
    let spec = streams.spec().clone();
    drop(streams);
    let checkpoint = root.path().join("streams/task_01.checkpoint.safetensors");
    let good = fs::read(&checkpoint).unwrap();
    let scratch = root.path().join("scratch.safetensors");
    survive("task_01.checkpoint.safetensors", &good, 2000, |b| {
        fs::write(&scratch, b).unwrap();
        sac_checkpoint::load(&scratch, &[1], &cfg.sac, spec.obs_dim, spec.act_dim)
    });

    // one byte inside the last stored tensor, then the finished stream's npz: both refused
    let mut flipped = good.clone();
    let at = flipped.len() - 2;
    flipped[at] ^= 0x04;
    fs::write(&checkpoint, &flipped).unwrap();
    let err = generate_sac(&cfg, &[Quality::Expert], root.path(), &progress)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("task_01.checkpoint.safetensors") && err.contains("sha256 mismatch"),
        "{err}"
    );
    assert_eq!(
        fs::read(&checkpoint).unwrap(),
        flipped,
        "nothing overwritten"
    );
    fs::write(&checkpoint, &good).unwrap();
    let stream = root.path().join("streams/task_02.npz");
    let mut bytes = fs::read(&stream).unwrap();
    let mid = bytes.len() / 2;
    bytes[mid] ^= 0x01;
    fs::write(&stream, &bytes).unwrap();
    let err = generate_sac(&cfg, &[Quality::Expert], root.path(), &progress)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("task_02.npz") && err.contains("sha256"),
        "{err}"
    );
}

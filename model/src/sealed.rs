//! Sealed safetensors files: every checkpoint mpdt writes carries a sha256 of its tensors and
//! metadata in its own metadata (key [`DIGEST_KEY`]), verified on every read, so a flipped bit
//! or a half-copied file is refused instead of silently used. The header is written with its
//! keys sorted, so equal contents give byte-identical files (the safetensors crate serialises
//! its metadata from a `HashMap`, whose order changes from run to run).
//!
//! The digest covers, in name order, each tensor's name, dtype, shape and bytes, then every
//! metadata entry but the digest itself in key order, each field length-prefixed. It does not
//! depend on where the tensors sit in the file.

use std::collections::{BTreeMap, HashMap};
use std::path::Path;

use safetensors::SafeTensors;
use safetensors::tensor::{Dtype, TensorView};
use serde_json::Value;
use sha2::{Digest, Sha256};

use crate::error::{ModelError, Result};

/// The metadata key holding the hex sha256.
pub const DIGEST_KEY: &str = "sha256";

fn bad(path: &Path, reason: impl Into<String>) -> ModelError {
    ModelError::Checkpoint {
        path: path.to_path_buf(),
        reason: reason.into(),
    }
}

fn field(h: &mut Sha256, bytes: &[u8]) {
    h.update((bytes.len() as u64).to_le_bytes());
    h.update(bytes);
}

/// The digest of `tensors` (name, dtype, shape, bytes) and `meta` (without [`DIGEST_KEY`]).
fn digest<'a>(
    tensors: impl IntoIterator<Item = (&'a str, Dtype, &'a [usize], &'a [u8])>,
    meta: &BTreeMap<String, String>,
) -> String {
    let mut sorted: Vec<_> = tensors.into_iter().collect();
    sorted.sort_by(|a, b| a.0.cmp(b.0));
    let mut h = Sha256::new();
    for (name, dtype, shape, data) in sorted {
        field(&mut h, name.as_bytes());
        field(&mut h, format!("{dtype:?}").as_bytes());
        let dims: Vec<u8> = shape
            .iter()
            .flat_map(|&d| (d as u64).to_le_bytes())
            .collect();
        field(&mut h, &dims);
        field(&mut h, data);
    }
    for (k, v) in meta.iter().filter(|(k, _)| *k != DIGEST_KEY) {
        field(&mut h, k.as_bytes());
        field(&mut h, v.as_bytes());
    }
    hex::encode(h.finalize())
}

/// `v` with every object's keys in sorted order.
fn sorted(v: Value) -> Value {
    match v {
        Value::Object(map) => {
            let by_key: BTreeMap<String, Value> = map.into_iter().collect();
            Value::Object(by_key.into_iter().map(|(k, v)| (k, sorted(v))).collect())
        }
        other => other,
    }
}

/// Serialises `tensors` with `meta` and their digest; `path` names the file in errors.
pub fn seal(
    tensors: Vec<(String, TensorView<'_>)>,
    mut meta: BTreeMap<String, String>,
    path: &Path,
) -> Result<Vec<u8>> {
    meta.insert(
        DIGEST_KEY.into(),
        digest(
            tensors
                .iter()
                .map(|(n, v)| (n.as_str(), v.dtype(), v.shape(), v.data())),
            &meta,
        ),
    );
    let meta: HashMap<String, String> = meta.into_iter().collect();
    let mut bytes =
        safetensors::serialize(tensors, Some(meta)).map_err(|e| bad(path, e.to_string()))?;
    let n = u64::from_le_bytes(bytes[..8].try_into().expect("8 bytes")) as usize;
    let header: Value =
        serde_json::from_slice(&bytes[8..8 + n]).map_err(|e| bad(path, e.to_string()))?;
    let canonical = serde_json::to_vec(&sorted(header)).expect("a JSON value serialises");
    let written = bytes[8..8 + n]
        .iter()
        .rposition(|&b| b != b' ')
        .map_or(0, |i| i + 1);
    if canonical.len() != written {
        return Err(bad(
            path,
            format!(
                "sorted header is {} bytes, safetensors wrote {written}",
                canonical.len()
            ),
        ));
    }
    bytes[8..8 + written].copy_from_slice(&canonical);
    Ok(bytes)
}

/// Parses and verifies bytes written by [`seal`]: the tensors and the metadata. A missing or
/// wrong digest is an error naming `path`.
pub fn open<'a>(
    bytes: &'a [u8],
    path: &Path,
) -> Result<(SafeTensors<'a>, BTreeMap<String, String>)> {
    let (_, header) = SafeTensors::read_metadata(bytes).map_err(|e| bad(path, e.to_string()))?;
    let meta: BTreeMap<String, String> = header
        .metadata()
        .clone()
        .unwrap_or_default()
        .into_iter()
        .collect();
    let st = SafeTensors::deserialize(bytes).map_err(|e| bad(path, e.to_string()))?;
    let stored = meta.get(DIGEST_KEY).ok_or_else(|| {
        bad(
            path,
            "no sha256 in the metadata (written before checkpoints were verified); re-train the \
             run or delete the file",
        )
    })?;
    let views = st.tensors();
    let actual = digest(
        views
            .iter()
            .map(|(n, v)| (n.as_str(), v.dtype(), v.shape(), v.data())),
        &meta,
    );
    if *stored != actual {
        return Err(bad(
            path,
            format!(
                "sha256 mismatch (stored {stored}, contents {actual}): the file is damaged, by a \
                 flipped bit or a partial copy; re-train the run or delete the file (nothing was \
                 overwritten)"
            ),
        ));
    }
    Ok((st, meta))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn file(meta: &[(&str, &str)]) -> Vec<u8> {
        let a: Vec<u8> = [1.0f32, 2.0, 3.0]
            .iter()
            .flat_map(|x| x.to_le_bytes())
            .collect();
        let b: Vec<u8> = [4.0f32].iter().flat_map(|x| x.to_le_bytes()).collect();
        let views = vec![
            (
                "b".into(),
                TensorView::new(Dtype::F32, vec![1], &b).unwrap(),
            ),
            (
                "a".into(),
                TensorView::new(Dtype::F32, vec![3], &a).unwrap(),
            ),
        ];
        let meta = meta
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
        seal(views, meta, Path::new("x.safetensors")).unwrap()
    }

    #[test]
    fn equal_contents_give_equal_bytes_and_every_data_byte_is_covered() {
        let meta = [
            ("format", "t"),
            ("iteration", "3"),
            ("seed", "1"),
            ("z", ""),
        ];
        let bytes = file(&meta);
        for _ in 0..8 {
            assert_eq!(file(&meta), bytes, "the header order must not vary");
        }
        let (_, read) = open(&bytes, Path::new("x")).unwrap();
        assert_eq!(read["iteration"], "3");
        let start = bytes.len() - 16;
        for i in start..bytes.len() {
            let mut flipped = bytes.clone();
            flipped[i] ^= 0x01;
            let err = open(&flipped, Path::new("run/ckpt.safetensors"))
                .unwrap_err()
                .to_string();
            assert!(
                err.contains("run/ckpt.safetensors") && err.contains("sha256 mismatch"),
                "{err}"
            );
        }
    }
}

//! numpy `.npz` archives: a zip of `.npy` files, uncompressed, as `np.savez` writes them.
//!
//! The `.npy` encoding is npyz's; the zip container is the `zip` crate's (npyz's own npz
//! feature pins an old zip). Entries carry a fixed timestamp so the same arrays always give
//! the same bytes.

use std::io::{Cursor, Read, Write};
use std::path::Path;

use npyz::WriterBuilder;
use zip::write::SimpleFileOptions;

use crate::DataError;

/// The element data of one array.
#[derive(Debug, Clone, PartialEq)]
pub enum ArrayData {
    /// `<f4`.
    F32(Vec<f32>),
    /// `|b1`.
    Bool(Vec<bool>),
}

impl ArrayData {
    fn len(&self) -> usize {
        match self {
            ArrayData::F32(v) => v.len(),
            ArrayData::Bool(v) => v.len(),
        }
    }
}

/// A named n-d array in C order.
#[derive(Debug, Clone, PartialEq)]
pub struct Array {
    /// Name inside the archive (without `.npy`).
    pub name: String,
    /// Shape.
    pub shape: Vec<u64>,
    /// Elements, row-major.
    pub data: ArrayData,
}

fn npy_bytes<T: npyz::AutoSerialize + Copy>(
    shape: &[u64],
    values: &[T],
) -> std::io::Result<Vec<u8>> {
    let mut buf = Vec::new();
    let mut w = npyz::WriteOptions::<T>::new()
        .default_dtype()
        .shape(shape)
        .writer(&mut buf)
        .begin_nd()?;
    w.extend(values.iter().copied())?;
    w.finish()?;
    Ok(buf)
}

fn encode_npy(array: &Array) -> std::io::Result<Vec<u8>> {
    match &array.data {
        ArrayData::F32(v) => npy_bytes(&array.shape, v),
        ArrayData::Bool(v) => npy_bytes(&array.shape, v),
    }
}

/// Encodes arrays as `.npz` bytes. `path` only names the file in errors.
pub fn encode(arrays: &[Array], path: &Path) -> Result<Vec<u8>, DataError> {
    let mut zip = zip::ZipWriter::new(Cursor::new(Vec::new()));
    let options = SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Stored)
        .last_modified_time(zip::DateTime::default());
    for array in arrays {
        let expected: u64 = array.shape.iter().product();
        assert_eq!(
            expected,
            array.data.len() as u64,
            "npz::encode: '{}' shape does not match its data",
            array.name
        );
        let bytes = encode_npy(array).map_err(DataError::io(path))?;
        zip.start_file(npyz::npz::file_name_from_array_name(&array.name), options)
            .map_err(|e| DataError::malformed(path, format!("zip: {e}")))?;
        zip.write_all(&bytes).map_err(DataError::io(path))?;
    }
    let cursor = zip
        .finish()
        .map_err(|e| DataError::malformed(path, format!("zip: {e}")))?;
    Ok(cursor.into_inner())
}

/// Decodes every array of an `.npz` held in memory. `path` names the file in errors.
pub fn decode(bytes: &[u8], path: &Path) -> Result<Vec<Array>, DataError> {
    let bad = |m: String| DataError::malformed(path, m);
    let mut zip = zip::ZipArchive::new(Cursor::new(bytes))
        .map_err(|e| bad(format!("not a zip archive: {e}")))?;
    // Sizes below come from the file's own headers; a corrupted one must not size an
    // allocation beyond the bytes there are (np.savez stores entries uncompressed).
    let mut arrays = Vec::with_capacity(zip.len().min(bytes.len() / 64));
    for i in 0..zip.len() {
        let mut entry = zip
            .by_index(i)
            .map_err(|e| bad(format!("zip entry {i}: {e}")))?;
        let file_name = entry
            .name()
            .map_err(|e| bad(format!("zip entry {i}: {e}")))?
            .to_string();
        let Some(name) = npyz::npz::array_name_from_file_name(&file_name).map(str::to_string)
        else {
            continue;
        };
        let mut raw = Vec::with_capacity((entry.size() as usize).min(bytes.len()));
        (&mut entry)
            .take(bytes.len() as u64 + 1)
            .read_to_end(&mut raw)
            .map_err(|e| bad(format!("array '{name}': {e}")))?;
        if raw.len() > bytes.len() {
            return Err(bad(format!(
                "array '{name}' inflates beyond the archive (a compressed or corrupted entry)"
            )));
        }
        let npy = npyz::NpyFile::new(&raw[..]).map_err(|e| bad(format!("array '{name}': {e}")))?;
        let shape = npy.shape().to_vec();
        let elements = shape.iter().try_fold(1u64, |n, &d| n.checked_mul(d));
        if elements.is_none_or(|n| n > raw.len() as u64) {
            return Err(bad(format!(
                "array '{name}' claims shape {shape:?}, more elements than its {} bytes",
                raw.len()
            )));
        }
        let dtype = npy.dtype();
        let data = match dtype.descr().as_str() {
            "'<f4'" => ArrayData::F32(
                npy.into_vec::<f32>()
                    .map_err(|e| bad(format!("array '{name}': {e}")))?,
            ),
            "'|b1'" => ArrayData::Bool(
                npy.into_vec::<bool>()
                    .map_err(|e| bad(format!("array '{name}': {e}")))?,
            ),
            other => {
                return Err(bad(format!(
                    "array '{name}' has dtype {other}, expected <f4 or |b1"
                )));
            }
        };
        arrays.push(Array { name, shape, data });
    }
    Ok(arrays)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Vec<Array> {
        vec![
            Array {
                name: "observations".into(),
                shape: vec![3, 2],
                data: ArrayData::F32(vec![0.5, -1.0, 2.0, 3.25, f32::MIN_POSITIVE, 7.0]),
            },
            Array {
                name: "terminals".into(),
                shape: vec![3],
                data: ArrayData::Bool(vec![false, true, false]),
            },
        ]
    }

    #[test]
    fn round_trips_and_is_byte_stable() {
        let p = Path::new("x.npz");
        let a = encode(&sample(), p).unwrap();
        assert_eq!(a, encode(&sample(), p).unwrap());
        assert_eq!(decode(&a, p).unwrap(), sample());
    }

    #[test]
    fn garbage_names_the_file() {
        let err = decode(b"not a zip", Path::new("bad.npz")).unwrap_err();
        assert!(err.to_string().starts_with("bad.npz: not a zip"), "{err}");
    }
}

//! Safetensors weight files: shape-checked tensor lookup by PyTorch module path, config in metadata.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use ndarray::{Array1, Array2, Array3, ArrayD, IxDyn};
use safetensors::tensor::{Dtype, Metadata};
use safetensors::SafeTensors;

use crate::error::{GdpError, Result};

/// A whole safetensors file, memory-mapped (or given as bytes), parsed and validated once.
///
/// Tensor names are the PyTorch module paths of `training/` (`encoder.conv_layers.0.weight`), so
/// the same file is loaded by `torch` and by this crate.
pub struct Weights {
    path: PathBuf,
    /// Shared with the [`F16Values`] handed out, which keep the file's memory alive.
    bytes: Arc<Storage>,
    data_start: usize,
    header: Metadata,
}

impl std::fmt::Debug for Weights {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Weights")
            .field("path", &self.path)
            .field("tensors", &self.header.tensors().len())
            .finish()
    }
}

/// The file's bytes: mapped (a file opened from disk is not copied; pages are read as tensors are
/// converted) or owned.
enum Storage {
    Mapped(memmap2::Mmap),
    Owned(Vec<u8>),
}

impl std::ops::Deref for Storage {
    type Target = [u8];
    fn deref(&self) -> &[u8] {
        match self {
            Storage::Mapped(m) => m,
            Storage::Owned(v) => v,
        }
    }
}

/// A tensor's f16 values where the file holds them (no copy), sharing its memory: see
/// [`Weights::f16_values`].
#[derive(Clone)]
pub struct F16Values {
    bytes: Arc<Storage>,
    /// Byte offset of the first value in `bytes`, 2-byte aligned in memory.
    start: usize,
    len: usize,
}

impl F16Values {
    pub fn as_slice(&self) -> &[half::f16] {
        let raw = &self.bytes[self.start..self.start + 2 * self.len];
        // SAFETY: every 16-bit pattern is a valid f16, and `Weights::f16_values` only makes values
        // whose bytes are aligned for it (so the middle part is all of `raw`).
        let (prefix, halves, _) = unsafe { raw.align_to::<half::f16>() };
        debug_assert!(prefix.is_empty() && halves.len() == self.len);
        halves
    }

    /// Values `range` of these (e.g. some rows of a row-major matrix), sharing the same memory.
    /// Panics if `range` is not inside them.
    pub fn sub(&self, range: std::ops::Range<usize>) -> Self {
        assert!(
            range.start <= range.end && range.end <= self.len,
            "{range:?} of {} values",
            self.len
        );
        Self {
            bytes: Arc::clone(&self.bytes),
            start: self.start + 2 * range.start,
            len: range.len(),
        }
    }

    pub fn len(&self) -> usize {
        self.len
    }

    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
}

impl std::fmt::Debug for F16Values {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "F16Values({} values in place)", self.len)
    }
}

/// f16 values not aligned in memory are converted per block through a small buffer, so that the
/// slice conversion (F16C, 8 at a time, when the CPU has it) needs no copy of the whole tensor.
const F16_BLOCK: usize = 1024;

/// Little-endian f16 bytes as f32: read in place where they are aligned (a safetensors file's data
/// is, on a little-endian CPU), else block by block through a buffer.
fn f16_to_f32(raw: &[u8]) -> Vec<f32> {
    use half::slice::HalfFloatSliceExt;
    let mut out = vec![0.0f32; raw.len() / 2];
    // SAFETY: every 16-bit pattern is a valid f16; `align_to` only yields a middle part that is
    // aligned and inside `raw`.
    let (prefix, halves, suffix) = unsafe { raw.align_to::<half::f16>() };
    if cfg!(target_endian = "little") && prefix.is_empty() && suffix.is_empty() {
        halves.convert_to_f32_slice(&mut out);
        return out;
    }
    let mut block = [half::f16::ZERO; F16_BLOCK];
    for (bytes, dst) in raw.chunks(2 * F16_BLOCK).zip(out.chunks_mut(F16_BLOCK)) {
        let block = &mut block[..dst.len()];
        for (h, b) in block.iter_mut().zip(bytes.chunks_exact(2)) {
            *h = half::f16::from_le_bytes([b[0], b[1]]);
        }
        block.convert_to_f32_slice(dst);
    }
    out
}

impl Weights {
    pub fn open(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let file = std::fs::File::open(path).map_err(|e| GdpError::io(path, e))?;
        if !file
            .metadata()
            .map_err(|e| GdpError::io(path, e))?
            .is_file()
        {
            return Err(GdpError::Weights {
                path: path.to_path_buf(),
                msg: "not a file".into(),
            });
        }
        // SAFETY: the map is only read. As with every memory-mapped model loader, a file truncated
        // by another process while it is mapped (for as long as a layer reads its f16 weights in
        // place) would fault; weight files are not written in place (the trainer writes a new
        // file and renames it over the old).
        let map = unsafe { memmap2::Mmap::map(&file) }.map_err(|e| GdpError::io(path, e))?;
        Self::from_storage(path, Storage::Mapped(map))
    }

    /// `path` is only used in error messages.
    pub fn from_bytes(path: impl AsRef<Path>, bytes: Vec<u8>) -> Result<Self> {
        Self::from_storage(path, Storage::Owned(bytes))
    }

    fn from_storage(path: impl AsRef<Path>, bytes: Storage) -> Result<Self> {
        let path = path.as_ref().to_path_buf();
        // `deserialize` checks the header, every offset and that the data section has the right length.
        SafeTensors::deserialize(&bytes).map_err(|e| GdpError::Weights {
            path: path.clone(),
            msg: e.to_string(),
        })?;
        let (header_len, header) =
            SafeTensors::read_metadata(&bytes).map_err(|e| GdpError::Weights {
                path: path.clone(),
                msg: e.to_string(),
            })?;
        Ok(Self {
            path,
            bytes: Arc::new(bytes),
            data_start: 8 + header_len,
            header,
        })
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The string metadata of the file (`__metadata__`).
    pub fn metadata(&self) -> HashMap<String, String> {
        self.header.metadata().clone().unwrap_or_default()
    }

    pub fn names(&self) -> Vec<String> {
        let mut names: Vec<String> = self.header.tensors().into_keys().collect();
        names.sort();
        names
    }

    /// The shape stored for `name`.
    pub fn shape(&self, name: &str) -> Result<Vec<usize>> {
        self.header
            .info(name)
            .map(|i| i.shape.clone())
            .ok_or_else(|| self.missing(name))
    }

    fn shape_mismatch(&self, name: &str, expected: &[usize], got: &[usize]) -> GdpError {
        GdpError::ShapeMismatch {
            path: self.path.clone(),
            name: name.to_string(),
            expected: expected.to_vec(),
            got: got.to_vec(),
        }
    }

    fn non_finite(&self, name: &str, index: usize) -> GdpError {
        GdpError::Weights {
            path: self.path.clone(),
            msg: format!("tensor `{name}` holds a non-finite value at flat index {index}"),
        }
    }

    fn missing(&self, name: &str) -> GdpError {
        GdpError::Weights {
            path: self.path.clone(),
            msg: format!("tensor `{name}` is missing"),
        }
    }

    /// Tensor `name` as f32 (f32, f16 and bf16 are accepted), checked against `expected` shape.
    pub fn tensor(&self, name: &str, expected: &[usize]) -> Result<ArrayD<f32>> {
        let info = self.header.info(name).ok_or_else(|| self.missing(name))?;
        if info.shape != expected {
            return Err(self.shape_mismatch(name, expected, &info.shape));
        }
        let (start, end) = info.data_offsets;
        let raw = &self.bytes[self.data_start + start..self.data_start + end];
        let values: Vec<f32> = match info.dtype {
            Dtype::F32 => raw
                .chunks_exact(4)
                .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
                .collect(),
            Dtype::F16 => f16_to_f32(raw),
            Dtype::BF16 => raw
                .chunks_exact(2)
                .map(|b| half::bf16::from_le_bytes([b[0], b[1]]).to_f32())
                .collect(),
            other => {
                return Err(GdpError::Weights {
                    path: self.path.clone(),
                    msg: format!(
                        "tensor `{name}` has dtype {other:?}; only F32, F16 and BF16 are supported"
                    ),
                })
            }
        };
        if let Some(bad) = values.iter().position(|v| !v.is_finite()) {
            return Err(self.non_finite(name, bad));
        }
        ArrayD::from_shape_vec(IxDyn(expected), values).map_err(|e| GdpError::Weights {
            path: self.path.clone(),
            msg: format!("tensor `{name}`: {e}"),
        })
    }

    /// Tensor `name`'s values in the file's memory, checked against `expected` shape and for
    /// finite values, where the file stores it as f16 that a little-endian CPU can read in place;
    /// `None` where it does not (other dtypes, unaligned data: [`Weights::tensor`] converts those).
    pub fn f16_values(&self, name: &str, expected: &[usize]) -> Result<Option<F16Values>> {
        let info = self.header.info(name).ok_or_else(|| self.missing(name))?;
        if info.shape != expected {
            return Err(self.shape_mismatch(name, expected, &info.shape));
        }
        let (start, end) = info.data_offsets;
        let start = self.data_start + start;
        let raw = &self.bytes[start..self.data_start + end];
        if info.dtype != Dtype::F16
            || cfg!(target_endian = "big")
            || raw.as_ptr().align_offset(2) != 0
        {
            return Ok(None);
        }
        let values = F16Values {
            bytes: Arc::clone(&self.bytes),
            start,
            len: raw.len() / 2,
        };
        // Exponent bits all set: an infinity or a NaN (looked for by blocks, which vectorises).
        let non_finite = |h: &half::f16| h.to_bits() & 0x7c00 == 0x7c00;
        let halves = values.as_slice();
        if halves
            .chunks(F16_BLOCK)
            .any(|block| block.iter().fold(false, |bad, h| bad | non_finite(h)))
        {
            let bad = halves.iter().position(non_finite).expect("found above");
            return Err(self.non_finite(name, bad));
        }
        Ok(Some(values))
    }

    pub fn vector(&self, name: &str, len: usize) -> Result<Array1<f32>> {
        Ok(self
            .tensor(name, &[len])?
            .into_dimensionality()
            .expect("shape was checked"))
    }

    pub fn matrix(&self, name: &str, rows: usize, cols: usize) -> Result<Array2<f32>> {
        Ok(self
            .tensor(name, &[rows, cols])?
            .into_dimensionality()
            .expect("shape was checked"))
    }

    pub fn tensor3(&self, name: &str, dims: [usize; 3]) -> Result<Array3<f32>> {
        Ok(self
            .tensor(name, &dims)?
            .into_dimensionality()
            .expect("shape was checked"))
    }
}

/// A safetensors file of one f16 tensor `w` of `shape` holding `values`, read back in place (for
/// tests of the layers that multiply such weights).
#[cfg(test)]
pub(crate) fn f16_values_for_test(values: &[half::f16], shape: &[usize]) -> F16Values {
    let bytes: Vec<u8> = values.iter().flat_map(|h| h.to_le_bytes()).collect();
    let view = safetensors::tensor::TensorView::new(Dtype::F16, shape.to_vec(), &bytes).unwrap();
    let file = safetensors::serialize([("w", view)], None).unwrap();
    Weights::from_bytes("test.safetensors", file)
        .unwrap()
        .f16_values("w", shape)
        .unwrap()
        .expect("f16 data, aligned")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn f16_tensors_are_read_in_place_and_checked() {
        let values: Vec<half::f16> = (0..12)
            .map(|i| half::f16::from_f32(i as f32 - 5.5))
            .collect();
        let read = f16_values_for_test(&values, &[3, 4]);
        assert_eq!(read.as_slice(), &values[..]);
        assert_eq!(read.sub(4..8).as_slice(), &values[4..8]);
        // An f32 tensor is not f16 data: converted by `tensor` instead.
        let f32_bytes: Vec<u8> = (0..4).flat_map(|i| (i as f32).to_le_bytes()).collect();
        let view = safetensors::tensor::TensorView::new(Dtype::F32, vec![4], &f32_bytes).unwrap();
        let file = safetensors::serialize([("v", view)], None).unwrap();
        let w = Weights::from_bytes("f32.safetensors", file).unwrap();
        assert!(w.f16_values("v", &[4]).unwrap().is_none());
        // A wrong shape, and a non-finite value, are errors naming the file and the tensor.
        let mut bad = values.clone();
        bad[9] = half::f16::INFINITY;
        let bytes: Vec<u8> = bad.iter().flat_map(|h| h.to_le_bytes()).collect();
        let view = safetensors::tensor::TensorView::new(Dtype::F16, vec![3, 4], &bytes).unwrap();
        let file = safetensors::serialize([("w", view)], None).unwrap();
        let w = Weights::from_bytes("bad.safetensors", file).unwrap();
        let shape = w.f16_values("w", &[4, 3]).unwrap_err().to_string();
        assert!(
            shape.contains("bad.safetensors") && shape.contains('w'),
            "{shape}"
        );
        let inf = w.f16_values("w", &[3, 4]).unwrap_err().to_string();
        assert!(
            inf.contains("bad.safetensors") && inf.contains("non-finite value at flat index 9"),
            "{inf}"
        );
    }

    #[test]
    fn f16_bytes_convert_the_same_aligned_or_not() {
        let values: Vec<f32> = (0..2500).map(|i| (i as f32 - 1250.0) / 64.0).collect();
        let mut bytes = vec![0u8];
        for v in &values {
            bytes.extend(half::f16::from_f32(*v).to_le_bytes());
        }
        // One of the two starts is 2-byte aligned and reads in place, the other goes by blocks.
        assert_eq!(f16_to_f32(&bytes[1..]), values);
        let shifted = bytes[1..].to_vec();
        assert_eq!(f16_to_f32(&shifted), values);
        let mut odd = vec![0u8; 1];
        odd.extend(&shifted);
        assert_eq!(f16_to_f32(&odd[1..]), values);
    }
}

//! Precomputed features from `.npy` (`[T, D]`, float32 or float64), e.g. VOCASET's DeepSpeech
//! features at 50 fps.

use std::path::Path;

use ndarray::Array2;
use ndarray_npy::{ReadNpyExt, WriteNpyExt};

use crate::atomic::write_atomically;

use crate::error::{GdpError, Result};

use super::SpeechFeatures;

/// Reads a 2-D float `.npy` as `[T, D]` features at `fps`.
pub fn read_features_npy(path: &Path, fps: f32) -> Result<SpeechFeatures> {
    let frames = read_matrix_npy(path)?;
    SpeechFeatures::new(frames, fps, path.display().to_string())
}

/// A 2-D float32 or float64 `.npy` as f32.
pub fn read_matrix_npy(path: &Path) -> Result<Array2<f32>> {
    let bytes = std::fs::read(path).map_err(|e| GdpError::io(path, e))?;
    let bad = |msg: String| GdpError::Npy {
        path: path.to_path_buf(),
        msg,
    };
    match Array2::<f32>::read_npy(bytes.as_slice()) {
        Ok(a) => Ok(a),
        Err(first) => match Array2::<f64>::read_npy(bytes.as_slice()) {
            Ok(a) => Ok(a.mapv(|v| v as f32)),
            Err(_) => Err(bad(format!(
                "expected a 2-D float32 or float64 array [T, D]: {first}"
            ))),
        },
    }
}

/// Writes `[T, D]` float32 atomically.
pub fn write_matrix_npy(path: &Path, matrix: &Array2<f32>) -> Result<()> {
    write_atomically(path, |w| matrix.write_npy(w).map_err(std::io::Error::other))
}

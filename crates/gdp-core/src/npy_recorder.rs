//! An animation written to `.npy` as its frames come: after every frame the file is a valid
//! `[T, N, 3]` float32 array of the frames so far, so a live session stopped by Ctrl-C, a kill or a
//! closed pipe keeps everything it streamed.
//!
//! The header has a fixed length (128 bytes, NumPy format 1.0): the frame count is rewritten in
//! place after each frame's data is appended, so no frame is counted before all its bytes are
//! there.

use std::fs::File;
use std::io::{Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

use crate::error::{GdpError, Result};

/// Magic, version, header length, then the header dict padded with spaces to this many bytes.
const HEADER_BYTES: usize = 128;

/// Appends frames of `num_vertices` points to a `.npy` file.
#[derive(Debug)]
pub struct NpyRecorder {
    file: File,
    path: PathBuf,
    num_vertices: usize,
    frames: usize,
}

/// The 128 bytes that start a float32 `[frames, num_vertices, 3]` array.
fn header(frames: usize, num_vertices: usize) -> Vec<u8> {
    let dict = format!(
        "{{'descr': '<f4', 'fortran_order': False, 'shape': ({frames}, {num_vertices}, 3), }}"
    );
    let mut out = b"\x93NUMPY\x01\x00".to_vec();
    out.extend_from_slice(&((HEADER_BYTES - 10) as u16).to_le_bytes());
    out.extend_from_slice(dict.as_bytes());
    // (Two 20-digit counts still leave room: the dict is at most 102 bytes.)
    out.resize(HEADER_BYTES - 1, b' ');
    out.push(b'\n');
    out
}

impl NpyRecorder {
    /// Creates (or truncates) `path` holding no frames yet.
    pub fn create(path: &Path, num_vertices: usize) -> Result<Self> {
        let mut file = File::create(path).map_err(|e| GdpError::io(path, e))?;
        file.write_all(&header(0, num_vertices))
            .map_err(|e| GdpError::io(path, e))?;
        Ok(Self {
            file,
            path: path.to_path_buf(),
            num_vertices,
            frames: 0,
        })
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Frames written so far.
    pub fn frames(&self) -> usize {
        self.frames
    }

    /// Appends one frame (`num_vertices` points) and counts it in the header.
    pub fn push(&mut self, vertices: &[[f32; 3]]) -> Result<()> {
        if vertices.len() != self.num_vertices {
            return Err(GdpError::Export(format!(
                "{}: a frame of {} vertices in a recording of {}",
                self.path.display(),
                vertices.len(),
                self.num_vertices
            )));
        }
        let bytes: Vec<u8> = vertices
            .iter()
            .flatten()
            .flat_map(|v| v.to_le_bytes())
            .collect();
        let io = |e| GdpError::io(&self.path, e);
        self.file.seek(SeekFrom::End(0)).map_err(io)?;
        self.file.write_all(&bytes).map_err(io)?;
        self.file.seek(SeekFrom::Start(0)).map_err(io)?;
        self.file
            .write_all(&header(self.frames + 1, self.num_vertices))
            .map_err(io)?;
        self.frames += 1;
        Ok(())
    }

    /// Flushes the file to disk.
    pub fn finish(self) -> Result<usize> {
        self.file
            .sync_all()
            .map_err(|e| GdpError::io(&self.path, e))?;
        Ok(self.frames)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ndarray_npy::ReadNpyExt;

    #[test]
    fn every_prefix_is_a_valid_array_of_the_frames_so_far() {
        let dir = crate::testing::Scratch::new("rec");
        let path = dir.join("rec.npy");
        let mut rec = NpyRecorder::create(&path, 2).unwrap_or_else(|e| panic!("{e}"));
        let read = |p: &Path| {
            ndarray::Array3::<f32>::read_npy(File::open(p).unwrap_or_else(|e| panic!("{e}")))
                .unwrap_or_else(|e| panic!("{e}"))
        };
        assert_eq!(read(&path).dim(), (0, 2, 3));
        for t in 0..3 {
            let v = t as f32;
            rec.push(&[[v, 1.0, 2.0], [3.0, 4.0, v]])
                .unwrap_or_else(|e| panic!("{e}"));
            let a = read(&path);
            assert_eq!(a.dim(), (t + 1, 2, 3));
            assert_eq!(a[[t, 0, 0]], v);
            assert_eq!(a[[t, 1, 2]], v);
        }
        assert!(rec.push(&[[0.0; 3]]).is_err(), "a frame of another size");
        assert_eq!(rec.finish().ok(), Some(3));
        assert_eq!(header(usize::MAX, usize::MAX).len(), HEADER_BYTES);
    }
}

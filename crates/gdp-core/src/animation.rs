//! `Animation`: T frames of N vertex positions at a frame rate, and its exports (OBJ sequence, `.npy`).

use std::io::Write;
use std::path::Path;

use ndarray::{Array2, Array3, ArrayView2};
use ndarray_npy::WriteNpyExt;

use crate::atomic::write_atomically;
use crate::error::{GdpError, Result};
use crate::mesh::Template;

#[derive(Debug, Clone, PartialEq)]
pub struct Animation {
    /// `[T, N, 3]` positions.
    pub frames: Array3<f32>,
    pub fps: f32,
    /// Shared by every frame (the template's).
    pub triangles: Vec<[u32; 3]>,
}

impl Animation {
    /// `template + displacements`, displacements `[T, 3N]` vertex-major.
    pub fn from_displacements(
        template: &Template,
        displacements: Array2<f32>,
        fps: f32,
    ) -> Result<Self> {
        let n = template.num_vertices();
        let t = displacements.nrows();
        if displacements.ncols() != 3 * n {
            return Err(GdpError::VertexCount {
                path: template.path.clone(),
                expected: displacements.ncols() / 3,
                got: n,
            });
        }
        let positions: Vec<f32> = displacements
            .outer_iter()
            .flat_map(|d| template.displaced(d))
            .flatten()
            .collect();
        // Any layout of `displacements` works: its rows are read one by one, 3N values each.
        let frames = Array3::from_shape_vec((t, n, 3), positions).expect("T·N·3 values made above");
        Ok(Self {
            frames,
            fps,
            triangles: template.triangles.clone(),
        })
    }

    pub fn num_frames(&self) -> usize {
        self.frames.dim().0
    }

    pub fn num_vertices(&self) -> usize {
        self.frames.dim().1
    }

    pub fn duration_secs(&self) -> f64 {
        self.num_frames() as f64 / self.fps as f64
    }

    /// The frame shown at `time_secs` (clamped to the clip): `[N, 3]`.
    pub fn frame_at(&self, time_secs: f64) -> ArrayView2<'_, f32> {
        let last = self.num_frames().saturating_sub(1);
        let index = ((time_secs.max(0.0) * self.fps as f64).floor() as usize).min(last);
        self.frames.index_axis(ndarray::Axis(0), index)
    }

    /// Writes `[T, N, 3]` float32 to a `.npy` file numpy reads directly.
    pub fn write_npy(&self, path: &Path) -> Result<()> {
        write_atomically(path, |w| {
            self.frames.write_npy(w).map_err(std::io::Error::other)
        })
    }

    /// Writes `frame_00000.obj`, `frame_00001.obj`, … into `dir` (created if needed), every file with
    /// the same faces. Returns the number of files.
    pub fn write_obj_sequence(&self, dir: &Path) -> Result<usize> {
        std::fs::create_dir_all(dir).map_err(|e| GdpError::io(dir, e))?;
        let faces: String = self
            .triangles
            .iter()
            .map(|[a, b, c]| format!("f {} {} {}\n", a + 1, b + 1, c + 1))
            .collect();
        for (i, frame) in self.frames.outer_iter().enumerate() {
            let path = dir.join(format!("frame_{i:05}.obj"));
            write_atomically(&path, |w| {
                writeln!(w, "# GDPnet frame {i} at {} fps", self.fps)?;
                for v in frame.outer_iter() {
                    writeln!(w, "v {} {} {}", v[0], v[1], v[2])?;
                }
                w.write_all(faces.as_bytes())
            })?;
        }
        // A longer sequence written here before must not leave its last frames behind.
        crate::atomic::remove_stale_frames(dir, "frame_", "obj", self.num_frames())?;
        Ok(self.num_frames())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tri() -> Template {
        Template::new(
            vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
            vec![[0, 1, 2]],
            "tri",
        )
        .unwrap()
    }

    #[test]
    fn displacements_add_to_the_template_and_export_round_trips() {
        let d = Array2::from_shape_fn((2, 9), |(t, k)| (t * 10 + k) as f32);
        let a = Animation::from_displacements(&tri(), d, 60.0).unwrap();
        assert_eq!(a.frames[[1, 1, 0]], 1.0 + 13.0);
        assert_eq!(a.frame_at(1.0 / 60.0 + 1e-6)[[2, 1]], 1.0 + 17.0);
        let scratch = crate::testing::Scratch::new("anim");
        let dir = scratch.join("frames"); // write_obj_sequence makes the folder
        assert_eq!(a.write_obj_sequence(&dir).unwrap(), 2);
        let back = Template::load(dir.join("frame_00001.obj")).unwrap();
        assert_eq!(back.vertices[1], [14.0, 14.0, 15.0]);
        assert_eq!(back.triangles, vec![[0, 1, 2]]);
        let npy = dir.join("a.npy");
        a.write_npy(&npy).unwrap();
        let read: Array3<f32> = ndarray_npy::read_npy(&npy).unwrap();
        assert_eq!(read, a.frames);
    }

    #[test]
    fn displacements_in_any_memory_layout_give_the_same_frames() {
        let d = Array2::from_shape_fn((2, 9), |(t, k)| (t * 10 + k) as f32);
        let column_major = d.t().as_standard_layout().into_owned().reversed_axes();
        assert!(!column_major.is_standard_layout() && column_major == d);
        let a = Animation::from_displacements(&tri(), d, 60.0).unwrap();
        let b = Animation::from_displacements(&tri(), column_major, 60.0).unwrap();
        assert_eq!(a.frames, b.frames);
    }

    #[test]
    fn mismatched_displacements_are_rejected() {
        let e = Animation::from_displacements(&tri(), Array2::zeros((2, 12)), 60.0)
            .unwrap_err()
            .to_string();
        assert!(e.contains("3 vertices") && e.contains("animates 4"), "{e}");
    }
}

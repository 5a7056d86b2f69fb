//! `Template`: the neutral mesh a model animates (vertices `[N, 3]` and triangles), from OBJ or PLY.

use std::path::{Path, PathBuf};

use ndarray::ArrayView1;

use crate::error::{GdpError, Result};

use super::{normals::vertex_normals, obj, ply};

#[derive(Debug, Clone, PartialEq)]
pub struct Template {
    /// `[N]` positions, in the units of the model's training data (mm for our corpora).
    pub vertices: Vec<[f32; 3]>,
    /// Counter-clockwise triangles indexing `vertices`.
    pub triangles: Vec<[u32; 3]>,
    /// The file it came from (empty for in-memory templates).
    pub path: PathBuf,
}

impl Template {
    /// Loads `.obj` or `.ply` (ASCII or binary little-endian), chosen by extension.
    pub fn load(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let bytes = std::fs::read(path).map_err(|e| GdpError::io(path, e))?;
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        let (vertices, triangles) = match ext.as_deref() {
            Some("obj") => {
                let text = std::str::from_utf8(&bytes).map_err(|_| GdpError::Mesh {
                    path: path.into(),
                    msg: "OBJ is not UTF-8 text".into(),
                })?;
                obj::parse(path, text)?
            }
            Some("ply") => ply::parse(path, &bytes)?,
            _ => {
                return Err(GdpError::Mesh {
                    path: path.into(),
                    msg: "unknown mesh format; use .obj or .ply".into(),
                })
            }
        };
        Self::new(vertices, triangles, path)
    }

    /// Validates an in-memory mesh: at least one vertex, triangles in range.
    pub fn new(
        vertices: Vec<[f32; 3]>,
        triangles: Vec<[u32; 3]>,
        path: impl Into<PathBuf>,
    ) -> Result<Self> {
        let path = path.into();
        if vertices.is_empty() {
            return Err(GdpError::Mesh {
                path,
                msg: "no vertices".into(),
            });
        }
        if let Some(bad) = triangles
            .iter()
            .flatten()
            .find(|&&i| i as usize >= vertices.len())
        {
            return Err(GdpError::Mesh {
                path,
                msg: format!(
                    "triangle refers to vertex {bad}, there are {}",
                    vertices.len()
                ),
            });
        }
        Ok(Self {
            vertices,
            triangles,
            path,
        })
    }

    pub fn num_vertices(&self) -> usize {
        self.vertices.len()
    }

    /// The vertices moved by one frame's displacements `[3N]` (x, y, z of each vertex in turn);
    /// `displacement` must hold 3N values.
    pub fn displaced(&self, displacement: ArrayView1<f32>) -> Vec<[f32; 3]> {
        debug_assert_eq!(displacement.len(), 3 * self.num_vertices());
        self.vertices
            .iter()
            .enumerate()
            .map(|(v, p)| {
                [
                    p[0] + displacement[3 * v],
                    p[1] + displacement[3 * v + 1],
                    p[2] + displacement[3 * v + 2],
                ]
            })
            .collect()
    }

    /// Unit vertex normals of the neutral mesh.
    pub fn normals(&self) -> Vec<[f32; 3]> {
        vertex_normals(&self.vertices, &self.triangles)
    }

    /// A clear error when the template cannot be animated by a model with `expected` vertices.
    pub fn check_vertex_count(&self, expected: usize) -> Result<()> {
        if self.num_vertices() != expected {
            return Err(GdpError::VertexCount {
                path: self.path.clone(),
                expected,
                got: self.num_vertices(),
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::Scratch;

    fn write(dir: &Path, name: &str, bytes: &[u8]) -> PathBuf {
        let p = dir.join(name);
        std::fs::write(&p, bytes).unwrap();
        p
    }

    #[test]
    fn obj_keeps_vertex_order_and_triangulates_quads() {
        let dir = Scratch::new("template");
        let p = write(
            &dir,
            "quad.obj",
            b"# q\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nf 4/1 3/1 2/1 1/1\n",
        );
        let t = Template::load(&p).unwrap();
        assert_eq!(t.vertices[1], [1.0, 0.0, 0.0]);
        assert_eq!(t.triangles, vec![[3, 2, 1], [3, 1, 0]]);
    }

    #[test]
    fn ascii_and_binary_ply_agree() {
        let ascii = b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nproperty uchar red\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0 255\n1 0 0 0\n0 1 0 9\n3 0 1 2\n";
        let mut bin = b"ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nproperty uchar red\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n".to_vec();
        for v in [[0f32, 0., 0.], [1., 0., 0.], [0., 1., 0.]] {
            for c in v {
                bin.extend(c.to_le_bytes());
            }
            bin.push(7);
        }
        bin.push(3);
        for i in [0i32, 1, 2] {
            bin.extend(i.to_le_bytes());
        }
        let dir = Scratch::new("template");
        let a = Template::load(write(&dir, "a.ply", ascii)).unwrap();
        let b = Template::load(write(&dir, "b.ply", &bin)).unwrap();
        assert_eq!(a.vertices, b.vertices);
        assert_eq!(a.triangles, vec![[0, 1, 2]]);
        assert_eq!(b.triangles, vec![[0, 1, 2]]);
    }

    #[test]
    fn malformed_meshes_give_errors_naming_the_problem() {
        let dir = Scratch::new("template");
        let err = |name: &str, bytes: &[u8]| {
            Template::load(write(&dir, name, bytes))
                .unwrap_err()
                .to_string()
        };
        assert!(err("bad.obj", b"v 0 0 0\nf 1 2 3\n")
            .contains("line 2: face index 2 refers to no vertex"));
        assert!(err("nan.obj", b"v 0 x 0\n").contains("`x` is not a number"));
        assert!(err("empty.obj", b"").contains("no vertices"));
        assert!(err("short.ply", b"ply\nformat binary_little_endian 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\nend_header\n\x00\x00").contains("vertex 0: the file ends early"));
        assert!(err(
            "big.ply",
            b"ply\nformat binary_big_endian 1.0\nend_header\n"
        )
        .contains("not supported"));
        assert!(err("m.stl", b"solid").contains("unknown mesh format"));
        let missing = Template::load("/nonexistent/face.obj")
            .unwrap_err()
            .to_string();
        assert!(missing.contains("/nonexistent/face.obj"));
    }

    #[test]
    fn flame_sample_loads_with_its_topology() {
        let p = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../../shared/data/flame/FLAME_sample.ply");
        if !p.exists() {
            return crate::testing::not_run(
                "the FLAME topology fixture",
                &format!(
                    "{} is absent (../shared is not beside the checkout)",
                    p.display()
                ),
            );
        }
        let t = Template::load(&p).unwrap();
        assert_eq!(t.num_vertices(), 5023);
        assert_eq!(t.triangles.len(), 9976);
        let e = t.check_vertex_count(468).unwrap_err().to_string();
        assert!(
            e.contains("5023 vertices") && e.contains("animates 468"),
            "{e}"
        );
        assert!(t
            .normals()
            .iter()
            .all(|n| ((n[0] * n[0] + n[1] * n[1] + n[2] * n[2]) - 1.0).abs() < 1e-4));
    }
}

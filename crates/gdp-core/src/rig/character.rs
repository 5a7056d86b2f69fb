//! A user's character: every mesh node of a glTF scene in world space, and which source curve drives
//! each of its morph targets (the retargeting rule of [`super::TargetMatch`]), posed per frame.

use std::path::{Path, PathBuf};

use super::{GltfFile, MeshGeometry, TargetMatch};
use crate::error::Result;

/// One mesh node: its geometry moved into world space, and per target the source column driving it.
#[derive(Debug, Clone)]
pub struct CharacterPart {
    pub node: usize,
    pub geometry: MeshGeometry,
    pub drives: Vec<Option<usize>>,
}

#[derive(Debug, Clone)]
pub struct Character {
    pub parts: Vec<CharacterPart>,
    /// Source shapes the character cannot show.
    pub missing: Vec<String>,
    pub path: PathBuf,
}

fn transform_point(m: &[[f32; 4]; 4], p: [f32; 3], w: f32) -> [f32; 3] {
    // Column-major, as glTF stores it: m[column][row].
    let mut out = [0.0; 3];
    for (r, o) in out.iter_mut().enumerate() {
        *o = m[0][r] * p[0] + m[1][r] * p[1] + m[2][r] * p[2] + m[3][r] * w;
    }
    out
}

fn multiply(a: &[[f32; 4]; 4], b: &[[f32; 4]; 4]) -> [[f32; 4]; 4] {
    let mut out = [[0.0; 4]; 4];
    for c in 0..4 {
        for r in 0..4 {
            out[c][r] = (0..4).map(|k| a[k][r] * b[c][k]).sum();
        }
    }
    out
}

impl Character {
    /// Loads `path`'s default scene (else its first) and matches its targets to `source_names`.
    pub fn load(path: &Path, source_names: &[String]) -> Result<Self> {
        let plan = TargetMatch::new(path, source_names)?;
        let file = GltfFile::read(path)?;
        let scene = file
            .document
            .default_scene()
            .or_else(|| file.document.scenes().next());
        let mut stack: Vec<(gltf::Node, [[f32; 4]; 4])> = match &scene {
            Some(s) => s
                .nodes()
                .map(|n| {
                    (
                        n,
                        [
                            [1.0, 0.0, 0.0, 0.0],
                            [0.0, 1.0, 0.0, 0.0],
                            [0.0, 0.0, 1.0, 0.0],
                            [0.0, 0.0, 0.0, 1.0],
                        ],
                    )
                })
                .collect(),
            None => Vec::new(),
        };
        let mut parts = Vec::new();
        while let Some((node, parent)) = stack.pop() {
            let world = multiply(&parent, &node.transform().matrix());
            if let Some(mesh) = node.mesh() {
                let mut geometry = file.mesh_geometry(&mesh)?;
                geometry
                    .positions
                    .iter_mut()
                    .for_each(|p| *p = transform_point(&world, *p, 1.0));
                geometry
                    .targets
                    .iter_mut()
                    .flat_map(|t| t.deltas.iter_mut())
                    .for_each(|d| *d = transform_point(&world, *d, 0.0));
                let drives = plan
                    .nodes
                    .iter()
                    .find(|(n, _, _)| *n == node.index())
                    .map(|(_, _, d)| d.clone())
                    .unwrap_or_default();
                parts.push(CharacterPart {
                    node: node.index(),
                    geometry,
                    drives,
                });
            }
            stack.extend(node.children().map(|c| (c, world)));
        }
        parts.sort_by_key(|p| p.node);
        Ok(Self {
            parts,
            missing: plan.missing,
            path: path.to_path_buf(),
        })
    }

    pub fn num_vertices(&self) -> usize {
        self.parts.iter().map(|p| p.geometry.positions.len()).sum()
    }

    /// Every part's triangles, indexing the parts' vertices concatenated in order.
    pub fn triangles(&self) -> Vec<[u32; 3]> {
        let mut offset = 0u32;
        let mut out = Vec::new();
        for part in &self.parts {
            out.extend(
                part.geometry
                    .triangles
                    .iter()
                    .map(|t| [t[0] + offset, t[1] + offset, t[2] + offset]),
            );
            offset += part.geometry.positions.len() as u32;
        }
        out
    }

    /// World positions of every vertex (parts concatenated) for the source's weights `[K]`.
    pub fn pose(&self, source_weights: &[f32]) -> Vec<[f32; 3]> {
        let mut out = Vec::with_capacity(self.num_vertices());
        for part in &self.parts {
            let start = out.len();
            out.extend_from_slice(&part.geometry.positions);
            for (target, drive) in part.geometry.targets.iter().zip(&part.drives) {
                let Some(w) = drive
                    .and_then(|s| source_weights.get(s).copied())
                    .filter(|w| *w != 0.0)
                else {
                    continue;
                };
                for (p, d) in out[start..].iter_mut().zip(&target.deltas) {
                    p[0] += w * d[0];
                    p[1] += w * d[1];
                    p[2] += w * d[2];
                }
            }
        }
        out
    }
}

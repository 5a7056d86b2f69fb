//! Rigs: a neutral mesh plus named morph targets (blendshapes), read from glTF, the solver that turns
//! a per-vertex animation into their weights, and ARKit's naming.

pub mod arkit;
pub mod character;
pub mod gltf_file;
pub mod solver;
pub mod target_match;

use std::path::{Path, PathBuf};

pub use character::{Character, CharacterPart};
pub use gltf_file::{GltfFile, MeshGeometry, MorphTarget};
pub use solver::{BlendshapeSolver, SolvedWeights, SolverConfig};
pub use target_match::TargetMatch;

use crate::error::{GdpError, Result};
use crate::mesh::Template;

/// glTF's unit is the metre; the model's corpora are in millimetres.
pub const MILLIMETRES_PER_METRE: f32 = 1000.0;

/// A neutral mesh and its morph targets: `mesh(w) = neutral + Σ_k w_k · targets[k].deltas`.
#[derive(Debug, Clone, PartialEq)]
pub struct Rig {
    /// The mesh's name in its file.
    pub name: String,
    /// `[N]` positions.
    pub neutral: Vec<[f32; 3]>,
    pub triangles: Vec<[u32; 3]>,
    /// `[K]` targets, each with `[N]` deltas.
    pub targets: Vec<MorphTarget>,
    pub path: PathBuf,
}

impl Rig {
    /// The mesh with the most morph targets in a `.glb`/`.gltf` file, in the file's units (metres).
    pub fn load(path: impl AsRef<Path>) -> Result<Self> {
        let file = GltfFile::read(path.as_ref())?;
        let mut best: Option<MeshGeometry> = None;
        for mesh in file.document.meshes() {
            let g = file.mesh_geometry(&mesh)?;
            if best
                .as_ref()
                .is_none_or(|b| g.targets.len() > b.targets.len())
            {
                best = Some(g);
            }
        }
        let g = best.ok_or_else(|| gltf_file::gltf_error(path.as_ref(), "no mesh"))?;
        let rig = Self {
            name: g.name,
            neutral: g.positions,
            triangles: g.triangles,
            targets: g.targets,
            path: file.path,
        };
        if rig.targets.is_empty() {
            return Err(GdpError::Gltf {
                path: rig.path,
                msg: "no mesh has morph targets; a rig needs at least one".into(),
            });
        }
        Ok(rig)
    }

    pub fn num_vertices(&self) -> usize {
        self.neutral.len()
    }

    pub fn names(&self) -> Vec<&str> {
        self.targets.iter().map(|t| t.name.as_str()).collect()
    }

    /// The same rig with every position and delta multiplied by `factor` (e.g. metres → mm).
    pub fn scaled(mut self, factor: f32) -> Self {
        let scale = |v: &mut [f32; 3]| v.iter_mut().for_each(|c| *c *= factor);
        self.neutral.iter_mut().for_each(scale);
        self.targets
            .iter_mut()
            .flat_map(|t| t.deltas.iter_mut())
            .for_each(scale);
        self
    }

    /// The rig in millimetres, the units of the model's templates (glTF files are in metres).
    pub fn in_millimetres(self) -> Self {
        self.scaled(MILLIMETRES_PER_METRE)
    }

    /// `[N]` positions for weights `[K]`.
    pub fn pose(&self, weights: &[f32]) -> Vec<[f32; 3]> {
        let mut out = self.neutral.clone();
        for (target, &w) in self.targets.iter().zip(weights) {
            if w != 0.0 {
                for (v, d) in out.iter_mut().zip(&target.deltas) {
                    v[0] += w * d[0];
                    v[1] += w * d[1];
                    v[2] += w * d[2];
                }
            }
        }
        out
    }

    /// The neutral as a template the model can animate.
    pub fn template(&self) -> Result<Template> {
        Template::new(self.neutral.clone(), self.triangles.clone(), &self.path)
    }

    /// Whether `template` is this rig's neutral (same vertex count, every vertex within `tolerance`).
    pub fn fits(&self, template: &Template, tolerance: f32) -> bool {
        template.num_vertices() == self.num_vertices()
            && template
                .vertices
                .iter()
                .zip(&self.neutral)
                .all(|(a, b)| (0..3).all(|c| (a[c] - b[c]).abs() <= tolerance))
    }
}

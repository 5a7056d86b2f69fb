//! Which of a character's morph targets each source shape drives: a character target takes the
//! curve of the source shape with the same ARKit name (any spelling, see [`super::arkit`]); a
//! one-sided target whose ARKit shape is two-sided-in-one (ICT-FaceKit's `browInnerUp_L`,
//! `cheekPuff_R`) takes that shape's curve. Used to pose a character ([`super::Character`]) and to
//! write its animation (`crate::export::RetargetPlan`).

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use ndarray::Array2;

use super::arkit::{arkit_name, name_key};
use super::{GltfFile, SolvedWeights};
use crate::error::{GdpError, Result};

/// Which source curve drives each target of each animated node.
#[derive(Debug, Clone, PartialEq)]
pub struct TargetMatch {
    pub character: PathBuf,
    /// `(node index, mesh name, per target: the source column driving it)`.
    pub nodes: Vec<(usize, String, Vec<Option<usize>>)>,
    /// Source shapes no character target takes: the character cannot show them.
    pub missing: Vec<String>,
}

/// The source column `target` takes, if any.
fn source_for(target: &str, source_keys: &[String]) -> Option<usize> {
    let find = |key: &str| source_keys.iter().position(|s| s == key);
    if let Some(a) = arkit_name(target) {
        return find(&name_key(a));
    }
    let key = name_key(target);
    let unsided = key
        .strip_suffix("left")
        .or_else(|| key.strip_suffix("right"))?;
    arkit_name(unsided).and_then(|a| find(&name_key(a)))
}

impl TargetMatch {
    /// Matches the morph targets of every mesh node in `character` to `source_names`.
    pub fn new(character: &Path, source_names: &[String]) -> Result<Self> {
        let file = GltfFile::read(character)?;
        let source_keys: Vec<String> = source_names
            .iter()
            .map(|n| arkit_name(n).map_or_else(|| name_key(n), name_key))
            .collect();
        let mut nodes = Vec::new();
        let mut used = BTreeSet::new();
        for node in file.document.nodes() {
            let Some(mesh) = node.mesh() else { continue };
            let names = super::gltf_file::target_names(&mesh);
            let count = mesh
                .primitives()
                .next()
                .map_or(0, |p| p.morph_targets().len());
            if count == 0 {
                continue;
            }
            let drives: Vec<Option<usize>> = (0..count)
                .map(|i| names.get(i).and_then(|n| source_for(n, &source_keys)))
                .collect();
            used.extend(drives.iter().flatten().copied());
            nodes.push((
                node.index(),
                mesh.name().unwrap_or("mesh").to_string(),
                drives,
            ));
        }
        if !nodes.iter().any(|(_, _, d)| d.iter().any(Option::is_some)) {
            return Err(GdpError::Gltf {
                path: character.to_path_buf(),
                msg: format!("no morph target with an ARKit name (e.g. jawOpen, eyeBlinkLeft, eyeBlink_L); the model drives {}", source_names.join(", ")),
            });
        }
        let missing = source_names
            .iter()
            .enumerate()
            .filter(|(i, _)| !used.contains(i))
            .map(|(_, n)| n.clone())
            .collect();
        Ok(Self {
            character: character.to_path_buf(),
            nodes,
            missing,
        })
    }

    /// Per animated node, `[T, K_node]` weights from the source's `[T, K]`.
    pub fn node_weights(&self, solved: &SolvedWeights) -> Vec<(usize, Array2<f32>)> {
        let t = solved.weights.nrows();
        self.nodes
            .iter()
            .map(|(node, _, drives)| {
                let w = Array2::from_shape_fn((t, drives.len()), |(f, k)| {
                    drives[k].map_or(0.0, |s| solved.weights[[f, s]])
                });
                (*node, w)
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn targets_find_their_source_in_any_spelling() {
        let sources: Vec<String> = ["jawOpen", "mouthPress_L", "browInnerUp"]
            .iter()
            .map(|s| name_key(s))
            .collect();
        assert_eq!(source_for("blendShape1.JawOpen", &sources), Some(0));
        assert_eq!(source_for("mouthPressLeft", &sources), Some(1));
        assert_eq!(
            source_for("browInnerUp_R", &sources),
            Some(2),
            "a side of a two-sided-in-one shape"
        );
        assert_eq!(source_for("mouthPressRight", &sources), None);
        assert_eq!(source_for("Key 1", &sources), None);
    }
}

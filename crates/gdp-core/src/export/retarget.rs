//! Retargeting: a user's glTF character whose meshes have ARKit-named morph targets, of any topology,
//! gets the solved animation as a new glTF animation; everything else in the file stays as it was.
//!
//! The network animates its own face; the solve turns that into ARKit weights, and weights carry
//! across topologies by name ([`crate::rig::TargetMatch`] matches them).

use std::path::Path;
use std::sync::OnceLock;

use super::glb_builder::GlbBuilder;
use super::motion_glb::add_head_and_eyes;
use super::rig_glb::add_weights_animation;
use crate::atomic::write_atomically;
use crate::error::Result;
use crate::motion::MotionFrame;
use crate::rig::{GltfFile, SolvedWeights, TargetMatch};

/// A character's target match and the writing of its animation.
#[derive(Debug, Clone)]
pub struct RetargetPlan {
    pub targets: TargetMatch,
    /// The character's document, read at the first write and reused by later ones (many clips).
    document: OnceLock<GlbBuilder>,
}

impl RetargetPlan {
    /// Matches the morph targets of every mesh node in `character` to `source_names`.
    pub fn new(character: &Path, source_names: &[String]) -> Result<Self> {
        Ok(Self {
            targets: TargetMatch::new(character, source_names)?,
            document: OnceLock::new(),
        })
    }

    /// The character with the animation "speech" added, as one `.glb` at `out`; with `motion` (a
    /// frame per solved frame, or empty for none), its head and eyes turn too
    /// ([`super::motion_glb`]). Returns what the motion drove and did not, in words.
    pub fn write_glb(
        &self,
        solved: &SolvedWeights,
        motion: &[MotionFrame],
        out: &Path,
    ) -> Result<Vec<String>> {
        let mut builder = match self.document.get() {
            Some(document) => document.clone(),
            None => {
                let document = GlbBuilder::from_file(&self.targets.character)?;
                self.document.get_or_init(|| document).clone()
            }
        };
        let animation = add_weights_animation(
            &mut builder,
            "speech",
            solved.fps,
            &self.targets.node_weights(solved),
        )?;
        let notes = if motion.is_empty() {
            Vec::new()
        } else {
            let file = GltfFile::read(&self.targets.character)?;
            add_head_and_eyes(&mut builder, &file, animation, solved.fps, motion)?
        };
        let bytes = builder.to_bytes()?;
        write_atomically(out, |w| std::io::Write::write_all(w, &bytes))?;
        Ok(notes)
    }
}

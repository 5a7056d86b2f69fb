//! The layer put on a mesh: the rig's eye and brow shapes (eyeBlink, eyeLook, browInnerUp,
//! browOuterUp, where the rig has them) added to each frame, then the whole face turned by the
//! head rotation about a neck pivot. Both leave the mouth's shape alone: the shapes move no lip
//! vertex of a rig whose eye and brow targets are local (checked for the shipped face), and a rigid
//! rotation keeps every distance, so lip gaps and lip-sync scores are the same with the layer on.

use glam::{EulerRot, Mat3, Vec3};

use super::arkit::curves;
use super::MotionFrame;
use crate::animation::Animation;
use crate::rig::arkit::arkit_name;
use crate::rig::{MorphTarget, Rig};

/// The head's rotation as a matrix (yaw about +y, then pitch about +x, then roll about +z; pitch > 0
/// moves the chin down, toward −y, for a face looking along +z).
pub fn head_rotation(f: &MotionFrame) -> Mat3 {
    let [yaw, pitch, roll] = f.head;
    Mat3::from_euler(EulerRot::YXZ, yaw, pitch, -roll)
}

/// Where a head turns about, for a face mesh with y up and z toward the viewer: below the face's
/// centre by 0.8 of its height and behind it by its depth (about the top of the neck).
pub fn neck_pivot(vertices: impl Iterator<Item = [f32; 3]>) -> Vec3 {
    let (mut lo, mut hi) = (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN));
    for v in vertices {
        let v = Vec3::from(v);
        lo = lo.min(v);
        hi = hi.max(v);
    }
    let size = hi - lo;
    let centre = (lo + hi) / 2.0;
    Vec3::new(centre.x, centre.y - 0.8 * size.y, centre.z - size.z)
}

/// Puts motion frames on one mesh's frames: the rig's shapes the layer drives, then the head's
/// rotation about the neck pivot of the rest face.
#[derive(Debug, Clone)]
pub struct MotionApplier {
    /// (curve index in [`curves`], the rig target's deltas).
    shapes: Vec<(usize, Vec<[f32; 3]>)>,
    pivot: Vec3,
}

impl MotionApplier {
    /// For meshes like `rest` (its vertices); `rig` (same vertices; else ignored) gives the shapes.
    pub fn new(rest: &[[f32; 3]], rig: Option<&Rig>) -> Self {
        let targets = rig
            .filter(|r| r.num_vertices() == rest.len())
            .map_or(&[][..], |r| &r.targets);
        Self::with_targets(rest, targets)
    }

    /// As [`MotionApplier::new`], the shapes from `targets` (each `rest.len()` deltas).
    pub fn with_targets(rest: &[[f32; 3]], targets: &[MorphTarget]) -> Self {
        let shapes = targets
            .iter()
            .filter(|t| t.deltas.len() == rest.len())
            .filter_map(|t| {
                let name = arkit_name(&t.name)?;
                let k = curves(&MotionFrame::default())
                    .iter()
                    .position(|(c, _)| *c == name)?;
                Some((k, t.deltas.clone()))
            })
            .collect();
        Self {
            shapes,
            pivot: neck_pivot(rest.iter().copied()),
        }
    }

    /// Moves `vertices` `[N, 3]` by `m`: its shapes, then the head's turn.
    pub fn apply(&self, mut vertices: ndarray::ArrayViewMut2<f32>, m: &MotionFrame) {
        self.add_shapes(vertices.view_mut(), m);
        self.turn_head(vertices, m);
    }

    /// The rig's eye and brow shapes at `m`'s weights, added to `vertices` `[N, 3]`.
    pub fn add_shapes(&self, mut vertices: ndarray::ArrayViewMut2<f32>, m: &MotionFrame) {
        let weights = curves(m);
        for (k, deltas) in &self.shapes {
            let w = weights[*k].1;
            if w != 0.0 {
                for (mut v, d) in vertices.outer_iter_mut().zip(deltas) {
                    v[0] += w * d[0];
                    v[1] += w * d[1];
                    v[2] += w * d[2];
                }
            }
        }
    }

    /// `vertices` `[N, 3]` (any points in the face's space) turned by `m`'s head rotation.
    pub fn turn_head(&self, mut vertices: ndarray::ArrayViewMut2<f32>, m: &MotionFrame) {
        let r = head_rotation(m);
        if r != Mat3::IDENTITY {
            for mut v in vertices.outer_iter_mut() {
                let p = r * (Vec3::new(v[0], v[1], v[2]) - self.pivot) + self.pivot;
                v[0] = p.x;
                v[1] = p.y;
                v[2] = p.z;
            }
        }
    }
}

/// `animation` of the face `rest` with `motion` (a frame per animation frame; frames past its end
/// are left) put on it, the shapes from `rig` (same vertices as the animation; `None`: none).
pub fn apply_to_animation(
    animation: &mut Animation,
    rest: &[[f32; 3]],
    motion: &[MotionFrame],
    rig: Option<&Rig>,
) {
    let applier = MotionApplier::new(rest, rig);
    for (frame, m) in animation.frames.outer_iter_mut().zip(motion) {
        applier.apply(frame, m);
    }
}

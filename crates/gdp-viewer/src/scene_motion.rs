//! The motion layer on a drawn scene: the face part's eye and brow shapes (the default face, whose
//! vertices are the network's), eye meshes turned about their centres by the gaze, and every point
//! turned by the head about the neck of the face (or of the whole character).

use std::ops::Range;

use gdp_core::motion::apply::MotionApplier;
use gdp_core::motion::MotionFrame;
use gdp_core::rig::Character;
use glam::{EulerRot, Quat, Vec3};

pub struct SceneMotion {
    /// The default face's vertex range and its shapes.
    face: Option<(Range<usize>, MotionApplier)>,
    /// Eye meshes: their vertex ranges and centres at rest.
    eyes: Vec<(Range<usize>, Vec3)>,
    /// The head's turn about the neck.
    head: MotionApplier,
}

/// Whether a mesh name is an eye's (`eye_L`, `LeftEye`, `eyeRight`, …).
fn is_eye(name: &str) -> bool {
    let k: String = name
        .chars()
        .filter(char::is_ascii_alphanumeric)
        .map(|c| c.to_ascii_lowercase())
        .collect();
    matches!(
        k.as_str(),
        "eyel" | "eyer" | "lefteye" | "righteye" | "eyeleft" | "eyeright"
    )
}

impl SceneMotion {
    /// For `character` at rest; `face_part` is the part that is the model's face, if any.
    pub fn new(character: &Character, face_part: Option<usize>) -> Self {
        let mut start = 0;
        let (mut face, mut eyes) = (None, Vec::new());
        let mut everything = Vec::new();
        for (i, part) in character.parts.iter().enumerate() {
            let p = &part.geometry.positions;
            let range = start..start + p.len();
            if Some(i) == face_part {
                face = Some((
                    range.clone(),
                    MotionApplier::with_targets(p, &part.geometry.targets),
                ));
            } else if is_eye(&part.geometry.name) && !p.is_empty() {
                let centre = p.iter().fold(Vec3::ZERO, |a, &v| a + Vec3::from(v)) / p.len() as f32;
                eyes.push((range.clone(), centre));
            }
            everything.extend_from_slice(p);
            start = range.end;
        }
        let neck_of = match (&face, face_part) {
            (Some(_), Some(i)) => character.parts[i].geometry.positions.clone(),
            _ => everything,
        };
        Self {
            face,
            eyes,
            head: MotionApplier::with_targets(&neck_of, &[]),
        }
    }

    /// Moves the scene's `points` by `m`.
    pub fn apply(&self, points: &mut [[f32; 3]], m: &MotionFrame) {
        if let Some((range, shapes)) = &self.face {
            if let Some(face) = points.get_mut(range.clone()) {
                let n = face.len();
                if let Ok(view) =
                    ndarray::ArrayViewMut2::from_shape((n, 3), face.as_flattened_mut())
                {
                    shapes.add_shapes(view, m);
                }
            }
        }
        let gaze = Quat::from_euler(EulerRot::YXZ, m.gaze[0], m.gaze[1], 0.0);
        for (range, centre) in &self.eyes {
            for p in points.get_mut(range.clone()).into_iter().flatten() {
                *p = (gaze * (Vec3::from(*p) - *centre) + *centre).to_array();
            }
        }
        let n = points.len();
        if let Ok(view) = ndarray::ArrayViewMut2::from_shape((n, 3), points.as_flattened_mut()) {
            self.head.turn_head(view, m);
        }
    }
}

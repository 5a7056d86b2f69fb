//! What the viewer draws: a glTF scene whose morph targets the speech drives. Each animation the
//! network makes is solved onto the shipped rig, and the weights drive the scene's ARKit-named morph
//! targets (gdp-core's retargeting). Every mesh is drawn with its material's base colour, times its
//! vertex colours and its base-colour texture sampled at each vertex's UV.
//!
//! Two uses: `--character avatar.glb`, the user's character talking instead of the default face;
//! and the default face itself, from the shipped glb with its eyes, teeth and tongue — there the
//! face part shows the network's vertices exactly, not their solve.

use std::borrow::Cow;
use std::path::Path;

use anyhow::{Context, Result};
use gdp_core::rig::{BlendshapeSolver, Character, GltfFile, SolverConfig, MILLIMETRES_PER_METRE};
use gdp_core::shipped::Shipped;
use gdp_core::{Animation, Rig, Template};
use ndarray::Array2;
use std::ops::Range;

use crate::render::geometry::SKIN;
use crate::render::FaceGeometry;
use crate::scene_motion::SceneMotion;
use gdp_core::motion::arkit::override_solved;
use gdp_core::motion::MotionFrame;

pub struct CharacterView {
    /// In mm, like the default face, so the camera and lights see the same scale.
    pub character: Character,
    solver: BlendshapeSolver,
    /// `[T, K]` rig weights of the current animation.
    weights: Array2<f32>,
    /// Per vertex, linear RGB.
    pub colors: Vec<[f32; 3]>,
    pub triangles: Vec<[u32; 3]>,
    /// The part that is the model's own face (the default face), shown as the animation has it.
    face_part: Option<usize>,
    /// The motion layer's frames of the current animation (empty: none), and how they move the scene.
    motion: Vec<MotionFrame>,
    scene_motion: SceneMotion,
}

/// sRGB-encoded 8-bit → linear.
fn linear(c: u8) -> f32 {
    (c as f32 / 255.0).powf(2.2)
}

/// Per-vertex colours of every part: base colour factor × texture at the vertex's UV.
fn vertex_colors(character: &Character) -> Result<Vec<[f32; 3]>> {
    let file = GltfFile::read(&character.path)?;
    let mut colors = Vec::with_capacity(character.num_vertices());
    for part in &character.parts {
        let g = &part.geometry;
        let factor = g.base_color.map_or(SKIN, |c| [c[0], c[1], c[2]]);
        let texture = match (g.base_color_texture, &g.uvs) {
            (Some(index), Some(_)) => {
                let bytes = file.image_bytes(index)?;
                Some(
                    image::load_from_memory(&bytes)
                        .with_context(|| {
                            format!(
                                "{}: image {index} of mesh `{}`",
                                character.path.display(),
                                g.name
                            )
                        })?
                        .to_rgb8(),
                )
            }
            _ => None,
        };
        for i in 0..g.positions.len() {
            let tex = match (&texture, &g.uvs) {
                (Some(img), Some(uvs)) => {
                    let [u, v] = uvs[i];
                    let x = ((u.rem_euclid(1.0)) * (img.width() - 1) as f32).round() as u32;
                    let y = ((v.rem_euclid(1.0)) * (img.height() - 1) as f32).round() as u32;
                    let p = img.get_pixel(x, y);
                    [linear(p[0]), linear(p[1]), linear(p[2])]
                }
                _ => [1.0; 3],
            };
            let vertex = g.colors.as_ref().map_or([1.0; 3], |c| c[i]);
            colors.push([
                factor[0] * tex[0] * vertex[0],
                factor[1] * tex[1] * vertex[1],
                factor[2] * tex[2] * vertex[2],
            ]);
        }
    }
    Ok(colors)
}

impl CharacterView {
    /// The character at `path`, driven through the shipped face's rig.
    pub fn load(path: &Path) -> Result<Self> {
        let rig = Rig::load(Shipped::FaceRig.or_default(None)?)?.in_millimetres();
        let solver = BlendshapeSolver::new(&rig, SolverConfig::default())?;
        let mut character = Character::load(path, solver.names())?;
        if !character.missing.is_empty() {
            eprintln!(
                "warning: {} lacks shapes the model drives, so they will not show: {}",
                path.display(),
                character.missing.join(", ")
            );
        }
        let scale = |p: &mut [f32; 3]| p.iter_mut().for_each(|c| *c *= MILLIMETRES_PER_METRE);
        for part in &mut character.parts {
            part.geometry.positions.iter_mut().for_each(scale);
            part.geometry
                .targets
                .iter_mut()
                .flat_map(|t| t.deltas.iter_mut())
                .for_each(scale);
        }
        let colors = vertex_colors(&character)?;
        let triangles = character.triangles();
        let weights = Array2::zeros((1, solver.names().len()));
        let scene_motion = SceneMotion::new(&character, None);
        Ok(Self {
            character,
            solver,
            weights,
            colors,
            triangles,
            face_part: None,
            motion: Vec::new(),
            scene_motion,
        })
    }

    /// The shipped face with its eyes, teeth and tongue, when `template` is that face (`None` for
    /// other templates, or when the shipped glb is absent).
    pub fn shipped_face(template: &Template) -> Result<Option<Self>> {
        let path = Shipped::FaceRig.path();
        if !path.is_file() {
            return Ok(None);
        }
        let mut view = Self::load(&path)?;
        let face = view.character.parts.iter().position(|p| {
            p.geometry.positions.len() == template.num_vertices()
                && p.geometry
                    .positions
                    .iter()
                    .zip(&template.vertices)
                    .all(|(a, b)| (0..3).all(|c| (a[c] - b[c]).abs() < 0.01))
        });
        Ok(face.map(|i| {
            view.face_part = Some(i);
            view.scene_motion = SceneMotion::new(&view.character, Some(i));
            view
        }))
    }

    /// The vertex range of the face part, if this is the default face.
    pub fn face_range(&self) -> Option<Range<usize>> {
        let i = self.face_part?;
        let start: usize = self.character.parts[..i]
            .iter()
            .map(|p| p.geometry.positions.len())
            .sum();
        Some(start..start + self.character.parts[i].geometry.positions.len())
    }

    /// The triangles whose holes get dark caps: the default face's (mouth, eyes); none of a character's.
    pub fn capped_triangles(&self) -> Vec<[u32; 3]> {
        let Some(range) = self.face_range() else {
            return Vec::new();
        };
        let start = range.start as u32;
        self.character.parts[self.face_part.unwrap_or(0)]
            .geometry
            .triangles
            .iter()
            .map(|t| [t[0] + start, t[1] + start, t[2] + start])
            .collect()
    }

    /// Per-vertex colours, the face part's replaced by `face` when given (the compare colour map);
    /// borrowed, not copied, when nothing is replaced (every frame of a plain view).
    pub fn colors_with(&self, face: Option<Vec<[f32; 3]>>) -> Cow<'_, [[f32; 3]]> {
        match (self.face_range(), face) {
            (Some(range), Some(face)) => {
                let mut colors = self.colors.clone();
                colors[range].copy_from_slice(&face);
                Cow::Owned(colors)
            }
            _ => Cow::Borrowed(&self.colors),
        }
    }

    /// Solves `animation` (the default face's) into the weights the character plays, with the
    /// motion layer's `motion` (a frame per animation frame; empty for none) on top.
    pub fn retarget(&mut self, animation: &Animation, motion: &[MotionFrame]) -> Result<()> {
        let mut solved = self.solver.solve(animation.frames.view(), animation.fps)?;
        override_solved(&mut solved, motion);
        self.weights = solved.weights;
        self.motion = motion.to_vec();
        Ok(())
    }

    pub fn num_vertices(&self) -> usize {
        self.character.num_vertices()
    }

    /// World positions (mm) at frame `t` of `animation` (clamped to it): the default face's part as
    /// the animation has it, every other part posed by the solved weights.
    pub fn frame(&self, t: usize, animation: &Animation) -> Vec<[f32; 3]> {
        let row = self
            .weights
            .row(t.min(self.weights.nrows().saturating_sub(1)));
        let frame = animation.frames.index_axis(
            ndarray::Axis(0),
            t.min(animation.num_frames().saturating_sub(1)),
        );
        let face: Vec<[f32; 3]> = frame.outer_iter().map(|v| [v[0], v[1], v[2]]).collect();
        let motion = self.motion.get(t.min(self.motion.len().saturating_sub(1)));
        self.compose(&face, row.as_slice().unwrap_or(&[]), motion)
    }

    /// World positions (mm) for one frame: the face's vertices (without the motion layer), the rig
    /// weights solved from them, and the motion layer's frame when it is on.
    pub fn compose(
        &self,
        face: &[[f32; 3]],
        weights: &[f32],
        motion: Option<&MotionFrame>,
    ) -> Vec<[f32; 3]> {
        let mut points = self.character.pose(weights);
        if let Some(range) = self.face_range().filter(|r| r.len() == face.len()) {
            points[range].copy_from_slice(face);
        }
        if let Some(m) = motion {
            self.scene_motion.apply(&mut points, m);
        }
        points
    }

    /// The geometry to draw: caps over the default face's holes, none on a character.
    pub fn geometry(&self) -> FaceGeometry {
        FaceGeometry::with_caps_from(
            &self.triangles,
            self.num_vertices(),
            &self.capped_triangles(),
        )
    }

    /// Bounds of the character at rest, for the camera.
    pub fn bounds(&self) -> (glam::Vec3, glam::Vec3) {
        let points = self.character.pose(&[]);
        points.iter().fold(
            (
                glam::Vec3::splat(f32::INFINITY),
                glam::Vec3::splat(f32::NEG_INFINITY),
            ),
            |(lo, hi), p| {
                let p = glam::Vec3::from(*p);
                (lo.min(p), hi.max(p))
            },
        )
    }
}

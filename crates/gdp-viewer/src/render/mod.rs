//! Rendering the animated face: geometry preparation, the orbit camera and the wgpu pipeline.

pub mod camera;
pub mod colormap;
pub mod framing;
pub mod geometry;
pub mod mesh_renderer;

pub use camera::OrbitCamera;
pub use geometry::FaceGeometry;
pub use mesh_renderer::{MeshRenderer, Uniforms};

/// The 3D view's background. The window's render pass clears to it (`eframe::App::clear_color`)
/// instead of egui painting a window-sized rectangle over the clear: one full-screen pass fewer for a
/// software rasteriser.
pub const VIEW_BACKGROUND: eframe::egui::Color32 = eframe::egui::Color32::from_rgb(40, 43, 51);

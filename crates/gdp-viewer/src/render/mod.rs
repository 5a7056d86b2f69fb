//! Rendering the animated face: geometry preparation, the orbit camera and the wgpu pipeline.

pub mod camera;
pub mod colormap;
pub mod framing;
pub mod geometry;
pub mod mesh_renderer;

pub use camera::OrbitCamera;
pub use geometry::FaceGeometry;
pub use mesh_renderer::{MeshRenderer, Uniforms};

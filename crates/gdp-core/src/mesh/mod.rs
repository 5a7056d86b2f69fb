//! Meshes: the neutral `Template` a model animates, its file formats and vertex normals.

pub mod normals;
mod obj;
mod ply;
pub mod template;

pub use normals::vertex_normals;

/// Positions and triangles as a file reader returns them.
type MeshData = (Vec<[f32; 3]>, Vec<[u32; 3]>);
pub use template::Template;

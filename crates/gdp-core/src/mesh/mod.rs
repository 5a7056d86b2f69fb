//! Meshes: the neutral `Template` a model animates, its file formats and vertex normals.

pub mod normals;
mod obj;
mod ply;
pub mod template;

pub use normals::vertex_normals;
pub use template::Template;

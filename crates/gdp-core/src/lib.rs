//! # gdp-core
//!
//! GDPnet (Liu et al., "Geometry-guided Dense Perspective Network for Speech-Driven Facial
//! Animation", IEEE TVCG 2022) in Rust: speech features in, per-vertex displacements of a face mesh
//! out, in a chosen speaking style. No Python at run time.
//!
//! ```text
//! SpeechFeatures [T_a, D] @ 50 fps ─resample→ [T, D] @ 60 fps ─windows→ [T, W, D]
//!   ─GdpNet(Style)→ displacements [T, 3N] ─+ Template→ Animation [T, N, 3]
//! ```
//!
//! ```no_run
//! use gdp_core::{features::npy::read_features_npy, GdpNet, Template};
//! # fn main() -> gdp_core::Result<()> {
//! let net = GdpNet::load("assets/models/gdpnet-default.safetensors")?;
//! let template = Template::load("assets/face/mediapipe_face.obj")?;
//! let features = read_features_npy("features.npy".as_ref(), 50.0)?;
//! let style = net.style("F1")?;
//! let animation = net.animate_template(&features, &style, &template)?;
//! animation.write_npy("animation.npy".as_ref())?;
//! # Ok(()) }
//! ```

pub mod animation;
pub mod atomic;
pub mod audio;
#[cfg(feature = "cli")]
pub mod cli;
pub mod error;
pub mod export;
pub mod features;
pub mod live;
pub mod mesh;
pub mod model;
pub mod motion;
pub mod nn;
pub mod npy_recorder;
pub mod rig;
pub mod shipped;
pub mod stream;
pub mod style;
#[doc(hidden)]
pub mod testing;
pub mod weights;

pub use animation::Animation;
pub use audio::AudioClip;
pub use error::{GdpError, Result};
pub use features::SpeechFeatures;
pub use mesh::Template;
pub use model::{GdpNet, GdpNetConfig};
pub use rig::Rig;
pub use style::Style;
pub use weights::Weights;

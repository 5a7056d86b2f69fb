//! The one error type of `gdp-core`: every failure names the file or tensor involved and what is wrong.

use std::path::{Path, PathBuf};

/// Everything that can go wrong in `gdp-core`. Library code never panics on user input.
#[derive(Debug, thiserror::Error)]
pub enum GdpError {
    /// The I/O error is in the message, not a `source()`: error reporters that print the chain
    /// (anyhow's `Caused by:`) would say it twice.
    #[error("{path}: {error}")]
    Io {
        path: PathBuf,
        error: std::io::Error,
    },

    #[error("{path}: not a usable audio file: {msg}")]
    Audio { path: PathBuf, msg: String },

    #[error("{path}: bad weights file: {msg}")]
    Weights { path: PathBuf, msg: String },

    #[error("{path}: tensor `{name}` has shape {got:?}, expected {expected:?}")]
    ShapeMismatch {
        path: PathBuf,
        name: String,
        expected: Vec<usize>,
        got: Vec<usize>,
    },

    #[error("{path}: bad mesh: {msg}")]
    Mesh { path: PathBuf, msg: String },

    #[error("template {path} has {got} vertices but the model animates {expected}")]
    VertexCount {
        path: PathBuf,
        expected: usize,
        got: usize,
    },

    #[error("bad style: {0}")]
    Style(String),

    #[error("bad noise: {0}")]
    Noise(String),

    #[error("{source_name}: bad speech features: {msg}")]
    Features { source_name: String, msg: String },

    #[error("bad model config: {0}")]
    Config(String),

    /// An option or setting out of its range, or one the inputs cannot take.
    #[error("bad setting: {0}")]
    Setting(String),

    /// A stream used out of order (pushed to after it ended, read before).
    #[error("stream: {0}")]
    StreamState(String),

    #[error("thread pool: {0}")]
    Threads(String),

    #[error("no {what} given and no shipped {relative} in {searched}; pass {flag} PATH, or set GDP_ASSETS to a folder holding the assets")]
    MissingDefault {
        relative: &'static str,
        searched: String,
        what: &'static str,
        flag: &'static str,
    },

    #[error("{path}: bad glTF file: {msg}")]
    Gltf { path: PathBuf, msg: String },

    #[error("{0}")]
    Export(String),

    #[error("{protocol} {target:?}: {msg}")]
    Udp {
        protocol: &'static str,
        target: String,
        msg: String,
    },

    #[error("{path}: bad .npy file: {msg}")]
    Npy { path: PathBuf, msg: String },
}

impl GdpError {
    pub(crate) fn io(path: &Path, source: std::io::Error) -> Self {
        Self::Io {
            path: path.to_path_buf(),
            error: source,
        }
    }
}

pub type Result<T, E = GdpError> = std::result::Result<T, E>;

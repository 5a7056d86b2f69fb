//! Where the shipped model and face live, and the messages when they are absent.

use std::path::{Path, PathBuf};

use anyhow::{bail, Result};

/// The workspace this binary was built from.
pub fn workspace_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The repository's `assets/` folder.
pub fn assets_dir() -> PathBuf {
    workspace_dir().join("assets")
}

pub const DEFAULT_MODEL: &str = "models/gdpnet-default.safetensors";
pub const DEFAULT_TEMPLATE: &str = "face/mediapipe_face.obj";
pub const DEFAULT_WHISPER: &str = "models/whisper-tiny.en-encoder.safetensors";

fn resolve(given: Option<PathBuf>, default: &str, what: &str, flag: &str) -> Result<PathBuf> {
    if let Some(p) = given {
        return Ok(p);
    }
    let p = assets_dir().join(default);
    if !p.exists() {
        bail!("no {what} given and the default {} is not shipped in this checkout; pass {flag} PATH", p.display());
    }
    Ok(p)
}

pub fn model_path(given: Option<PathBuf>) -> Result<PathBuf> {
    resolve(given, DEFAULT_MODEL, "model", "--model")
}

pub fn template_path(given: Option<PathBuf>) -> Result<PathBuf> {
    resolve(given, DEFAULT_TEMPLATE, "template", "--template")
}

pub fn whisper_path(given: Option<PathBuf>) -> Result<PathBuf> {
    resolve(given, DEFAULT_WHISPER, "Whisper encoder", "--whisper")
}

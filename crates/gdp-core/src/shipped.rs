//! The files the project ships under `assets/` — default model, face, Whisper encoder, babble clip —
//! and the fallback every binary uses when the user names none.
//!
//! Where they are found, first match wins: the folder `GDP_ASSETS` names (and only it, when set);
//! `assets/` next to the executable, or `../share/gdp/assets` from it (an installed layout:
//! `cargo install --path crates/gdp-cli --root PREFIX`, then copy `assets/` to
//! `PREFIX/share/gdp/assets`); last, the checkout the binary was built from.

use std::path::{Path, PathBuf};

use crate::error::{GdpError, Result};

/// One shipped file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Shipped {
    /// The default GDPnet weights (trained on the MediaPipe-rig corpus, Whisper features).
    Model,
    /// The neutral MediaPipe face the default model animates.
    Template,
    /// The same face as a rig: its 19 ARKit morph targets, in glTF.
    FaceRig,
    /// Whisper tiny.en's encoder, converted to safetensors.
    Whisper,
    /// The same encoder fine-tuned to stream the default model (`training/gdp_train/stream_encoder`;
    /// its window in its metadata): what `gdp stream` and the live viewer run.
    StreamWhisper,
    /// Six TTS voices talking at once, for babble noise.
    Babble,
}

impl Shipped {
    /// Path below `assets/`.
    pub fn relative(self) -> &'static str {
        match self {
            Self::Model => "models/gdpnet-default.safetensors",
            Self::Template => "face/mediapipe_face.obj",
            Self::FaceRig => "face/mediapipe_face.glb",
            Self::Whisper => "models/whisper-tiny.en-encoder.safetensors",
            Self::StreamWhisper => "models/whisper-tiny.en-stream-encoder.safetensors",
            Self::Babble => "noise/babble.wav",
        }
    }

    /// Where it is: the first asset folder (see the module doc) that holds it, else where the last
    /// one would (whether or not it is there).
    pub fn path(self) -> PathBuf {
        let dirs = asset_dirs();
        dirs.iter()
            .map(|d| d.join(self.relative()))
            .find(|p| p.is_file())
            .unwrap_or_else(|| {
                dirs.last().map_or_else(
                    || PathBuf::from(self.relative()),
                    |d| d.join(self.relative()),
                )
            })
    }

    fn describe(self) -> (&'static str, &'static str) {
        match self {
            Self::Model => ("model", "--model"),
            Self::Template => ("template", "--template"),
            Self::FaceRig => ("rig", "--rig"),
            Self::Whisper => ("Whisper encoder", "--whisper"),
            Self::StreamWhisper => ("streaming Whisper encoder", "--whisper"),
            Self::Babble => ("babble clip", "--noise with another kind"),
        }
    }

    /// `given` when the user named a file, else the shipped one, or an error saying it is absent.
    pub fn or_default(self, given: Option<PathBuf>) -> Result<PathBuf> {
        if let Some(p) = given {
            return Ok(p);
        }
        let path = self.path();
        if !path.is_file() {
            let (what, flag) = self.describe();
            let searched = asset_dirs()
                .iter()
                .map(|d| d.display().to_string())
                .collect::<Vec<_>>()
                .join(", ");
            return Err(GdpError::MissingDefault {
                relative: self.relative(),
                searched,
                what,
                flag,
            });
        }
        Ok(path)
    }
}

/// The workspace this crate was built from.
pub fn workspace_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The folders searched for shipped assets, in order (see the module doc).
pub fn asset_dirs() -> Vec<PathBuf> {
    if let Some(dir) = std::env::var_os("GDP_ASSETS") {
        return vec![PathBuf::from(dir)];
    }
    let mut dirs = Vec::new();
    if let Some(exe_dir) = std::env::current_exe()
        .ok()
        .and_then(|e| e.parent().map(Path::to_path_buf))
    {
        dirs.push(exe_dir.join("assets"));
        dirs.push(exe_dir.join("../share/gdp/assets"));
    }
    dirs.push(workspace_dir().join("assets"));
    dirs
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_named_file_wins_and_the_shipped_ones_exist() {
        let mine = PathBuf::from("/somewhere/else.safetensors");
        assert_eq!(Shipped::Model.or_default(Some(mine.clone())).unwrap(), mine);
        for s in [
            Shipped::Model,
            Shipped::Template,
            Shipped::Whisper,
            Shipped::StreamWhisper,
            Shipped::Babble,
        ] {
            assert!(
                s.or_default(None).unwrap().is_file(),
                "{} missing",
                s.relative()
            );
        }
    }
}

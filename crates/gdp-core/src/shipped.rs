//! The files a checkout ships under `assets/` — default model, face, Whisper encoder, babble clip —
//! and the fallback every binary uses when the user names none.

use std::path::{Path, PathBuf};

use crate::error::{GdpError, Result};

/// One shipped file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Shipped {
    /// The default GDPnet weights (trained on the MediaPipe-rig corpus, Whisper features).
    Model,
    /// The neutral MediaPipe face the default model animates.
    Template,
    /// Whisper tiny.en's encoder, converted to safetensors.
    Whisper,
    /// Six TTS voices talking at once, for babble noise.
    Babble,
}

impl Shipped {
    /// Path below `assets/`.
    pub fn relative(self) -> &'static str {
        match self {
            Self::Model => "models/gdpnet-default.safetensors",
            Self::Template => "face/mediapipe_face.obj",
            Self::Whisper => "models/whisper-tiny.en-encoder.safetensors",
            Self::Babble => "noise/babble.wav",
        }
    }

    /// Where this checkout keeps it (whether or not it is there).
    pub fn path(self) -> PathBuf {
        assets_dir().join(self.relative())
    }

    fn describe(self) -> (&'static str, &'static str) {
        match self {
            Self::Model => ("model", "--model"),
            Self::Template => ("template", "--template"),
            Self::Whisper => ("Whisper encoder", "--whisper"),
            Self::Babble => ("babble clip", "--noise with another kind"),
        }
    }

    /// `given` when the user named a file, else the shipped one, or an error saying it is absent.
    pub fn or_default(self, given: Option<PathBuf>) -> Result<PathBuf> {
        if let Some(p) = given {
            return Ok(p);
        }
        let path = self.path();
        if !path.exists() {
            let (what, flag) = self.describe();
            return Err(GdpError::MissingDefault { path, what, flag });
        }
        Ok(path)
    }
}

/// The workspace this crate was built from.
pub fn workspace_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The workspace's `assets/` folder.
pub fn assets_dir() -> PathBuf {
    workspace_dir().join("assets")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_named_file_wins_and_the_shipped_ones_exist() {
        let mine = PathBuf::from("/somewhere/else.safetensors");
        assert_eq!(Shipped::Model.or_default(Some(mine.clone())).unwrap(), mine);
        for s in [Shipped::Model, Shipped::Template, Shipped::Whisper, Shipped::Babble] {
            assert!(s.or_default(None).unwrap().is_file(), "{} missing", s.relative());
        }
    }
}

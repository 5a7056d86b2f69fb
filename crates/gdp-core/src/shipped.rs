//! The files the project ships under `assets/` — default model, face, Whisper encoder, babble clip —
//! and the fallback every binary uses when the user names none.
//!
//! Where they are found, first match wins. When `GDP_ASSETS` is set, only the folder it names.
//! Otherwise: `assets/` next to the executable, or `../share/gdp/assets` from it (files put there
//! override the shipped ones); then the copies built into the binary, if it has them
//! ([`embedded_assets!`], [`use_embedded`]: `gdp` and `gdp-viewer` do, so an installed binary works
//! with nothing copied), written once to the user's cache folder to be opened as files; last, the
//! checkout the binary was built from.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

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

    /// Where it is: the first place (see the module doc) that holds it, else where the last asset
    /// folder would (whether or not it is there).
    pub fn path(self) -> PathBuf {
        let dirs = asset_dirs();
        let found = |dirs: &[PathBuf]| {
            dirs.iter()
                .map(|d| d.join(self.relative()))
                .find(|p| p.is_file())
        };
        if std::env::var_os("GDP_ASSETS").is_some() {
            return found(&dirs).unwrap_or_else(|| dirs[0].join(self.relative()));
        }
        // The executable's folders, then the built-in copy, then the checkout.
        let (beside_exe, checkout) = dirs.split_at(dirs.len() - 1);
        found(beside_exe)
            .or_else(|| self.extracted())
            .or_else(|| found(checkout))
            .unwrap_or_else(|| checkout[0].join(self.relative()))
    }

    /// The copy built into this binary, written to the cache folder (once per content), if the
    /// binary has one and it could be written.
    fn extracted(self) -> Option<PathBuf> {
        let bytes = EMBEDDED.get()?.iter().find(|(s, _)| *s == self)?.1;
        let path = cache_dir()
            .join(format!("gdp/assets-{:016x}", content_hash(bytes)))
            .join(self.relative());
        if std::fs::metadata(&path).is_ok_and(|m| m.len() == bytes.len() as u64) {
            return Some(path);
        }
        let written = std::fs::create_dir_all(path.parent()?)
            .map_err(|e| GdpError::io(&path, e))
            .and_then(|()| {
                crate::atomic::write_atomically(&path, |w| std::io::Write::write_all(w, bytes))
            });
        match written {
            Ok(()) => Some(path),
            Err(e) => {
                eprintln!(
                    "warning: the built-in {} could not be written: {e}",
                    self.relative()
                );
                None
            }
        }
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

    /// The shipped file when it is there, `None` when it is not: for assets a command can do
    /// without (the face rig: no rig weights then), where a missing one is not an error.
    pub fn if_present(self) -> Option<PathBuf> {
        Some(self.path()).filter(|p| p.is_file())
    }

    /// `given` when the user named a file, else the shipped one, or an error saying it is absent.
    pub fn or_default(self, given: Option<PathBuf>) -> Result<PathBuf> {
        if let Some(p) = given {
            return Ok(p);
        }
        let path = self.path();
        if !path.is_file() {
            let (what, flag) = self.describe();
            let mut searched = asset_dirs()
                .iter()
                .map(|d| d.display().to_string())
                .collect::<Vec<_>>()
                .join(", ");
            if std::env::var_os("GDP_ASSETS").is_some() {
                searched += " (GDP_ASSETS is set: only it is searched)";
            }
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

/// The copies of the shipped files a binary carries (see [`embedded_assets!`]).
static EMBEDDED: OnceLock<&'static [(Shipped, &'static [u8])]> = OnceLock::new();

/// Makes `assets` (from [`embedded_assets!`]) the fallback for shipped files no asset folder
/// beside the executable holds. Call once, at the start of `main`.
pub fn use_embedded(assets: &'static [(Shipped, &'static [u8])]) {
    let _ = EMBEDDED.set(assets);
}

/// Every shipped file, built into the calling crate (which must sit at `crates/NAME` of this
/// workspace): `gdp_core::shipped::use_embedded(gdp_core::embedded_assets!())`.
#[macro_export]
macro_rules! embedded_assets {
    () => {{
        use $crate::shipped::Shipped;
        macro_rules! asset {
            ($relative:literal) => {
                include_bytes!(concat!(
                    env!("CARGO_MANIFEST_DIR"),
                    "/../../assets/",
                    $relative
                ))
                .as_slice()
            };
        }
        const ASSETS: &[(Shipped, &[u8])] = &[
            (Shipped::Model, asset!("models/gdpnet-default.safetensors")),
            (Shipped::Template, asset!("face/mediapipe_face.obj")),
            (Shipped::FaceRig, asset!("face/mediapipe_face.glb")),
            (
                Shipped::Whisper,
                asset!("models/whisper-tiny.en-encoder.safetensors"),
            ),
            (
                Shipped::StreamWhisper,
                asset!("models/whisper-tiny.en-stream-encoder.safetensors"),
            ),
            (Shipped::Babble, asset!("noise/babble.wav")),
        ];
        ASSETS
    }};
}

/// The user's cache folder: `XDG_CACHE_HOME`, else `~/.cache`, else the temporary folder.
fn cache_dir() -> PathBuf {
    std::env::var_os("XDG_CACHE_HOME")
        .filter(|d| !d.is_empty())
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cache")))
        .unwrap_or_else(std::env::temp_dir)
}

/// The cache folder's name, so that other contents never reuse it: 64-bit FNV-1a over 8-byte
/// little-endian words (then the last bytes one by one, then the length). Byte by byte, hashing the
/// built-in model and encoder was a tenth of a 5 s clip's whole `gdp animate`; by words it takes an
/// eighth of the multiplications.
fn content_hash(bytes: &[u8]) -> u64 {
    const PRIME: u64 = 0x0100_0000_01b3;
    let words = bytes.chunks_exact(8);
    let tail = words.remainder();
    let mut h = words.fold(0xcbf2_9ce4_8422_2325, |h, w| {
        (h ^ u64::from_le_bytes(w.try_into().expect("8 bytes"))).wrapping_mul(PRIME)
    });
    for &b in tail {
        h = (h ^ u64::from(b)).wrapping_mul(PRIME);
    }
    (h ^ bytes.len() as u64).wrapping_mul(PRIME)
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

    #[test]
    fn the_content_hash_tells_apart_what_differs_in_one_byte_or_in_length() {
        let base: Vec<u8> = (0..37u8).collect();
        let mut seen = vec![
            content_hash(&base),
            content_hash(&base[..36]),
            content_hash(&[]),
        ];
        for at in [0, 7, 8, 31, 32, 36] {
            let mut changed = base.clone();
            changed[at] ^= 1;
            seen.push(content_hash(&changed));
        }
        let mut with_zero = base.clone();
        with_zero.push(0);
        seen.push(content_hash(&with_zero));
        let distinct: std::collections::HashSet<_> = seen.iter().collect();
        assert_eq!(distinct.len(), seen.len(), "{seen:x?}");
        assert_eq!(content_hash(&base), content_hash(&base.clone()));
    }

    #[test]
    fn the_built_in_copies_are_the_shipped_files() {
        let built_in = crate::embedded_assets!();
        assert_eq!(built_in.len(), 6);
        for (s, bytes) in built_in {
            let on_disk = std::fs::read(workspace_dir().join("assets").join(s.relative())).unwrap();
            assert!(on_disk == *bytes, "{}", s.relative());
        }
    }
}

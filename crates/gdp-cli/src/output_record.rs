//! What made each output of an `--out-dir` batch, recorded beside it (`DIR/.gdp-made/NAME.json`,
//! one file per output, so shards writing one folder never share a file): a rerun skips an output
//! only when its record says it was made by the same recipe (model, encoder, face, rig, character,
//! style, format, encoder window, gdp version) from the same clip bytes, and the output on disk is
//! the one recorded (its size and SHA-256). Anything else is redone.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

/// A file's SHA-256, in hex.
pub fn file_sha256(path: &Path) -> Result<String> {
    let bytes = std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
    Ok(hex(&Sha256::digest(&bytes)))
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// The identity of everything that shapes an output other than its clip: the SHA-256 of the
/// `parts` (each a name and a value; files enter by their contents' hash).
pub fn recipe(parts: &[(&str, String)]) -> String {
    let mut h = Sha256::new();
    for (name, value) in parts {
        h.update(name.as_bytes());
        h.update([0]);
        h.update(value.as_bytes());
        h.update([0]);
    }
    hex(&h.finalize())
}

#[derive(Debug, Serialize, Deserialize, PartialEq)]
struct Record {
    recipe: String,
    clip_sha256: String,
    output_bytes: u64,
    output_sha256: String,
}

/// Where `out`'s record lives.
fn record_path(out: &Path) -> PathBuf {
    let name = out
        .file_name()
        .map(|n| n.to_os_string())
        .unwrap_or_default();
    let mut record = name;
    record.push(".json");
    out.with_file_name(".gdp-made").join(record)
}

/// Whether `out` is complete and was made by `recipe` from a clip of hash `clip_sha256`.
pub fn is_done(out: &Path, recipe: &str, clip_sha256: &str) -> bool {
    let Ok(text) = std::fs::read_to_string(record_path(out)) else {
        return false;
    };
    let Ok(record) = serde_json::from_str::<Record>(&text) else {
        return false;
    };
    let on_disk = std::fs::metadata(out).map(|m| m.len()).ok();
    record.recipe == recipe
        && record.clip_sha256 == clip_sha256
        && on_disk == Some(record.output_bytes)
        && file_sha256(out).is_ok_and(|h| h == record.output_sha256)
}

/// Records that `out` (already written) was made by `recipe` from a clip of hash `clip_sha256`.
pub fn record(out: &Path, recipe: &str, clip_sha256: &str) -> Result<()> {
    let path = record_path(out);
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    let record = Record {
        recipe: recipe.into(),
        clip_sha256: clip_sha256.into(),
        output_bytes: std::fs::metadata(out)
            .with_context(|| format!("reading {}", out.display()))?
            .len(),
        output_sha256: file_sha256(out)?,
    };
    let json = serde_json::to_string_pretty(&record)?;
    gdp_core::atomic::write_atomically(&path, |w| std::io::Write::write_all(w, json.as_bytes()))?;
    Ok(())
}

/// Forgets `out`'s record (before it is rewritten, so a crash in between leaves no stale record).
pub fn forget(out: &Path) -> Result<()> {
    match std::fs::remove_file(record_path(out)) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
            Err(e).with_context(|| format!("removing the record of {}", out.display()))
        }
        _ => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_the_same_recipe_clip_and_bytes_count_as_done() {
        let dir = gdp_core::testing::Scratch::new("record");
        let out = dir.join("a.npy");
        std::fs::write(&out, b"made").unwrap_or_else(|e| panic!("{e}"));
        let r = recipe(&[("style", "0".into())]);
        assert!(!is_done(&out, &r, "clip"), "no record yet");
        record(&out, &r, "clip").unwrap_or_else(|e| panic!("{e}"));
        assert!(is_done(&out, &r, "clip"));
        assert!(!is_done(&out, &recipe(&[("style", "S05".into())]), "clip"));
        assert!(!is_done(&out, &r, "another clip"));
        std::fs::write(&out, b"").unwrap_or_else(|e| panic!("{e}"));
        assert!(!is_done(&out, &r, "clip"), "emptied");
        std::fs::write(&out, b"mADE").unwrap_or_else(|e| panic!("{e}"));
        assert!(!is_done(&out, &r, "clip"), "same size, other bytes");
        forget(&out).unwrap_or_else(|e| panic!("{e}"));
        assert!(!is_done(&out, &r, "clip"));
    }
}

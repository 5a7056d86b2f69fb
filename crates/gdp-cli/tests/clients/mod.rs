//! The clients people open our files with, run from tests: the Khronos glTF validator (node +
//! npm `gltf-validator`, `scripts/install-gltf-validator.sh`) and Blender (Debian `blender`,
//! headless, `scripts/blender_import_check.py`). Absent, a test skips them with a message, unless
//! `GDP_REQUIRE_CLIENTS=1` (set by `scripts/test.sh`, so CI runs them), when that is a failure.

#![allow(dead_code, clippy::unwrap_used)]

use std::path::{Path, PathBuf};
use std::process::Command;

pub fn checkout() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn missing(what: &str) -> Option<serde_json::Value> {
    gdp_core::testing::client_missing(what, "not installed");
    None
}

fn node_modules() -> Option<PathBuf> {
    let candidates = std::env::var_os("NODE_PATH")
        .map(PathBuf::from)
        .into_iter()
        .chain(
            std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cache/gdp-npm/node_modules")),
        );
    candidates
        .into_iter()
        .find(|d| d.join("gltf-validator/package.json").is_file())
}

/// The validator's report line for `file` (`errors`, `warnings`, `messages`), or `None` when skipped.
pub fn validate_gltf(file: &Path) -> Option<serde_json::Value> {
    let Some(modules) = node_modules() else {
        return missing("the glTF validator (bash scripts/install-gltf-validator.sh)");
    };
    let out = Command::new("node")
        .arg(checkout().join("scripts/validate-gltf.mjs"))
        .arg(file)
        .env("NODE_PATH", modules)
        .output();
    let Ok(out) = out else { return missing("node") };
    let text = String::from_utf8_lossy(&out.stdout);
    Some(
        serde_json::from_str(text.lines().next().unwrap_or_else(|| {
            panic!(
                "validator printed nothing: {}",
                String::from_utf8_lossy(&out.stderr)
            )
        }))
        .unwrap(),
    )
}

/// Asserts the validator finds no errors in `file` (when it is installed).
pub fn assert_valid_gltf(file: &Path) {
    if let Some(report) = validate_gltf(file) {
        assert_eq!(
            report["errors"],
            0,
            "glTF validator on {}: {report}",
            file.display()
        );
        eprintln!("glTF validator: {report}");
    }
}

/// What Blender shows after importing `file`: `{"meshes": [{"object", "shape_keys", "action",
/// "curves": {name: {"keys", "max"}}, "materials"}], "images"}`, or `None` when skipped.
pub fn blender_import(file: &Path) -> Option<serde_json::Value> {
    // -noaudio: Blender's sound system would start a PulseAudio client, which makes its runtime
    // folder in TMPDIR on a machine where none exists yet (no XDG_RUNTIME_DIR), and the test
    // would leave that folder behind.
    let out = Command::new("blender")
        .args(["--background", "-noaudio", "--factory-startup", "--python"])
        .arg(checkout().join("scripts/blender_import_check.py"))
        .arg("--")
        .arg(file)
        .output();
    let Ok(out) = out else {
        return missing("blender");
    };
    let text = String::from_utf8_lossy(&out.stdout);
    let line = text
        .lines()
        .find_map(|l| l.strip_prefix("GDP_BLENDER "))
        .unwrap_or_else(|| {
            panic!(
                "Blender did not import {}:\n{text}\n{}",
                file.display(),
                String::from_utf8_lossy(&out.stderr)
            )
        });
    Some(serde_json::from_str(line).unwrap())
}

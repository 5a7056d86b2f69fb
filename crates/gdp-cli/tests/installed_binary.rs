//! An installed `gdp` needs nothing beside it: its built-in copies of the shipped files are used
//! (written to the cache folder) when no asset folder beside the executable holds them;
//! `../share/gdp/assets` beside it overrides them, and `GDP_ASSETS`, when set, is the only folder
//! searched.

#![allow(clippy::unwrap_used)]

use std::path::{Path, PathBuf};
use std::process::Command;

fn checkout() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

const ASSETS: [&str; 3] = [
    "models/gdpnet-default.safetensors",
    "face/mediapipe_face.obj",
    "models/whisper-tiny.en-encoder.safetensors",
];

fn copy_assets(to: &Path) {
    for rel in ASSETS {
        std::fs::create_dir_all(to.join(rel).parent().unwrap()).unwrap();
        std::fs::copy(checkout().join("assets").join(rel), to.join(rel)).unwrap();
    }
}

/// A prefix with `bin/gdp` (a copy of the built binary) and, optionally, `share/gdp/assets`.
fn install(prefix: &Path) -> PathBuf {
    std::fs::create_dir_all(prefix.join("bin")).unwrap();
    let exe = prefix.join("bin/gdp");
    std::fs::copy(env!("CARGO_BIN_EXE_gdp"), &exe).unwrap();
    exe
}

fn animate(exe: &Path, cwd: &Path, assets_env: Option<&Path>) -> std::process::Output {
    let clip = checkout().join("tests/data/speech/espeak_fox_16k.wav");
    let mut cmd = Command::new(exe);
    cmd.current_dir(cwd)
        .args(["animate"])
        .arg(clip)
        .args(["--out", "anim.npy"])
        .env("XDG_CACHE_HOME", cwd.join("cache"))
        .env_remove("GDP_ASSETS");
    if let Some(dir) = assets_env {
        cmd.env("GDP_ASSETS", dir);
    }
    cmd.output().unwrap()
}

#[test]
fn installed_binary_uses_its_built_in_assets_the_installed_ones_then_gdp_assets() {
    let root = gdp_core::testing::Scratch::new("installed");
    let prefix = root.join("prefix");
    let exe = install(&prefix);
    let work = root.join("work");
    std::fs::create_dir_all(&work).unwrap();

    // Nothing installed beside it: the built-in copies, written to the cache folder, animate.
    let out = animate(&exe, &work, None);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let model = std::fs::read_dir(work.join("cache/gdp"))
        .unwrap()
        .map(|d| d.unwrap().path().join(ASSETS[0]))
        .find(|p| p.is_file())
        .expect("the built-in model written to the cache");
    assert_eq!(
        std::fs::read(model).unwrap(),
        std::fs::read(checkout().join("assets").join(ASSETS[0])).unwrap()
    );
    std::fs::remove_file(work.join("anim.npy")).unwrap();

    // Installed assets beside the executable win over the checkout it was built from: here the
    // installed "default model" is a golden test model made for precomputed features, so its own
    // error shows it was the one loaded.
    let installed = prefix.join("share/gdp/assets");
    copy_assets(&installed);
    std::fs::copy(
        checkout().join("tests/data/gdpnet/gdpnet.safetensors"),
        installed.join(ASSETS[0]),
    )
    .unwrap();
    let out = animate(&exe, &work, None);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && err.contains("cannot compute features from audio"),
        "the installed model was not used: {err}"
    );

    // GDP_ASSETS names the folder; from outside the checkout the animation is written.
    let assets = root.join("assets");
    copy_assets(&assets);
    let out = animate(&exe, &work, Some(&assets));
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(work.join("anim.npy").is_file());

    // A GDP_ASSETS without the files is an error that says where it looked.
    let empty = root.join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let out = animate(&exe, &work, Some(&empty));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success()
            && err.contains(&empty.display().to_string())
            && err.contains("GDP_ASSETS"),
        "{err}"
    );
}

//! The viewer's outputs and options are checked before any frame is rendered, and a folder of
//! frames rendered again keeps no stale frames.

#![allow(clippy::unwrap_used)]

mod viewer_support;

use std::path::{Path, PathBuf};

use gdp_core::testing::Scratch;
use viewer_support::viewer;

fn checkout() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn temp(name: &str) -> Scratch {
    Scratch::new(&format!("viewer-{name}"))
}

fn fox() -> String {
    checkout()
        .join("tests/data/speech/espeak_fox_16k.wav")
        .display()
        .to_string()
}

#[test]
fn a_video_into_a_missing_folder_is_refused_before_rendering() {
    let o = viewer(&[&fox(), "--video", "/nonexistent/x.mp4"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "{err}");
    assert!(
        err.contains("/nonexistent/x.mp4") && err.contains("does not exist"),
        "{err}"
    );
    assert!(
        !err.contains("rendering"),
        "refused before rendering: {err}"
    );
}

#[test]
fn paused_past_the_clip_s_end_is_refused() {
    let o = viewer(&[&fox(), "--paused-at", "999"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "{err}");
    assert!(
        err.contains("--paused-at 999 s is past the clip's end (5.1"),
        "{err}"
    );
}

#[test]
fn frames_rendered_into_a_used_folder_leave_no_stale_frames() {
    let dir = temp("frames");
    let template =
        gdp_core::Template::load(checkout().join("assets/face/mediapipe_face.obj")).unwrap();
    let rest: Vec<f32> = template.vertices.iter().flatten().copied().collect();
    let n = template.num_vertices();
    let frames = ndarray::Array3::from_shape_fn((4, n, 3), |(t, v, c)| {
        rest[v * 3 + c] + if c == 1 { t as f32 * 0.1 } else { 0.0 }
    });
    let animation = gdp_core::Animation {
        frames,
        fps: 60.0,
        triangles: template.triangles.clone(),
    };
    let npy = dir.join("a.npy");
    animation.write_npy(&npy).unwrap();
    let out = dir.join("png");
    std::fs::create_dir_all(&out).unwrap();
    for name in ["frame_00004.png", "frame_00400.png", "keep.txt"] {
        std::fs::write(out.join(name), b"old").unwrap();
    }
    let o = viewer(&[
        "--animation",
        npy.to_str().unwrap(),
        "--render-frames",
        out.to_str().unwrap(),
        "--size",
        "64x64",
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    if !o.status.success() && err.contains("no graphics adapter at all") {
        return gdp_core::testing::client_missing("rendering frames", &err);
    }
    assert!(o.status.success(), "{err}");
    let mut names: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    names.sort();
    assert_eq!(
        names,
        [
            "frame_00000.png",
            "frame_00001.png",
            "frame_00002.png",
            "frame_00003.png",
            "keep.txt"
        ]
    );
    assert!(
        Path::new(&out.join("frame_00003.png"))
            .metadata()
            .unwrap()
            .len()
            > 100
    );
}

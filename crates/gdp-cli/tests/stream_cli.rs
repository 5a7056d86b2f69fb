//! `gdp stream`: PCM on stdin in any rate, format and channel count → a JSON line per frame with its
//! time and ARKit weights, `--out` the whole [T, N, 3]; a stream cut mid-sample is an error.

#![allow(clippy::unwrap_used)]

mod stream_support;

use std::process::Command;

use gdp_core::AudioClip;
use stream_support::{fox, fox_pcm, stream};

#[test]
fn stdin_pcm_becomes_json_lines_and_an_animation() {
    let clip = AudioClip::load(fox()).unwrap();
    let s16 = fox_pcm();
    let dir = gdp_core::testing::Scratch::new("stream-cli");
    let out = dir.join("stream.npy");
    let done = stream(&["--out", out.to_str().unwrap()], s16.clone());
    let stderr = String::from_utf8_lossy(&done.stderr);
    assert!(done.status.success(), "{stderr}");
    let (lookahead, lookahead_ms) = gdp_core::testing::shipped_stream_lookahead();
    assert!(
        lookahead_ms <= 200.0,
        "{lookahead}: more than issue 29's 200 ms"
    );
    assert!(stderr.contains(&lookahead), "{lookahead}: {stderr}");
    let lines: Vec<serde_json::Value> = String::from_utf8_lossy(&done.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 306);
    assert_eq!(lines[60]["frame"], 60);
    assert_eq!(lines[60]["time"], 1.0);
    assert_eq!(lines[0]["weights"].as_object().unwrap().len(), 19);
    assert!(
        lines
            .iter()
            .any(|l| l["weights"]["jawOpen"].as_f64().unwrap() > 0.1),
        "the jaw moves"
    );
    let animation: ndarray::Array3<f32> = ndarray_npy::read_npy(&out).unwrap();
    assert_eq!(animation.dim(), (306, 468, 3));

    // Stereo f32 at 48 kHz: the same speech, resampled as it arrives.
    let stereo = gdp_core::audio::resample::resample(clip.samples(), 16_000, 48_000);
    let f32le: Vec<u8> = stereo
        .iter()
        .flat_map(|s| [s.to_le_bytes(), s.to_le_bytes()])
        .flatten()
        .collect();
    let done = stream(
        &["--format", "f32le", "--rate", "48000", "--channels", "2"],
        f32le,
    );
    assert!(
        done.status.success(),
        "{}",
        String::from_utf8_lossy(&done.stderr)
    );
    assert_eq!(String::from_utf8_lossy(&done.stdout).lines().count(), 306);

    // A stream cut inside a sample.
    let mut cut = s16;
    cut.push(7);
    let done = stream(&[], cut);
    assert!(
        !done.status.success()
            && String::from_utf8_lossy(&done.stderr).contains("stdin ended inside a sample")
    );
}

#[test]
fn a_vmc_target_that_is_not_an_address_is_refused_before_any_speech_is_read() {
    let done = stream(&["--vmc", "127.0.0.1:99999"], Vec::new());
    let err = String::from_utf8_lossy(&done.stderr);
    assert!(
        !done.status.success()
            && err.contains(r#"VMC receiver "127.0.0.1:99999": port "99999" is not a number"#),
        "{err}"
    );
}

#[test]
fn the_live_face_moves_as_the_offline_one_and_causally() {
    // The motion layer is causal: the stream's head and eyes are gdp animate's, frame for frame,
    // with no look-ahead of their own.
    // The offline path reads the file whose samples the stream gets.
    let wav = fox();
    let s16 = fox_pcm();
    let dir = gdp_core::testing::Scratch::new("stream-motion");
    let json = dir.join("offline.json");
    let offline = Command::new(env!("CARGO_BIN_EXE_gdp"))
        .args([
            "animate",
            wav.to_str().unwrap(),
            "--motion-seed",
            "5",
            "--out",
            json.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(
        offline.status.success(),
        "{}",
        String::from_utf8_lossy(&offline.stderr)
    );
    let doc: serde_json::Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    let done = stream(&["--motion-seed", "5"], s16.clone());
    assert!(
        done.status.success(),
        "{}",
        String::from_utf8_lossy(&done.stderr)
    );
    let lines: Vec<serde_json::Value> = String::from_utf8_lossy(&done.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let mut worst = 0.0f64;
    for (t, line) in lines.iter().enumerate() {
        for (k, name) in ["HeadYaw", "HeadPitch", "HeadRoll"].iter().enumerate() {
            let a = line["head"][k].as_f64().unwrap();
            let b = doc["angles"][name][t].as_f64().unwrap();
            worst = worst.max((a - b).abs());
        }
        let blink = line["weights"]["eyeBlinkLeft"].as_f64().unwrap();
        worst = worst.max((blink - doc["curves"]["eyeBlinkLeft"][t].as_f64().unwrap()).abs());
    }
    // (The JSON lines round to 1e-5.)
    assert!(worst <= 2e-5, "stream and offline motion differ by {worst}");
    assert!(
        lines
            .iter()
            .any(|l| l["weights"]["eyeBlinkLeft"].as_f64().unwrap() > 0.9),
        "a blink"
    );
    // Off: no head or gaze in the lines.
    let done = stream(&["--no-motion"], s16);
    let first: serde_json::Value = serde_json::from_str(
        String::from_utf8_lossy(&done.stdout)
            .lines()
            .next()
            .unwrap(),
    )
    .unwrap();
    assert!(
        first.get("head").is_none() && first.get("gaze").is_none(),
        "{first}"
    );
}

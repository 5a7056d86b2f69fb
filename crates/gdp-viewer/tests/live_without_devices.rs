//! `--mic` on a machine without a microphone (CI) says so in one line and exits non-zero — no
//! panic; without a display, `--stream` fails the same way, naming the display.

#![allow(clippy::unwrap_used)]

mod viewer_support;

use viewer_support::viewer;

#[test]
fn mic_without_a_device_or_display_is_a_message_and_a_failure() {
    let out = viewer(&["--mic"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(
        stderr.contains("gdp-viewer --mic:") || stderr.contains("could not open a window"),
        "{stderr}"
    );
}

#[test]
fn stream_without_a_display_is_a_message_and_a_failure() {
    let clip = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../tests/data/speech/espeak_fox_16k.wav");
    let out = viewer(&["--stream", clip.to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && !stderr.contains("panicked"),
        "{stderr}"
    );
    let (lookahead, _) = gdp_core::testing::shipped_stream_lookahead();
    assert!(
        stderr.contains(&lookahead) && stderr.contains("could not open a window"),
        "{lookahead}: {stderr}"
    );
}

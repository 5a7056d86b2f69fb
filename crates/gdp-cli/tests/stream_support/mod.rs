//! What the tests of `gdp stream` share: running it with bytes on stdin, and the fox clip's samples
//! as the raw PCM it reads.

#![allow(dead_code, clippy::unwrap_used)]

use std::io::Write;
use std::path::PathBuf;
use std::process::{Command, Output, Stdio};

/// The fox clip (16 kHz mono 16-bit WAV).
pub fn fox() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/data/speech/espeak_fox_16k.wav")
}

/// `gdp stream ARGS` with `stdin` fed to it (from a thread, so a full stdout pipe cannot block it).
pub fn stream(args: &[&str], stdin: Vec<u8>) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_gdp"))
        .arg("stream")
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut pipe = child.stdin.take().unwrap();
    std::thread::spawn(move || pipe.write_all(&stdin).ok());
    child.wait_with_output().unwrap()
}

/// The fox clip's samples as raw s16le PCM, bit for bit the file's.
pub fn fox_pcm() -> Vec<u8> {
    let bytes = std::fs::read(fox()).unwrap();
    hound::WavReader::new(&bytes[..])
        .unwrap()
        .into_samples::<i16>()
        .flat_map(|v| v.unwrap().to_le_bytes())
        .collect()
}

//! AudioClip decoding: every supported WAV flavour, FLAC, MP3, M4A/AAC and Ogg Vorbis, and a clear
//! error for every bad input.

#![allow(clippy::unwrap_used)]

use std::path::{Path, PathBuf};

use gdp_core::testing::Scratch;
use gdp_core::AudioClip;

/// A 440 Hz tone, 0.5 amplitude, 0.5 s.
fn tone(rate: u32) -> Vec<f64> {
    (0..rate / 2)
        .map(|i| 0.5 * (2.0 * std::f64::consts::PI * 440.0 * i as f64 / rate as f64).sin())
        .collect()
}

fn write_wav(dir: &Path, name: &str, rate: u32, channels: u16, bits: u16, float: bool) -> PathBuf {
    let path = dir.join(name);
    let spec = hound::WavSpec {
        channels,
        sample_rate: rate,
        bits_per_sample: bits,
        sample_format: if float {
            hound::SampleFormat::Float
        } else {
            hound::SampleFormat::Int
        },
    };
    let mut w = hound::WavWriter::create(&path, spec).unwrap();
    for v in tone(rate) {
        for c in 0..channels {
            // Channels after the first carry the tone at half amplitude, so only a true average
            // of the channels gives the expected peak.
            let v = if c == 0 { v } else { v * 0.5 };
            if float {
                w.write_sample(v as f32).unwrap();
            } else {
                let scale = (1i64 << (bits - 1)) as f64;
                w.write_sample((v * scale) as i32).unwrap();
            }
        }
    }
    w.finalize().unwrap();
    path
}

fn peak(clip: &AudioClip) -> f32 {
    clip.samples()[1000..7000]
        .iter()
        .fold(0.0f32, |a, &b| a.max(b.abs()))
}

#[test]
fn every_pcm_flavour_decodes_to_the_same_16_khz_tone() {
    let scratch = Scratch::new("audio");
    for (bits, float) in [
        (8, false),
        (16, false),
        (24, false),
        (32, false),
        (32, true),
    ] {
        for rate in [8_000, 16_000, 44_100, 96_000] {
            let clip = AudioClip::load(write_wav(
                &scratch,
                &format!("t{bits}{float}{rate}.wav"),
                rate,
                1,
                bits,
                float,
            ))
            .unwrap();
            assert_eq!(clip.samples().len(), 8_000, "{bits}-bit {rate} Hz");
            assert!(
                (peak(&clip) - 0.5).abs() < 0.01,
                "{bits}-bit float={float} {rate} Hz: peak {}",
                peak(&clip)
            );
        }
    }
}

#[test]
fn channels_are_averaged() {
    let scratch = Scratch::new("audio");
    let clip = AudioClip::load(write_wav(&scratch, "stereo.wav", 16_000, 2, 16, false)).unwrap();
    assert!(
        (peak(&clip) - 0.375).abs() < 0.01,
        "(0.5 + 0.25) / 2, got {}",
        peak(&clip)
    );
    let clip = AudioClip::load(write_wav(&scratch, "six.wav", 48_000, 6, 16, false)).unwrap();
    assert!((peak(&clip) - (0.5 + 5.0 * 0.25) / 6.0).abs() < 0.01);
}

fn error_for(dir: &Path, name: &str, bytes: &[u8]) -> String {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    let e = AudioClip::load(&p).unwrap_err().to_string();
    assert!(
        e.contains(&p.display().to_string()),
        "error does not name the file: {e}"
    );
    e
}

#[test]
fn bad_files_give_clear_errors() {
    let scratch = Scratch::new("audio");
    assert!(error_for(&scratch, "empty.wav", b"").contains("the file is empty"));
    assert!(error_for(&scratch, "text.wav", b"hello, I am not audio")
        .contains("not a WAV, FLAC, MP3, M4A/AAC or Ogg Vorbis file"));
    let good = std::fs::read(write_wav(&scratch, "good.wav", 16_000, 1, 16, false)).unwrap();
    assert!(error_for(&scratch, "truncated.wav", &good[..good.len() / 2]).contains("truncated"));
    assert!(error_for(&scratch, "header.wav", &good[..30]).contains("bad WAV header"));
    let e = AudioClip::load("/nonexistent/clip.wav")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("/nonexistent/clip.wav") && e.contains("No such file"),
        "{e}"
    );
}

#[test]
fn nan_short_and_out_of_range_inputs_are_rejected() {
    let scratch = Scratch::new("audio");
    let path = scratch.join("nan.wav");
    let spec = hound::WavSpec {
        channels: 1,
        sample_rate: 16_000,
        bits_per_sample: 32,
        sample_format: hound::SampleFormat::Float,
    };
    let mut w = hound::WavWriter::create(&path, spec).unwrap();
    for i in 0..16_000 {
        w.write_sample(if i == 8_000 { f32::NAN } else { 0.1 })
            .unwrap();
    }
    w.finalize().unwrap();
    let e = AudioClip::load(&path).unwrap_err().to_string();
    assert!(e.contains("sample 8000 (at 0.500 s) is NaN"), "{e}");

    let e = AudioClip::from_samples(vec![0.0; 100], 16_000, "short.wav")
        .unwrap_err()
        .to_string();
    assert!(e.contains("6.2 ms long; at least 25 ms"), "{e}");

    let path = scratch.join("slow.wav");
    let spec = hound::WavSpec {
        channels: 1,
        sample_rate: 4_000,
        bits_per_sample: 16,
        sample_format: hound::SampleFormat::Int,
    };
    let mut w = hound::WavWriter::create(&path, spec).unwrap();
    for _ in 0..4_000 {
        w.write_sample(0i16).unwrap();
    }
    w.finalize().unwrap();
    assert!(AudioClip::load(&path)
        .unwrap_err()
        .to_string()
        .contains("4000 Hz is outside the supported 8000–192000 Hz"));
}

#[test]
fn flac_fixture_decodes_to_the_same_samples_as_its_wav() {
    let scratch = Scratch::new("audio");
    // tests/data/speech/espeak_fox_16k.flac is the WAV beside it through `ffmpeg -c:a flac` (lossless).
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/data/speech");
    let flac = AudioClip::load(dir.join("espeak_fox_16k.flac")).unwrap();
    let wav = AudioClip::load(dir.join("espeak_fox_16k.wav")).unwrap();
    assert_eq!(flac.samples().len(), wav.samples().len());
    let err = flac
        .samples()
        .iter()
        .zip(wav.samples())
        .map(|(a, b)| (a - b).abs())
        .fold(0.0f32, f32::max);
    assert!(err < 1e-6, "FLAC and WAV differ by {err}");
    let mut bad = std::fs::read(dir.join("espeak_fox_16k.flac")).unwrap();
    bad.truncate(bad.len() / 2);
    assert!(error_for(&scratch, "half.flac", &bad).contains("FLAC"));
}

#[test]
fn flac_decodes_when_the_shared_recording_is_present() {
    let scratch = Scratch::new("audio");
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/data/real_speech/mfa_michael.flac");
    if !p.exists() {
        return gdp_core::testing::not_run(
            "FLAC of the shared recording",
            &format!(
                "{} is absent (../shared is not beside the checkout)",
                p.display()
            ),
        );
    }
    let clip = AudioClip::load(&p).unwrap();
    assert!(clip.duration_secs() > 1.0);
    let rms =
        (clip.samples().iter().map(|v| v * v).sum::<f32>() / clip.samples().len() as f32).sqrt();
    assert!(rms > 1e-3, "real speech has energy, got rms {rms}");
    let mut bad = std::fs::read(&p).unwrap();
    bad.truncate(bad.len() / 2);
    assert!(error_for(&scratch, "half.flac", &bad).contains("FLAC"));
}

/// `ffmpeg -i WAV ARGS OUT`, or `None` (reported as not run) where ffmpeg is absent and the clients
/// are not required.
fn ffmpeg_encode(wav: &std::path::Path, out: &std::path::Path, args: &[&str]) -> Option<()> {
    let run = std::process::Command::new("ffmpeg")
        .args(["-loglevel", "error", "-y", "-i"])
        .arg(wav)
        .args(args)
        .arg(out)
        .status();
    match run {
        Ok(s) if s.success() => Some(()),
        Ok(s) => panic!("ffmpeg {args:?} -> {}: {s}", out.display()),
        Err(e) => {
            gdp_core::testing::client_missing(
                "MP3/M4A/Ogg decoding",
                &format!("no ffmpeg to encode the clips ({e})"),
            );
            None
        }
    }
}

#[test]
fn mp3_m4a_and_ogg_vorbis_decode_to_the_speech_of_the_wav() {
    let scratch = Scratch::new("audio");
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/data/speech");
    let wav_path = dir.join("espeak_fox_16k.wav");
    let wav = AudioClip::load(&wav_path).unwrap();
    for (name, args) in [
        ("fox.mp3", &["-c:a", "libmp3lame", "-b:a", "64k"][..]),
        ("fox.m4a", &["-c:a", "aac", "-b:a", "64k"][..]),
        ("fox.ogg", &["-c:a", "libvorbis", "-q:a", "4"][..]),
        // A stereo 44.1 kHz MP3, as most music players write them.
        (
            "fox_stereo_44k.mp3",
            &["-ac", "2", "-ar", "44100", "-c:a", "libmp3lame"][..],
        ),
    ] {
        let path = scratch.join(name);
        if ffmpeg_encode(&wav_path, &path, args).is_none() {
            return;
        }
        let clip = AudioClip::load(&path).unwrap_or_else(|e| panic!("{name}: {e}"));
        // Lossy codecs pad the start and end by a frame or two (MP3's 1152 samples, AAC's 1024).
        let pad = (clip.samples().len() as f64 - wav.samples().len() as f64) / 16.0;
        assert!(
            (-5.0..=120.0).contains(&pad),
            "{name}: {pad:.1} ms longer than the WAV"
        );
        // The same speech: the best correlation over the codec's delay (0–150 ms).
        let best = (0..2_400)
            .map(|lag| correlation(&clip.samples()[lag..], wav.samples()))
            .fold(f64::MIN, f64::max);
        assert!(best > 0.95, "{name}: correlation with the WAV {best:.3}");
    }
    // Ogg Opus is named, not mistaken for garbage.
    let opus = scratch.join("fox.opus");
    if ffmpeg_encode(&wav_path, &opus, &["-c:a", "libopus"]).is_some() {
        let e = AudioClip::load(&opus).unwrap_err().to_string();
        assert!(e.contains("Opus") && e.contains("fox.opus"), "{e}");
    }
    // A truncated MP3 still decodes what it holds or names the file; never a panic.
    let mut half = std::fs::read(scratch.join("fox.mp3")).unwrap();
    half.truncate(half.len() / 2);
    let path = scratch.join("half.mp3");
    std::fs::write(&path, half).unwrap();
    match AudioClip::load(&path) {
        Ok(clip) => assert!(clip.duration_secs() < wav.duration_secs() * 0.6),
        Err(e) => assert!(e.to_string().contains("half.mp3"), "{e}"),
    }
}

fn correlation(a: &[f32], b: &[f32]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mean = |x: &[f32]| x.iter().map(|&v| f64::from(v)).sum::<f64>() / n as f64;
    let (ma, mb) = (mean(a), mean(b));
    let (mut ab, mut aa, mut bb) = (0.0, 0.0, 0.0);
    for (&x, &y) in a.iter().zip(b) {
        let (x, y) = (f64::from(x) - ma, f64::from(y) - mb);
        ab += x * y;
        aa += x * x;
        bb += y * y;
    }
    ab / (aa * bb).sqrt()
}

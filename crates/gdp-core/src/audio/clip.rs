//! `AudioClip`: speech as f32 mono samples at 16 kHz, decoded from WAV (hound), FLAC (claxon), or
//! MP3, M4A/AAC and Ogg Vorbis (symphonia, [`super::compressed`]), mixed down and resampled; never
//! silently truncated.

use std::io::{BufReader, Read};
use std::path::{Path, PathBuf};

use crate::error::{GdpError, Result};

use super::resample::resample;

/// Mono speech at [`AudioClip::SAMPLE_RATE_HZ`].
#[derive(Debug, Clone, PartialEq)]
pub struct AudioClip {
    samples: Vec<f32>,
    /// The file it came from (or a description), for messages.
    pub source: PathBuf,
}

/// Sample rates accepted from files (and from `gdp stream`'s PCM).
pub const MIN_RATE_HZ: u32 = 8_000;
pub const MAX_RATE_HZ: u32 = 192_000;

impl AudioClip {
    /// The rate every clip is converted to (Whisper's).
    pub const SAMPLE_RATE_HZ: u32 = 16_000;
    /// The shortest usable clip: one 25 ms analysis window.
    pub const MIN_SAMPLES: usize = 400;

    /// Decodes a WAV (8/16/24/32-bit integer or 32-bit float PCM), FLAC, MP3, M4A/AAC or Ogg
    /// Vorbis file, any channel count, any rate from 8 to 192 kHz. The format is read from the
    /// file's first bytes, not its name.
    pub fn load(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let bytes = std::fs::read(path).map_err(|e| GdpError::io(path, e))?;
        let bad = |msg: String| GdpError::Audio {
            path: path.to_path_buf(),
            msg,
        };
        if bytes.is_empty() {
            return Err(bad("the file is empty".into()));
        }
        let (interleaved, channels, rate) = if bytes.starts_with(b"fLaC") {
            decode_flac(&bytes).map_err(bad)?
        } else if bytes.starts_with(b"RIFF") || bytes.starts_with(b"RIFX") {
            decode_wav(&bytes).map_err(bad)?
        } else if super::compressed::looks_compressed(&bytes) {
            super::compressed::decode(bytes).map_err(bad)?
        } else {
            return Err(bad(
                "not a WAV, FLAC, MP3, M4A/AAC or Ogg Vorbis file (none of their headers)".into(),
            ));
        };
        if !(MIN_RATE_HZ..=MAX_RATE_HZ).contains(&rate) {
            return Err(bad(format!(
                "sample rate {rate} Hz is outside the supported {MIN_RATE_HZ}–{MAX_RATE_HZ} Hz"
            )));
        }
        if channels == 0 {
            return Err(bad("zero channels".into()));
        }
        let channels = channels as usize;
        if interleaved.len() % channels != 0 {
            return Err(bad(format!(
                "{} samples do not divide into {channels} channels: the file is truncated",
                interleaved.len()
            )));
        }
        let mono: Vec<f32> = interleaved
            .chunks_exact(channels)
            .map(|f| f.iter().sum::<f32>() / channels as f32)
            .collect();
        Self::from_samples(mono, rate, path)
    }

    /// Mono samples at `rate_hz`, resampled to 16 kHz; rejects non-finite samples and clips
    /// shorter than one analysis window.
    pub fn from_samples(
        samples: Vec<f32>,
        rate_hz: u32,
        source: impl Into<PathBuf>,
    ) -> Result<Self> {
        let source = source.into();
        let bad = |msg: String| GdpError::Audio {
            path: source.clone(),
            msg,
        };
        if let Some(i) = samples.iter().position(|s| !s.is_finite()) {
            return Err(bad(format!(
                "sample {i} (at {:.3} s) is {}",
                i as f64 / rate_hz as f64,
                samples[i]
            )));
        }
        if rate_hz == 0 {
            return Err(bad("sample rate 0".into()));
        }
        let samples = resample(&samples, rate_hz, Self::SAMPLE_RATE_HZ);
        if samples.len() < Self::MIN_SAMPLES {
            return Err(bad(format!(
                "the clip is {:.1} ms long; at least {} ms of audio is needed",
                samples.len() as f64 * 1000.0 / Self::SAMPLE_RATE_HZ as f64,
                Self::MIN_SAMPLES * 1000 / Self::SAMPLE_RATE_HZ as usize
            )));
        }
        Ok(Self { samples, source })
    }

    /// `[n]` samples at 16 kHz, nominally in [-1, 1].
    pub fn samples(&self) -> &[f32] {
        &self.samples
    }

    pub fn duration_secs(&self) -> f64 {
        self.samples.len() as f64 / Self::SAMPLE_RATE_HZ as f64
    }

    /// Samples `[start, end)` in seconds, clamped to the clip, as a new clip.
    pub fn slice_secs(&self, start_secs: f64, end_secs: f64) -> Result<Self> {
        let at =
            |s: f64| ((s.max(0.0) * Self::SAMPLE_RATE_HZ as f64) as usize).min(self.samples.len());
        Self::from_samples(
            self.samples[at(start_secs)..at(end_secs)].to_vec(),
            Self::SAMPLE_RATE_HZ,
            self.source.clone(),
        )
    }
}

use super::compressed::Decoded;

fn decode_wav(bytes: &[u8]) -> std::result::Result<Decoded, String> {
    let reader =
        hound::WavReader::new(BufReader::new(bytes)).map_err(|e| format!("bad WAV header: {e}"))?;
    let spec = reader.spec();
    let expected = reader.len() as usize;
    let samples: Vec<f32> = match (spec.sample_format, spec.bits_per_sample) {
        (hound::SampleFormat::Float, 32) => collect(reader.into_samples::<f32>(), expected, |v| v)?,
        (hound::SampleFormat::Int, bits @ (8 | 16 | 24 | 32)) => {
            let scale = 1.0 / (1u64 << (bits - 1)) as f32;
            collect(reader.into_samples::<i32>(), expected, |v| v as f32 * scale)?
        }
        (format, bits) => return Err(format!("unsupported sample format: {bits}-bit {format:?}")),
    };
    Ok((samples, spec.channels, spec.sample_rate))
}

fn collect<T, R: Read>(
    samples: hound::WavIntoSamples<R, T>,
    expected: usize,
    to_f32: impl Fn(T) -> f32,
) -> std::result::Result<Vec<f32>, String>
where
    T: hound::Sample,
{
    let mut out = Vec::with_capacity(expected);
    for s in samples {
        match s {
            Ok(v) => out.push(to_f32(v)),
            Err(e) => {
                return Err(format!(
                    "truncated or corrupt after {} of {expected} samples: {e}",
                    out.len()
                ))
            }
        }
    }
    if out.len() != expected {
        return Err(format!(
            "truncated: the header announces {expected} samples, the file holds {}",
            out.len()
        ));
    }
    Ok(out)
}

fn decode_flac(bytes: &[u8]) -> std::result::Result<Decoded, String> {
    let mut reader = claxon::FlacReader::new(bytes).map_err(|e| format!("bad FLAC stream: {e}"))?;
    let info = reader.streaminfo();
    let scale = 1.0 / (1u64 << (info.bits_per_sample - 1)) as f32;
    let mut out = Vec::new();
    for s in reader.samples() {
        out.push(
            s.map_err(|e| format!("corrupt FLAC data after {} samples: {e}", out.len()))? as f32
                * scale,
        );
    }
    if let Some(total) = info.samples {
        let expected = total as usize * info.channels as usize;
        if out.len() != expected {
            return Err(format!(
                "truncated: the header announces {expected} samples, the file holds {}",
                out.len()
            ));
        }
    }
    Ok((out, info.channels as u16, info.sample_rate))
}

//! The front-end half of a stream: 16 kHz samples in, encoder passes out (see [`StreamConfig`]):
//! every `hop` feature frames, the front-end's rows for the last `context + hop + right` frames of
//! audio, and at the end one pass over the stream's last window. A pass's rows start where the
//! caller will read from (Whisper's last block then computes only those; every row still attends
//! over the whole pass).

use std::sync::Arc;

use ndarray::Array2;

use super::config::{StreamConfig, SAMPLES_PER_FEATURE};
use super::mel_cache::MelCache;
use super::stem_cache::StemCache;
use crate::audio::AudioClip;
use crate::error::{GdpError, Result};
use crate::features::mel::whisper_normalise;
use crate::features::{FrontEnd, WhisperEncoder};

/// The front-end as the stream runs it. Whisper's log-mel is normalised to the loudest mel value
/// heard so far (offline Whisper uses the clip's, which a live stream cannot know); other
/// front-ends see each window as a clip.
#[derive(Clone)]
pub enum StreamFrontEnd {
    Whisper(Arc<WhisperEncoder>),
    Clipwise(Arc<dyn FrontEnd>),
}

impl StreamFrontEnd {
    pub fn dim(&self) -> usize {
        match self {
            Self::Whisper(w) => w.dim(),
            Self::Clipwise(f) => f.dim(),
        }
    }
}

/// One encoder pass over the audio of feature frames `start .. end`: the front-end's rows for
/// frames `first_row .. end`.
#[derive(Debug, Clone)]
pub struct EncoderPass {
    pub start: usize,
    pub end: usize,
    /// The first feature frame `rows` holds (`start ≤ first_row < end`).
    pub first_row: usize,
    /// `[end − first_row, D]`
    pub rows: Array2<f32>,
    /// Whether this is the pass over the stream's end (after `finish`).
    pub last: bool,
}

impl EncoderPass {
    /// Row of absolute feature frame `j` (clamped into the rows held).
    pub fn row(&self, j: usize) -> ndarray::ArrayView1<'_, f32> {
        self.rows
            .row(j.saturating_sub(self.first_row).min(self.rows.nrows() - 1))
    }
}

pub struct PassStream {
    front_end: StreamFrontEnd,
    config: StreamConfig,
    /// The loudest log10 mel value so far (Whisper).
    peak_log_mel: f32,
    /// 16 kHz samples, `samples[0]` being absolute sample `samples_offset`.
    samples: Vec<f32>,
    samples_offset: usize,
    received: usize,
    finished: bool,
    /// End (feature frames) of the last pass made; 0 before the first.
    last_end: usize,
    /// Whisper's log10 mel frames and stem rows of the last pass, reused by the next.
    mel: MelCache,
    stem: StemCache,
}

impl PassStream {
    pub fn new(front_end: StreamFrontEnd, config: StreamConfig) -> Self {
        Self {
            front_end,
            config,
            peak_log_mel: f32::NEG_INFINITY,
            samples: Vec::new(),
            samples_offset: 0,
            received: 0,
            finished: false,
            last_end: 0,
            mel: MelCache::default(),
            stem: StemCache::default(),
        }
    }

    pub fn dim(&self) -> usize {
        self.front_end.dim()
    }

    /// Samples held now: at most one encoder window, whatever the stream's length.
    pub fn buffered_samples(&self) -> usize {
        self.samples.len()
    }

    /// Feature frames of the whole stream, once it has ended (as many as the offline front-end makes).
    pub fn total_features(&self) -> Option<usize> {
        self.finished
            .then(|| (self.received / (SAMPLES_PER_FEATURE / 2)).div_ceil(2))
    }

    /// Adds samples; their passes then come from [`PassStream::next_pass`].
    pub fn push(&mut self, samples: &[f32]) -> Result<()> {
        if self.finished {
            return Err(GdpError::StreamState(
                "push after finish: the stream has ended".into(),
            ));
        }
        if let Some(i) = samples.iter().position(|s| !s.is_finite()) {
            return Err(GdpError::Audio {
                path: "stream".into(),
                msg: format!("sample {} is {}", self.received + i, samples[i]),
            });
        }
        self.samples.extend_from_slice(samples);
        self.received += samples.len();
        Ok(())
    }

    /// End (feature frames) of the next pass.
    fn next_end(&self) -> usize {
        self.last_end + self.config.hop_frames
    }

    /// Whether the next pass's audio has arrived (before the stream's end).
    pub fn pass_due(&self) -> bool {
        !self.finished && self.next_end() * SAMPLES_PER_FEATURE <= self.received
    }

    /// The next pass whose audio has arrived, with rows from feature frame `first_row` on (clamped
    /// into the pass); `None` until the next hop of audio is in.
    pub fn next_pass(&mut self, first_row: usize) -> Result<Option<EncoderPass>> {
        if !self.pass_due() {
            return Ok(None);
        }
        self.encode(self.next_end(), first_row, false).map(Some)
    }

    /// Ends the stream; its last pass then comes from [`PassStream::last_pass`].
    pub fn finish(&mut self) -> Result<()> {
        if self.finished {
            return Err(GdpError::StreamState(
                "finish after finish: the stream has ended".into(),
            ));
        }
        self.finished = true;
        if self.received < AudioClip::MIN_SAMPLES {
            return Err(GdpError::Audio {
                path: "stream".into(),
                msg: format!(
                    "{} samples; at least {} are needed",
                    self.received,
                    AudioClip::MIN_SAMPLES
                ),
            });
        }
        Ok(())
    }

    /// After [`PassStream::finish`], the pass over the stream's last window (again, if the last
    /// pass made ended there), with rows from `first_row` on.
    pub fn last_pass(&mut self, first_row: usize) -> Result<EncoderPass> {
        let total = self.total_features().ok_or_else(|| {
            GdpError::StreamState("last pass before finish: the stream has not ended".into())
        })?;
        self.encode(total, first_row, true)
    }

    /// The pass over feature frames `end − window .. end` (from 0 at the stream's start), rows
    /// from `first_row` on. Encoding the same window twice gives the same rows (its values are in
    /// the running peak).
    fn encode(&mut self, end: usize, first_row: usize, last: bool) -> Result<EncoderPass> {
        let start = end.saturating_sub(self.config.window_frames());
        let first_row = first_row.clamp(start, end - 1);
        let segment = &self.samples[start * SAMPLES_PER_FEATURE - self.samples_offset
            ..(end * SAMPLES_PER_FEATURE).min(self.received) - self.samples_offset];
        // Rows skipped at the pass's start (the front-end's last row is always kept).
        let mut skip = first_row - start;
        let rows = match &self.front_end {
            StreamFrontEnd::Whisper(whisper) => {
                let mut mel = self
                    .mel
                    .log10_mel(whisper, segment, start * SAMPLES_PER_FEATURE)?;
                self.peak_log_mel = mel.fold(self.peak_log_mel, |a, &b| a.max(b));
                whisper_normalise(&mut mel, self.peak_log_mel);
                skip = skip.min(mel.nrows().div_ceil(2).saturating_sub(1));
                let stem = self
                    .stem
                    .rows(whisper, mel.view(), start, self.peak_log_mel)?;
                whisper.encode_stem_from(stem, skip)?
            }
            StreamFrontEnd::Clipwise(f) => {
                let frames = f
                    .features(&AudioClip::from_samples(
                        segment.to_vec(),
                        AudioClip::SAMPLE_RATE_HZ,
                        "stream",
                    )?)?
                    .frames;
                skip = skip.min(frames.nrows().saturating_sub(1));
                frames.slice_move(ndarray::s![skip.., ..])
            }
        };
        self.last_end = end;
        // Keep the samples the next pass (or the last, over the same window) reads from on.
        let keep = end.saturating_sub(self.config.window_frames()) * SAMPLES_PER_FEATURE;
        let drop = keep.clamp(self.samples_offset, self.received) - self.samples_offset;
        self.samples.drain(..drop);
        self.samples_offset += drop;
        Ok(EncoderPass {
            start,
            end,
            first_row: start + skip,
            rows,
            last,
        })
    }
}

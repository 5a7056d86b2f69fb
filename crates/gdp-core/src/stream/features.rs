//! The front-end half of a stream: 16 kHz samples in, final 50 fps feature rows out, hop by hop
//! (see [`StreamConfig`]). `StreamingWhisper` is the same computation as an offline front-end
//! (`whisper-tiny.en-stream`), so a model trained on it sees identical features offline and live.

use std::sync::Arc;

use ndarray::Array2;

use super::config::{StreamConfig, SAMPLES_PER_FEATURE};
use crate::audio::AudioClip;
use crate::error::{GdpError, Result};
use crate::features::mel::whisper_normalise;
use crate::features::{FrontEnd, SpeechFeatures, WhisperEncoder};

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

pub struct FeatureStream {
    front_end: StreamFrontEnd,
    config: StreamConfig,
    /// The loudest log10 mel value so far (Whisper).
    peak_log_mel: f32,
    /// 16 kHz samples, `samples[0]` being absolute sample `samples_offset`.
    samples: Vec<f32>,
    samples_offset: usize,
    received: usize,
    finished: bool,
    next_block: usize,
}

impl FeatureStream {
    pub fn new(front_end: StreamFrontEnd, config: StreamConfig) -> Self {
        Self {
            front_end,
            config,
            peak_log_mel: f32::NEG_INFINITY,
            samples: Vec::new(),
            samples_offset: 0,
            received: 0,
            finished: false,
            next_block: 0,
        }
    }

    pub fn dim(&self) -> usize {
        self.front_end.dim()
    }

    /// Samples held now: at most one encoder window, whatever the stream's length.
    pub fn buffered_samples(&self) -> usize {
        self.samples.len()
    }

    pub fn received(&self) -> usize {
        self.received
    }

    /// Feature frames of the whole stream, once it has ended (as many as the offline front-end makes).
    pub fn total_features(&self) -> Option<usize> {
        self.finished
            .then(|| (self.received / (SAMPLES_PER_FEATURE / 2)).div_ceil(2))
    }

    /// Adds samples; returns the feature rows `[k, D]` that became final.
    pub fn push(&mut self, samples: &[f32]) -> Result<Array2<f32>> {
        if self.finished {
            return Err(GdpError::Config(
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
        self.encode_ready()
    }

    /// Ends the stream: the rows still owed, the end of the audio standing in for the future.
    pub fn finish(&mut self) -> Result<Array2<f32>> {
        if self.finished {
            return Ok(Array2::zeros((0, self.dim())));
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
        self.encode_ready()
    }

    /// Runs the front-end for every hop whose window has arrived.
    fn encode_ready(&mut self) -> Result<Array2<f32>> {
        let hop = self.config.hop_frames;
        let mut rows: Vec<f32> = Vec::new();
        loop {
            let first = self.next_block * hop;
            let total = self.total_features();
            if total.is_some_and(|t| first >= t) {
                break;
            }
            let last = (first + hop).min(total.unwrap_or(usize::MAX));
            let window_end = (first + hop + self.config.right_frames) * SAMPLES_PER_FEATURE;
            if total.is_none() && self.received < window_end {
                break;
            }
            let window_end = window_end.min(self.received);
            let window_start =
                first.saturating_sub(self.config.context_frames) * SAMPLES_PER_FEATURE;
            let segment =
                &self.samples[window_start - self.samples_offset..window_end - self.samples_offset];
            let feats = match &self.front_end {
                StreamFrontEnd::Whisper(whisper) => {
                    let mut mel = whisper.log10_mel(segment);
                    self.peak_log_mel = mel.fold(self.peak_log_mel, |a, &b| a.max(b));
                    whisper_normalise(&mut mel, self.peak_log_mel);
                    whisper.encode_mel(mel.view())?
                }
                StreamFrontEnd::Clipwise(f) => {
                    f.features(&AudioClip::from_samples(
                        segment.to_vec(),
                        AudioClip::SAMPLE_RATE_HZ,
                        "stream",
                    )?)?
                    .frames
                }
            };
            let local = first - window_start / SAMPLES_PER_FEATURE;
            for j in local..local + (last - first) {
                rows.extend(feats.row(j.min(feats.nrows() - 1)).iter());
            }
            self.next_block += 1;
        }
        // Keep the samples the next window reads from on.
        let keep = (self.next_block * hop).saturating_sub(self.config.context_frames)
            * SAMPLES_PER_FEATURE;
        let drop = keep.clamp(self.samples_offset, self.received) - self.samples_offset;
        self.samples.drain(..drop);
        self.samples_offset += drop;
        let dim = self.dim();
        Ok(Array2::from_shape_vec((rows.len() / dim, dim), rows).expect("whole rows"))
    }
}

/// Whisper tiny.en as a stream computes it, as an offline front-end, so a model can be trained on
/// exactly the features a stream gives it. Its name carries the window: `whisper-tiny.en-stream` is
/// [`StreamConfig::DEFAULT`], any other window is `whisper-tiny.en-stream-c<ms>-h<ms>-r<ms>`
/// (context, hop, right context), e.g. `whisper-tiny.en-stream-c500-h60-r100`.
pub struct StreamingWhisper {
    encoder: Arc<WhisperEncoder>,
    config: StreamConfig,
    name: String,
}

impl StreamingWhisper {
    pub const NAME: &'static str = "whisper-tiny.en-stream";

    pub fn new(encoder: WhisperEncoder, config: StreamConfig) -> Self {
        Self {
            encoder: Arc::new(encoder),
            name: Self::name_for(config),
            config,
        }
    }

    /// The front-end name of features streamed with `config`.
    pub fn name_for(config: StreamConfig) -> String {
        if config == StreamConfig::DEFAULT {
            return Self::NAME.to_string();
        }
        let ms = |frames: usize| frames * 1000 / super::config::FEATURE_FPS as usize;
        format!(
            "{}-c{}-h{}-r{}",
            Self::NAME,
            ms(config.context_frames),
            ms(config.hop_frames),
            ms(config.right_frames)
        )
    }

    /// The window a streaming front-end's name stands for; `None` for any other name (or a window
    /// that is not whole 20 ms frames, or not a valid stream window).
    pub fn config_from_name(name: &str) -> Option<StreamConfig> {
        let rest = name.strip_prefix(Self::NAME)?;
        if rest.is_empty() {
            return Some(StreamConfig::DEFAULT);
        }
        let mut secs = [0.0; 3];
        let mut parts = rest.strip_prefix('-')?.split('-');
        for (slot, key) in secs.iter_mut().zip(['c', 'h', 'r']) {
            let ms: u32 = parts.next()?.strip_prefix(key)?.parse().ok()?;
            if !ms.is_multiple_of(20) {
                return None;
            }
            *slot = f64::from(ms) / 1e3;
        }
        if parts.next().is_some() {
            return None;
        }
        let config = StreamConfig::from_secs(secs[0], secs[1], secs[2]).ok()?;
        (Self::name_for(config) == name).then_some(config)
    }
}

impl FrontEnd for StreamingWhisper {
    fn name(&self) -> &str {
        &self.name
    }

    fn dim(&self) -> usize {
        self.encoder.dim()
    }

    fn features(&self, clip: &AudioClip) -> Result<SpeechFeatures> {
        let mut stream = FeatureStream::new(
            StreamFrontEnd::Whisper(Arc::clone(&self.encoder)),
            self.config,
        );
        let mut rows = stream.push(clip.samples())?;
        let tail = stream.finish()?;
        rows.append(ndarray::Axis(0), tail.view())
            .expect("same width");
        SpeechFeatures::new(
            rows,
            super::config::FEATURE_FPS as f32,
            clip.source.display().to_string(),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_streaming_front_end_name_carries_its_window() {
        let name = StreamingWhisper::name_for(StreamConfig::RIGHT_100_MS);
        assert_eq!(name, "whisper-tiny.en-stream-c500-h60-r100");
        assert_eq!(
            StreamingWhisper::config_from_name(&name),
            Some(StreamConfig::RIGHT_100_MS)
        );
        assert_eq!(
            StreamingWhisper::config_from_name(StreamingWhisper::NAME),
            Some(StreamConfig::DEFAULT)
        );
        for bad in [
            "whisper-tiny.en",
            "whisper-tiny.en-stream-",
            "whisper-tiny.en-stream-c500-h60",
            "whisper-tiny.en-stream-c500-h0-r100",
            "whisper-tiny.en-stream-c500-h60-r100-x",
            "whisper-tiny.en-stream-c510-h60-r100",
            "whisper-tiny.en-stream-h60-c500-r100",
            "whisper-tiny.en-stream-c0500-h60-r100",
        ] {
            assert_eq!(StreamingWhisper::config_from_name(bad), None, "{bad}");
        }
    }
}

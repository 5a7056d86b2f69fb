//! How the stream cuts the speech for the front-end, and the look-ahead that follows from it.
//!
//! Whisper's encoder attends over its whole input, so a live stream cannot encode "the clip": every
//! `hop` of new feature frames is encoded in a window with `context` frames of the past before it
//! and `right` frames of the future after it, and only the hop's frames are kept. The other
//! waits are fixed by the model: the 50 → 60 fps interpolation reads one feature frame ahead, and
//! GdpNet's window reads `GdpNetConfig::future_frames` animation frames ahead of the frame it
//! animates (W/2 − 1 for the paper's centred window).

use crate::error::{GdpError, Result};

/// Audio samples per front-end frame (16 kHz, 50 fps).
pub const SAMPLES_PER_FEATURE: usize = 320;
pub const SAMPLE_RATE_HZ: f64 = 16_000.0;
pub const FEATURE_FPS: f64 = 50.0;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StreamConfig {
    /// Past feature frames each encoder window sees before its hop.
    pub context_frames: usize,
    /// Feature frames made final per encoder pass.
    pub hop_frames: usize,
    /// Future feature frames each encoder window sees after its hop.
    pub right_frames: usize,
}

impl StreamConfig {
    /// 0.5 s of context, 60 ms hops, no right context: 197 ms of look-ahead for a W = 16 model, and
    /// an encoder pass of 0.56 s per 60 ms of speech (docs/results.md, "Streaming", has the
    /// measurements). The default model is trained on features computed exactly so.
    pub const DEFAULT: Self = Self {
        context_frames: 25,
        hop_frames: 3,
        right_frames: 0,
    };

    /// 0.5 s of context, 60 ms hops and 100 ms of right context: with a GdpNet window reading one
    /// frame ahead, 197 ms of look-ahead, the encoder seeing 100 ms past the frames it makes final.
    pub const RIGHT_100_MS: Self = Self {
        context_frames: 25,
        hop_frames: 3,
        right_frames: 5,
    };

    /// From seconds (rounded to 20 ms frames); errors unless hop > 0 and the window fits Whisper's 30 s.
    pub fn from_secs(context_s: f64, hop_s: f64, right_s: f64) -> Result<Self> {
        let frames = |s: f64| (s * FEATURE_FPS).round().max(0.0) as usize;
        let c = Self {
            context_frames: frames(context_s),
            hop_frames: frames(hop_s),
            right_frames: frames(right_s),
        };
        let finite = context_s.is_finite() && hop_s.is_finite() && right_s.is_finite();
        if !finite || c.hop_frames == 0 || c.context_frames + c.hop_frames + c.right_frames > 1500 {
            return Err(GdpError::Config(format!(
                "stream window: context {context_s} s, hop {hop_s} s, right {right_s} s: need a hop of at least 20 ms and a window of at most 30 s"
            )));
        }
        Ok(c)
    }

    /// The last audio sample (exclusive, 16 kHz) the encoder pass that makes feature `j` final reads.
    pub fn samples_for_feature(&self, j: usize) -> usize {
        let block_end = (j / self.hop_frames + 1) * self.hop_frames;
        (block_end + self.right_frames) * SAMPLES_PER_FEATURE
    }

    /// The algorithmic look-ahead for a model whose window reads `future_frames` animation frames
    /// ahead at `fps`: the most audio, in seconds, that must have arrived after a frame's time
    /// before that frame can be emitted.
    pub fn lookahead_secs(&self, future_frames: usize, fps: f64) -> f64 {
        let step = FEATURE_FPS / fps;
        // One period of the 50/60 fps pattern and of the hop, in steady state (past the clip start).
        (600..1200)
            .map(|i| {
                let last_anim = i + future_frames;
                let last_feature = (last_anim as f64 * step).floor() as usize + 1;
                self.samples_for_feature(last_feature) as f64 / SAMPLE_RATE_HZ - i as f64 / fps
            })
            .fold(0.0, f64::max)
    }
}

impl Default for StreamConfig {
    fn default() -> Self {
        Self::DEFAULT
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_look_ahead_is_under_200_ms_for_gdpnet() {
        let ms = StreamConfig::DEFAULT.lookahead_secs(7, 60.0) * 1e3;
        assert!(ms <= 200.0 && ms > 150.0, "{ms} ms");
        // A longer hop waits longer.
        assert!(
            StreamConfig {
                hop_frames: 5,
                ..StreamConfig::DEFAULT
            }
            .lookahead_secs(7, 60.0)
                * 1e3
                > ms + 30.0
        );
        assert!(StreamConfig::from_secs(1.0, 0.0, 0.02).is_err());
        assert_eq!(
            StreamConfig::from_secs(0.5, 0.06, 0.0).unwrap(),
            StreamConfig::DEFAULT
        );
    }

    #[test]
    fn a_window_one_frame_ahead_leaves_100_ms_of_right_context_within_200_ms() {
        let ms = StreamConfig::RIGHT_100_MS.lookahead_secs(1, 60.0) * 1e3;
        assert!(ms <= 200.0 && ms > 180.0, "{ms} ms");
        // Each future frame of GdpNet's window is one animation frame more.
        let ms2 = StreamConfig::RIGHT_100_MS.lookahead_secs(2, 60.0) * 1e3;
        assert!((ms2 - ms - 1e3 / 60.0).abs() < 20.0, "{ms} → {ms2} ms");
    }
}

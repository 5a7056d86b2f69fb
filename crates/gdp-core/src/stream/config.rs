//! How the stream cuts the speech for the front-end, and the look-ahead that follows from it.
//!
//! Whisper's encoder attends over its whole input, so a live stream cannot encode "the clip": every
//! `hop` feature frames it encodes the last `context + hop + right` frames of audio (one *pass*),
//! and an animation frame is made from the first pass that reaches `right` frames past the last
//! feature its GdpNet window reads — every row of the window from that one pass, so each frame's
//! features are the freshest encoding of them. The other waits are fixed by the model: the
//! 50 → 60 fps interpolation reads one feature frame ahead, and GdpNet's window reads
//! `GdpNetConfig::future_frames` animation frames ahead of the frame it animates (W/2 − 1 for the
//! paper's centred window).

use crate::error::{GdpError, Result};
use crate::features::{resample_position, resample_step};

/// Audio samples per front-end frame (16 kHz, 50 fps).
pub const SAMPLES_PER_FEATURE: usize = 320;
pub const SAMPLE_RATE_HZ: f64 = 16_000.0;
pub const FEATURE_FPS: f64 = 50.0;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StreamConfig {
    /// Feature frames of each pass before its hop.
    pub context_frames: usize,
    /// Feature frames between passes.
    pub hop_frames: usize,
    /// Feature frames a pass must reach past the last one a frame's window reads.
    pub right_frames: usize,
}

impl StreamConfig {
    /// 1 s of context, 60 ms hops, no right context: 197 ms of look-ahead for the default model's
    /// W = 16 window (seven frames ahead), an encoder pass over 1.06 s of audio every 60 ms. As
    /// close to the offline animation as 40 ms hops with 20 ms of right context (the same
    /// look-ahead) at two thirds of the encoder work, which keeps a CPU without AVX-512 within a
    /// quarter of a core. The shipped streaming encoder is fine-tuned for it (docs/results.md,
    /// "Streaming").
    pub const DEFAULT: Self = Self {
        context_frames: 50,
        hop_frames: 3,
        right_frames: 0,
    };

    /// Front-end names of stream windows start so (`whisper-tiny.en-stream-c1000-h60-r0`).
    pub const NAME_PREFIX: &'static str = "whisper-tiny.en-stream";

    /// From seconds (rounded to 20 ms frames); errors unless hop > 0 and the window fits Whisper's 30 s.
    pub fn from_secs(context_s: f64, hop_s: f64, right_s: f64) -> Result<Self> {
        let frames = |s: f64| (s * FEATURE_FPS).round().max(0.0) as usize;
        let c = Self {
            context_frames: frames(context_s),
            hop_frames: frames(hop_s),
            right_frames: frames(right_s),
        };
        let finite = context_s.is_finite() && hop_s.is_finite() && right_s.is_finite();
        if !finite || c.hop_frames == 0 || c.window_frames() > 1500 {
            return Err(GdpError::Setting(format!(
                "stream window: context {context_s} s, hop {hop_s} s, right {right_s} s: need a hop of at least 20 ms and a window of at most 30 s"
            )));
        }
        Ok(c)
    }

    /// `whisper-tiny.en-stream-c<ms>-h<ms>-r<ms>` (context, hop, right context).
    pub fn name(&self) -> String {
        let ms = |frames: usize| frames * 1000 / FEATURE_FPS as usize;
        format!(
            "{}-c{}-h{}-r{}",
            Self::NAME_PREFIX,
            ms(self.context_frames),
            ms(self.hop_frames),
            ms(self.right_frames)
        )
    }

    /// The window a [`StreamConfig::name`] stands for; `None` for any other text (or a window that
    /// is not whole 20 ms frames, or not a valid stream window).
    pub fn from_name(name: &str) -> Option<Self> {
        let rest = name.strip_prefix(Self::NAME_PREFIX)?.strip_prefix('-')?;
        let mut secs = [0.0; 3];
        let mut parts = rest.split('-');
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
        let config = Self::from_secs(secs[0], secs[1], secs[2]).ok()?;
        (config.name() == name).then_some(config)
    }

    /// Feature frames one pass encodes (once the stream is that long).
    pub fn window_frames(&self) -> usize {
        self.context_frames + self.hop_frames + self.right_frames
    }

    /// The end (exclusive, in feature frames) of the first pass that reaches `right` frames past
    /// feature `last` (passes end every `hop` frames).
    pub fn pass_end(&self, last: usize) -> usize {
        (last + 1 + self.right_frames).div_ceil(self.hop_frames) * self.hop_frames
    }

    /// The algorithmic look-ahead for a model whose window reads `future_frames` animation frames
    /// ahead at `fps`: the most audio, in seconds, that must have arrived after a frame's time
    /// before that frame can be emitted.
    pub fn lookahead_secs(&self, future_frames: usize, fps: f64) -> f64 {
        // One period of the 50/60 fps pattern and of the hop, in steady state (past the clip start).
        (600..1200)
            .map(|i| {
                let last = last_feature_read(i, future_frames, fps);
                (self.pass_end(last) * SAMPLES_PER_FEATURE) as f64 / SAMPLE_RATE_HZ - i as f64 / fps
            })
            .fold(0.0, f64::max)
    }
}

/// The last feature frame (50 fps) that animation frame `frame`'s window reads, for a model at `fps`
/// whose window reads `future_frames` ahead: the upper row of the 50 → `fps` interpolation
/// (`features::resample_position`) at its newest frame.
pub fn last_feature_read(frame: usize, future_frames: usize, fps: f64) -> usize {
    let step = resample_step(FEATURE_FPS as f32, fps as f32);
    resample_position(frame + future_frames, step, None).1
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
        // A longer hop waits longer, and so does more right context.
        let longer = |c: StreamConfig| c.lookahead_secs(7, 60.0) * 1e3;
        let hop5 = StreamConfig {
            hop_frames: 5,
            ..StreamConfig::DEFAULT
        };
        assert!(longer(hop5) > ms + 30.0);
        let right2_more = StreamConfig {
            right_frames: StreamConfig::DEFAULT.right_frames + 2,
            ..StreamConfig::DEFAULT
        };
        assert!((longer(right2_more) - ms - 40.0).abs() < 1e-6);
        // Each future frame of GdpNet's window is one animation frame more (hop rounding aside).
        let ahead6 = StreamConfig::DEFAULT.lookahead_secs(6, 60.0) * 1e3;
        assert!(
            (ms - ahead6 - 1e3 / 60.0).abs() < 20.0,
            "{ahead6} → {ms} ms"
        );
        assert!(StreamConfig::from_secs(1.0, 0.0, 0.02).is_err());
        assert_eq!(
            StreamConfig::from_secs(1.0, 0.06, 0.0).unwrap(),
            StreamConfig::DEFAULT
        );
    }

    #[test]
    fn a_pass_reaches_right_frames_past_the_last_feature_read() {
        let c = StreamConfig::DEFAULT;
        assert_eq!(c.pass_end(0), 3);
        assert_eq!(c.pass_end(2), 3);
        assert_eq!(c.pass_end(3), 6);
        for last in 0..100 {
            let end = c.pass_end(last);
            assert!(
                end >= last + 1 + c.right_frames && end < last + 1 + c.right_frames + c.hop_frames
            );
            assert_eq!(end % c.hop_frames, 0);
        }
    }

    #[test]
    fn a_stream_window_name_carries_its_window() {
        let name = StreamConfig::DEFAULT.name();
        assert_eq!(name, "whisper-tiny.en-stream-c1000-h60-r0");
        assert_eq!(StreamConfig::from_name(&name), Some(StreamConfig::DEFAULT));
        for bad in [
            "whisper-tiny.en",
            "whisper-tiny.en-stream",
            "whisper-tiny.en-stream-",
            "whisper-tiny.en-stream-c500-h60",
            "whisper-tiny.en-stream-c500-h0-r100",
            "whisper-tiny.en-stream-c500-h60-r100-x",
            "whisper-tiny.en-stream-c510-h60-r100",
            "whisper-tiny.en-stream-h60-c500-r100",
            "whisper-tiny.en-stream-c0500-h60-r100",
        ] {
            assert_eq!(StreamConfig::from_name(bad), None, "{bad}");
        }
    }
}

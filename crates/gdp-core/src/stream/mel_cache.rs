//! Whisper's log10 mel for a stream's passes, each pass reusing the frames the pass before computed
//! where they are the same.
//!
//! A mel frame reads the 400 samples (25 ms) around its centre. In a pass, the frames whose 400
//! samples all lie inside its audio (frames 2 ..= (len − 200) / 160) are untouched by the
//! reflection padding at its ends, so such a frame is the same in every pass that holds it so.
//! The values are log10 before Whisper's normalisation, which the stream then applies with its
//! running peak. Only the hop's frames and a few at the ends are computed (9 of 106 with the
//! default window).

use std::ops::RangeInclusive;

use ndarray::Array2;

use super::row_cache::RowCache;
use crate::error::Result;
use crate::features::mel::N_FFT;
use crate::features::WhisperEncoder;

/// Absolute mel frames (from the stream's start) that a pass of `len` samples from mel frame
/// `first` computes without reaching its padding.
fn inner_frames(first: usize, len: usize, hop: usize) -> Option<RangeInclusive<usize>> {
    let half = N_FFT / 2;
    let (lo, hi) = (half.div_ceil(hop), len.checked_sub(half)? / hop);
    (lo <= hi && hi < len / hop).then(|| first + lo..=first + hi)
}

#[derive(Default)]
pub struct MelCache {
    rows: RowCache,
}

impl MelCache {
    /// log10 mel `[⌊len / 160⌋, n_mels]` of `segment`, the pass's audio from absolute sample
    /// `first_sample` (a multiple of Whisper's mel hop), reusing the last pass's frames.
    pub fn log10_mel(
        &mut self,
        whisper: &WhisperEncoder,
        segment: &[f32],
        first_sample: usize,
    ) -> Result<Array2<f32>> {
        let hop = whisper.mel_hop();
        debug_assert_eq!(first_sample % hop, 0);
        let first = first_sample / hop;
        self.rows.rows(
            first,
            segment.len() / hop,
            inner_frames(first, segment.len(), hop),
            0,
            |frames| Ok(whisper.log10_mel_frames(segment, frames)),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inner_frames_read_no_padding() {
        // 1.06 s: frames 2 ..= 104 of 106 (frame 105 would read past the end).
        assert_eq!(inner_frames(0, 16_960, 160), Some(2..=104));
        assert_eq!(inner_frames(30, 16_960, 160), Some(32..=134));
        // Frame f reads samples 160 f − 200 ..= 160 f + 199.
        for (first, len) in [(0, 16_960), (12, 16_999), (0, 561), (0, 560)] {
            if let Some(frames) = inner_frames(first, len, 160) {
                for f in frames {
                    let centre = 160 * (f - first);
                    assert!(centre >= 200 && centre + 200 <= len, "{f} of {len}");
                }
            }
        }
        assert_eq!(inner_frames(0, 559, 160), Some(2..=2));
        assert_eq!(inner_frames(0, 519, 160), None);
        assert_eq!(inner_frames(0, 100, 160), None);
    }
}

//! Whisper's convolution stem for a stream's passes, each pass reusing the rows the pass before
//! computed where they are the same.
//!
//! Consecutive passes overlap by all but a hop, and a stem row depends only on the five mel frames
//! around it (`WhisperEncoder::stem`). A mel frame is the same in two passes when its 25 ms of
//! audio lies inside both (not the first two or the last frame of a pass, which Whisper's
//! reflection padding reaches) and both are normalised to the same running peak. So a stem row
//! away from both passes' ends is reused; only a hop's rows and a few at the ends are computed
//! (7 of 53 with the default window): the stem is a tenth of a pass. (The reuse itself is
//! [`super::row_cache`]'s, as for the mel frames.)

use std::ops::RangeInclusive;

use ndarray::{Array2, ArrayView2};

use super::row_cache::RowCache;
use crate::error::Result;
use crate::features::WhisperEncoder;

/// Feature frames whose stem rows in a pass from feature frame `start` over `mel_frames` mel
/// frames read none of its edge mel frames (rows 2 ..= (T_mel − 4) / 2 of the pass).
fn inner_rows(start: usize, mel_frames: usize) -> Option<RangeInclusive<usize>> {
    let last = mel_frames.checked_sub(4)? / 2;
    (last >= 2).then(|| start + 2..=start + last)
}

#[derive(Default)]
pub struct StemCache {
    rows: RowCache,
}

impl StemCache {
    /// The stem rows `[⌈T_mel / 2⌉, d_model]` of the pass from feature frame `start` whose
    /// normalised mel is `mel` (normalised to `peak`), reusing the last pass's where they are the same.
    pub fn rows(
        &mut self,
        whisper: &WhisperEncoder,
        mel: ArrayView2<f32>,
        start: usize,
        peak: f32,
    ) -> Result<Array2<f32>> {
        self.rows.rows(
            start,
            mel.nrows().div_ceil(2),
            inner_rows(start, mel.nrows()),
            peak.to_bits(),
            |rows| whisper.stem(mel, rows),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inner_rows_keep_clear_of_both_ends() {
        // 106 mel frames: rows 2 ..= 51 of 53.
        assert_eq!(inner_rows(10, 106), Some(12..=61));
        assert_eq!(inner_rows(0, 105), Some(2..=50));
        assert_eq!(inner_rows(0, 8), Some(2..=2));
        assert_eq!(inner_rows(0, 7), None);
        assert_eq!(inner_rows(0, 3), None);
    }
}

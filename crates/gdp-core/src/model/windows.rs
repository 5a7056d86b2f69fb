//! The W-frame windows GdpNet reads: frame t's window covers speech frames t − P .. t − P + W − 1
//! at the animation rate (P past frames: W/2 for the paper's centred window, see
//! `GdpNetConfig::past_frames`), the first and last frame repeated beyond the clip's ends (as the
//! trainer's `data.window_index`).

use ndarray::{Array2, Array3, ArrayView2, ArrayViewMut1, ArrayViewMut2, ArrayViewMut3};

/// The frame that row `r` of frame `first`'s window holds: `first − P + r`, clamped to the clip's
/// `n_frames` (to its start only, while a stream's end is not known yet).
pub fn window_row_frame(
    first: usize,
    r: usize,
    past_frames: usize,
    n_frames: Option<usize>,
) -> usize {
    let frame = (first + r).saturating_sub(past_frames);
    n_frames.map_or(frame, |n| frame.min(n.saturating_sub(1)))
}

/// Fills `out` (`[count + W − 1, D]`) with the rows under the windows of frames
/// `first..first + count`: row r is `row_of(frame)` for [`window_row_frame`]`(first, r, …)`, so
/// window b is rows `b .. b + W`. Offline the rows are the clip's; streamed, a pass's.
pub fn fill_window_rows(
    mut out: ArrayViewMut2<f32>,
    first: usize,
    past_frames: usize,
    n_frames: Option<usize>,
    mut row_of: impl FnMut(usize, ArrayViewMut1<f32>),
) {
    for (r, row) in out.outer_iter_mut().enumerate() {
        row_of(window_row_frame(first, r, past_frames, n_frames), row);
    }
}

/// Fills `out` (`[count, W, D]`) with the windows of frames `first..first + count`, each its own
/// copy: `row_of(b, frame, row)` for window b's rows (a streamed window blends by its own frame).
pub fn fill_windows(
    mut out: ArrayViewMut3<f32>,
    first: usize,
    past_frames: usize,
    n_frames: Option<usize>,
    mut row_of: impl FnMut(usize, usize, ArrayViewMut1<f32>),
) {
    for (b, window) in out.outer_iter_mut().enumerate() {
        fill_window_rows(window, first + b, past_frames, n_frames, |frame, row| {
            row_of(b, frame, row)
        });
    }
}

/// The feature rows under the windows of frames `first..first + count` of a whole clip:
/// `[count + W − 1, D]`, laid out as [`fill_window_rows`].
pub fn window_rows(
    frames: ArrayView2<f32>,
    first: usize,
    count: usize,
    window_frames: usize,
    past_frames: usize,
) -> Array2<f32> {
    let (n, d) = frames.dim();
    let mut out = Array2::zeros((count + window_frames - 1, d));
    fill_window_rows(
        out.view_mut(),
        first,
        past_frames,
        Some(n),
        |frame, mut row| row.assign(&frames.row(frame)),
    );
    out
}

/// The windows for frames `first..first + count` of a whole clip: `[count, W, D]`, window t
/// covering frames `t − P .. t − P + W − 1`, with the first and last frame repeated beyond the
/// clip's ends.
pub fn windows(
    frames: ArrayView2<f32>,
    first: usize,
    count: usize,
    window_frames: usize,
    past_frames: usize,
) -> Array3<f32> {
    let (n, d) = frames.dim();
    let mut out = Array3::zeros((count, window_frames, d));
    fill_windows(
        out.view_mut(),
        first,
        past_frames,
        Some(n),
        |_, frame, mut row| row.assign(&frames.row(frame)),
    );
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use ndarray::Array;

    #[test]
    fn windows_are_centred_with_edge_padding() {
        let f = Array::from_shape_fn((20, 2), |(t, c)| t as f32 * (c as f32 + 1.0));
        let w = windows(f.view(), 0, 20, 16, 8);
        assert_eq!(w.dim(), (20, 16, 2));
        // frame 10: frames 2..=17
        let col: Vec<f32> = (0..16).map(|k| w[[10, k, 0]]).collect();
        assert_eq!(col, (2..18).map(|t| t as f32).collect::<Vec<_>>());
        // frame 0: eight copies of frame 0, then 1..=7
        assert_eq!(w[[0, 0, 0]], 0.0);
        assert_eq!(w[[0, 8, 0]], 0.0);
        assert_eq!(w[[0, 9, 0]], 1.0);
        // last frame: 11..=19 then repeats of 19
        assert_eq!(w[[19, 15, 0]], 19.0);
        assert_eq!(w[[19, 0, 0]], 11.0);
    }

    #[test]
    fn a_window_looking_one_frame_ahead_reaches_fourteen_back() {
        let f = Array::from_shape_fn((20, 1), |(t, _)| t as f32);
        let w = windows(f.view(), 0, 20, 16, 14);
        let col: Vec<f32> = (0..16).map(|k| w[[15, k, 0]]).collect();
        assert_eq!(col, (1..17).map(|t| t as f32).collect::<Vec<_>>());
        // The last frame sees itself, then a repeat of itself.
        assert_eq!(w[[19, 14, 0]], 19.0);
        assert_eq!(w[[19, 15, 0]], 19.0);
        assert_eq!(w[[19, 13, 0]], 18.0);
    }

    #[test]
    fn a_stream_whose_end_is_unknown_clamps_only_at_its_start() {
        assert_eq!(window_row_frame(0, 3, 8, None), 0);
        assert_eq!(window_row_frame(100, 15, 8, None), 107);
        assert_eq!(window_row_frame(100, 15, 8, Some(105)), 104);
        // The sliding rows and the windows cut from them hold the same frames.
        let f = Array::from_shape_fn((30, 1), |(t, _)| t as f32);
        let rows = window_rows(f.view(), 20, 5, 16, 8);
        let w = windows(f.view(), 20, 5, 16, 8);
        for b in 0..5 {
            for k in 0..16 {
                assert_eq!(w[[b, k, 0]], rows[[b + k, 0]]);
            }
        }
    }
}

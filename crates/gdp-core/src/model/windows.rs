//! The W-frame windows GdpNet reads: frame t's window covers speech frames t − P .. t − P + W − 1
//! at the animation rate (P past frames: W/2 for the paper's centred window, see
//! `GdpNetConfig::past_frames`), the first and last frame repeated beyond the clip's ends (as the
//! trainer's `data.window_index`).

use ndarray::{s, Array2, Array3, ArrayView2};

/// The feature rows under the windows of frames `first..first + count`: `[count + W − 1, D]`, row
/// r being frame `first − P + r` clamped to the clip (P = `past_frames`), so window b is rows
/// `b .. b + W`.
pub fn window_rows(
    frames: ArrayView2<f32>,
    first: usize,
    count: usize,
    window_frames: usize,
    past_frames: usize,
) -> Array2<f32> {
    let (n, d) = frames.dim();
    let start = first as isize - past_frames as isize;
    let mut out = Array2::zeros((count + window_frames - 1, d));
    for (r, mut row) in out.rows_mut().into_iter().enumerate() {
        row.assign(&frames.row((start + r as isize).clamp(0, n as isize - 1) as usize));
    }
    out
}

/// The windows for frames `first..first + count`: `[count, W, D]`, window t covering frames
/// `t − P .. t − P + W − 1`, with the first and last frame repeated beyond the clip's ends.
pub fn windows(
    frames: ArrayView2<f32>,
    first: usize,
    count: usize,
    window_frames: usize,
    past_frames: usize,
) -> Array3<f32> {
    let rows = window_rows(frames, first, count, window_frames, past_frames);
    let mut out = Array3::zeros((count, window_frames, frames.ncols()));
    for (b, mut window) in out.outer_iter_mut().enumerate() {
        window.assign(&rows.slice(s![b..b + window_frames, ..]));
    }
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
}

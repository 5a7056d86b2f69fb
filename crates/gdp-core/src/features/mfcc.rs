//! `Mfcc`: the no-pretraining baseline front-end — 13 MFCCs with deltas and delta-deltas (39-d) at
//! 50 fps, from 40 Slaney mel bands over 25 ms windows every 20 ms, mean-normalised per clip.

use ndarray::{s, Array2, Axis};

use crate::audio::AudioClip;
use crate::error::Result;

use super::{mel::MelSpectrogram, FrontEnd, SpeechFeatures};

const N_MELS: usize = 40;
const N_CEPSTRA: usize = 13;
/// 20 ms hop at 16 kHz: 50 frames/s, the rate of the other front-ends.
const HOP: usize = 320;
/// Frames on each side of the delta regression.
const DELTA_SPAN: isize = 2;

#[derive(Debug, Clone)]
pub struct Mfcc {
    mel: MelSpectrogram,
    /// `[N_MELS, N_CEPSTRA]` orthonormal DCT-II.
    dct: Array2<f32>,
}

impl Default for Mfcc {
    fn default() -> Self {
        let dct = Array2::from_shape_fn((N_MELS, N_CEPSTRA), |(n, k)| {
            let norm = if k == 0 {
                (1.0 / N_MELS as f64).sqrt()
            } else {
                (2.0 / N_MELS as f64).sqrt()
            };
            (norm * (std::f64::consts::PI * k as f64 * (n as f64 + 0.5) / N_MELS as f64).cos())
                as f32
        });
        Self {
            mel: MelSpectrogram::new(N_MELS, HOP),
            dct,
        }
    }
}

/// Regression deltas over ±DELTA_SPAN frames, edges repeated: `[T, C]` → `[T, C]`.
fn deltas(x: &Array2<f32>) -> Array2<f32> {
    let t = x.nrows() as isize;
    let denom: f32 = (1..=DELTA_SPAN).map(|k| 2.0 * (k * k) as f32).sum();
    let mut out = Array2::zeros(x.dim());
    for (i, mut row) in out.outer_iter_mut().enumerate() {
        for k in 1..=DELTA_SPAN {
            let ahead = x.row((i as isize + k).min(t - 1) as usize);
            let behind = x.row((i as isize - k).max(0) as usize);
            row.scaled_add(k as f32 / denom, &(&ahead - &behind));
        }
    }
    out
}

impl FrontEnd for Mfcc {
    fn name(&self) -> &str {
        "mfcc"
    }

    fn dim(&self) -> usize {
        3 * N_CEPSTRA
    }

    fn features(&self, clip: &AudioClip) -> Result<SpeechFeatures> {
        let log_mel = self.mel.power(clip.samples()).mapv(|v| (v + 1e-10).ln());
        let mut cepstra = log_mel.dot(&self.dct);
        let mean = cepstra.mean_axis(Axis(0)).expect("at least one frame");
        cepstra -= &mean;
        let d1 = deltas(&cepstra);
        let d2 = deltas(&d1);
        let mut out = Array2::zeros((cepstra.nrows(), self.dim()));
        out.slice_mut(s![.., ..N_CEPSTRA]).assign(&cepstra);
        out.slice_mut(s![.., N_CEPSTRA..2 * N_CEPSTRA]).assign(&d1);
        out.slice_mut(s![.., 2 * N_CEPSTRA..]).assign(&d2);
        SpeechFeatures::new(out, self.mel.fps(), clip.source.display().to_string())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mfcc_is_39_dimensional_at_50_fps_and_tracks_a_change_of_sound() {
        let low: Vec<f32> = (0..16_000)
            .map(|i| (i as f32 * 2.0 * std::f32::consts::PI * 300.0 / 16_000.0).sin())
            .collect();
        let high: Vec<f32> = (0..16_000)
            .map(|i| (i as f32 * 2.0 * std::f32::consts::PI * 3_000.0 / 16_000.0).sin())
            .collect();
        let clip = AudioClip::from_samples([low, high].concat(), 16_000, "tones").unwrap();
        let f = Mfcc::default().features(&clip).unwrap();
        assert_eq!((f.num_frames(), f.dim(), f.fps), (100, 39, 50.0));
        let dist = (&f.frames.row(25) - &f.frames.row(75))
            .mapv(|v| v * v)
            .sum();
        let same = (&f.frames.row(20) - &f.frames.row(30))
            .mapv(|v| v * v)
            .sum();
        assert!(
            dist > 100.0 * same.max(1e-6),
            "different tones give distant MFCCs: {dist} vs {same}"
        );
        assert!(
            f.frames.column(0).mean().unwrap().abs() < 1e-4,
            "cepstral mean normalised"
        );
    }
}

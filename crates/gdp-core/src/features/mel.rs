//! Log-mel spectrograms exactly as Whisper computes them: 16 kHz, n_fft 400, hop 160, periodic
//! Hann window, centred frames with reflect padding (torch.stft), power spectrum, 80 Slaney mel
//! bands (librosa's `filters.mel`), log10, clamp to max − 8, then (x + 4) / 4.

use std::ops::Range;
use std::sync::Arc;

use ndarray::Array2;
use rayon::prelude::*;
use rustfft::{num_complex::Complex, Fft, FftPlanner};

pub const N_FFT: usize = 400;
pub const WHISPER_HOP: usize = 160;
pub const WHISPER_MELS: usize = 80;

/// Slaney's mel scale (librosa's default, `htk=False`): linear below 1 kHz, logarithmic above.
fn hz_to_mel(hz: f64) -> f64 {
    let (f_sp, min_log_hz, logstep) = (200.0 / 3.0, 1000.0, (6.4f64).ln() / 27.0);
    if hz >= min_log_hz {
        min_log_hz / f_sp + (hz / min_log_hz).ln() / logstep
    } else {
        hz / f_sp
    }
}

fn mel_to_hz(mel: f64) -> f64 {
    let (f_sp, min_log_hz, logstep) = (200.0 / 3.0, 1000.0, (6.4f64).ln() / 27.0);
    let min_log_mel = min_log_hz / f_sp;
    if mel >= min_log_mel {
        min_log_hz * (logstep * (mel - min_log_mel)).exp()
    } else {
        mel * f_sp
    }
}

/// `[n_mels, n_fft/2 + 1]` triangular filters with Slaney area normalisation, 0 Hz to Nyquist.
pub fn slaney_mel_filters(sample_rate_hz: f64, n_fft: usize, n_mels: usize) -> Array2<f32> {
    let bins = n_fft / 2 + 1;
    let fft_hz: Vec<f64> = (0..bins)
        .map(|i| i as f64 * sample_rate_hz / n_fft as f64)
        .collect();
    let (lo, hi) = (hz_to_mel(0.0), hz_to_mel(sample_rate_hz / 2.0));
    let mel_hz: Vec<f64> = (0..n_mels + 2)
        .map(|i| mel_to_hz(lo + (hi - lo) * i as f64 / (n_mels + 1) as f64))
        .collect();
    Array2::from_shape_fn((n_mels, bins), |(m, k)| {
        let lower = (fft_hz[k] - mel_hz[m]) / (mel_hz[m + 1] - mel_hz[m]);
        let upper = (mel_hz[m + 2] - fft_hz[k]) / (mel_hz[m + 2] - mel_hz[m + 1]);
        let enorm = 2.0 / (mel_hz[m + 2] - mel_hz[m]);
        (lower.min(upper).max(0.0) * enorm) as f32
    })
}

/// A mel filterbank over a short-time power spectrum.
#[derive(Clone)]
pub struct MelSpectrogram {
    hop: usize,
    window: Vec<f32>,
    /// `[n_mels, N_FFT/2 + 1]`
    filters: Array2<f32>,
    fft: Arc<dyn Fft<f32>>,
}

impl std::fmt::Debug for MelSpectrogram {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MelSpectrogram")
            .field("hop", &self.hop)
            .field("n_mels", &self.filters.nrows())
            .finish()
    }
}

impl MelSpectrogram {
    /// Whisper's front-end: 80 bands, hop 160 (100 frames/s).
    pub fn whisper() -> Self {
        Self::new(WHISPER_MELS, WHISPER_HOP)
    }

    /// 16 kHz, 25 ms periodic Hann window, `n_mels` Slaney bands, `hop` samples between frames.
    pub fn new(n_mels: usize, hop: usize) -> Self {
        let window = (0..N_FFT)
            .map(|i| {
                (0.5 - 0.5 * (2.0 * std::f64::consts::PI * i as f64 / N_FFT as f64).cos()) as f32
            })
            .collect();
        let fft = FftPlanner::new().plan_fft_forward(N_FFT);
        Self {
            hop,
            window,
            filters: slaney_mel_filters(16_000.0, N_FFT, n_mels),
            fft,
        }
    }

    pub fn n_mels(&self) -> usize {
        self.filters.nrows()
    }

    /// Frames per second at 16 kHz.
    pub fn fps(&self) -> f32 {
        16_000.0 / self.hop as f32
    }

    /// Mel power `[T, n_mels]`, T = ⌊len / hop⌋ (torch.stft's centred frames without the last, as
    /// Whisper does). `samples` must be longer than N_FFT / 2 for the reflect padding.
    pub fn power(&self, samples: &[f32]) -> Array2<f32> {
        self.power_frames(samples, 0..samples.len() / self.hop)
    }

    /// Rows `frames` of [`MelSpectrogram::power`] (within its T), the same values, computed from
    /// those frames alone.
    pub fn power_frames(&self, samples: &[f32], frames: Range<usize>) -> Array2<f32> {
        let half = N_FFT / 2;
        let n = samples.len();
        // Reflect padding without repeating the edge sample, as torch's pad_mode="reflect".
        let at = |i: isize| -> f32 {
            let j = if i < 0 {
                -i
            } else if i >= n as isize {
                2 * (n as isize - 1) - i
            } else {
                i
            };
            samples[j.clamp(0, n as isize - 1) as usize]
        };
        let bins = N_FFT / 2 + 1;
        let mut power = Array2::<f32>::zeros((frames.len(), bins));
        power
            .as_slice_mut()
            .expect("fresh array")
            .par_chunks_mut(bins * 64)
            .enumerate()
            .for_each(|(chunk, out)| {
                let mut buf = vec![Complex::new(0.0f32, 0.0); N_FFT];
                let mut scratch =
                    vec![Complex::new(0.0f32, 0.0); self.fft.get_inplace_scratch_len()];
                for (f, row) in out.chunks_mut(bins).enumerate() {
                    let frame = frames.start + chunk * 64 + f;
                    let start = (frame * self.hop) as isize - half as isize;
                    for (k, c) in buf.iter_mut().enumerate() {
                        *c = Complex::new(at(start + k as isize) * self.window[k], 0.0);
                    }
                    self.fft.process_with_scratch(&mut buf, &mut scratch);
                    for (r, c) in row.iter_mut().zip(&buf) {
                        *r = c.norm_sqr();
                    }
                }
            });
        power.dot(&self.filters.t())
    }

    /// Whisper's normalised log-mel `[T, n_mels]`: log10(max(mel, 1e-10)), floored at its maximum
    /// minus 8, then (x + 4) / 4.
    pub fn whisper_log_mel(&self, samples: &[f32]) -> Array2<f32> {
        let mut log = self.log10_mel(samples);
        let max = log.fold(f32::NEG_INFINITY, |a, &b| a.max(b));
        whisper_normalise(&mut log, max);
        log
    }

    /// log10(max(mel, 1e-10)) `[T, n_mels]`, before Whisper's normalisation.
    pub fn log10_mel(&self, samples: &[f32]) -> Array2<f32> {
        self.log10_mel_frames(samples, 0..samples.len() / self.hop)
    }

    /// Rows `frames` of [`MelSpectrogram::log10_mel`], computed from those frames alone.
    pub fn log10_mel_frames(&self, samples: &[f32], frames: Range<usize>) -> Array2<f32> {
        self.power_frames(samples, frames)
            .mapv(|v| v.max(1e-10).log10())
    }

    /// Samples between frames.
    pub fn hop(&self) -> usize {
        self.hop
    }
}

/// Whisper's normalisation of a log10 mel with peak `max`: floored at `max − 8`, then (x + 4) / 4.
/// Offline the peak is the clip's; a stream uses the peak so far (`gdp_core::stream`).
pub fn whisper_normalise(log: &mut Array2<f32>, max: f32) {
    log.mapv_inplace(|v| (v.max(max - 8.0) + 4.0) / 4.0);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slaney_filters_match_librosa_reference_values() {
        // librosa.filters.mel(sr=16000, n_fft=400, n_mels=80): row sums and a few entries.
        let f = slaney_mel_filters(16_000.0, 400, 80);
        assert_eq!(f.dim(), (80, 201));
        for ((m, k), want) in [
            ((0, 1), 0.024_862_595),
            ((1, 1), 0.001_990_822),
            ((1, 2), 0.022_871_772),
        ] {
            assert!(
                (f[[m, k]] - want).abs() < 1e-7,
                "filter {m} bin {k}: {} want {want}",
                f[[m, k]]
            );
        }
    }

    #[test]
    fn frames_alone_are_the_whole_spectrogram_s_rows() {
        let mel = MelSpectrogram::whisper();
        // A chirp with some noise-like wobble, 0.7 s.
        let samples: Vec<f32> = (0..11_200)
            .map(|i| {
                let t = i as f32 / 16_000.0;
                (2.0 * std::f32::consts::PI * (200.0 + 900.0 * t) * t).sin() * 0.3
                    + ((i * 7919 % 101) as f32 / 101.0 - 0.5) * 0.05
            })
            .collect();
        let whole = mel.log10_mel(&samples);
        assert_eq!(whole.nrows(), 70);
        for frames in [0..70, 0..1, 3..9, 2..67, 69..70, 64..70, 10..10] {
            let part = mel.log10_mel_frames(&samples, frames.clone());
            assert_eq!(
                part,
                whole.slice(ndarray::s![frames.clone(), ..]),
                "{frames:?}"
            );
        }
    }

    #[test]
    fn a_tone_lands_in_the_right_band() {
        let mel = MelSpectrogram::whisper();
        let samples: Vec<f32> = (0..16_000)
            .map(|i| (2.0 * std::f32::consts::PI * 1_000.0 * i as f32 / 16_000.0).sin())
            .collect();
        let p = mel.power(&samples);
        assert_eq!(p.dim(), (100, 80));
        let row = p.row(50);
        let peak = row
            .iter()
            .enumerate()
            .fold(0, |b, (i, &v)| if v > row[b] { i } else { b });
        let centre_hz = mel_to_hz(
            hz_to_mel(0.0) + (hz_to_mel(8000.0) - hz_to_mel(0.0)) * (peak + 1) as f64 / 81.0,
        );
        assert!(
            (centre_hz - 1000.0).abs() < 60.0,
            "1 kHz tone peaked in band {peak} centred at {centre_hz} Hz"
        );
    }
}

//! Speech features: the frames a front-end produces and their resampling to the animation rate
//! (the W-frame windows the network reads are the model's: `model::windows`).

pub mod mel;
pub mod mfcc;
pub mod npy;
pub mod precomputed;
pub mod whisper;

use ndarray::Array2;

use crate::audio::AudioClip;
use crate::error::{GdpError, Result};

pub use mfcc::Mfcc;
pub use precomputed::Precomputed;
pub use whisper::WhisperEncoder;

/// Anything that turns a clip into speech features: [`WhisperEncoder`] (the default), [`Mfcc`]
/// (the no-pretraining baseline) and [`Precomputed`] (features from a file, e.g. DeepSpeech's).
pub trait FrontEnd: Send + Sync {
    /// The name stored in a model's config (`front_end`).
    fn name(&self) -> &str;
    /// Channels per frame (D).
    fn dim(&self) -> usize;
    /// `[T, D]` features of the clip.
    fn features(&self, clip: &AudioClip) -> Result<SpeechFeatures>;
}

/// The audio front-end a model's config names (`whisper-tiny.en`, `whisper-base` or `mfcc`);
/// Whisper's weights are read from `whisper_weights` and must be that model's, and long clips are
/// cut into `window`s.
pub fn front_end_by_name(
    name: &str,
    whisper_weights: &std::path::Path,
    window: whisper::EncoderWindow,
) -> Result<Box<dyn FrontEnd>> {
    match name {
        WhisperEncoder::TINY_EN | WhisperEncoder::BASE => {
            let encoder = WhisperEncoder::load(whisper_weights)?;
            if encoder.name() != name {
                return Err(GdpError::Weights {
                    path: whisper_weights.to_path_buf(),
                    msg: format!(
                        "these are {}'s encoder weights, the front-end asked for is {name} (make them with \
                         `python -m gdp_train.whisper_convert --model {name} --out F`, pass --whisper F)",
                        encoder.name()
                    ),
                });
            }
            Ok(Box::new(encoder.with_window(window)))
        }
        "mfcc" => Ok(Box::new(Mfcc::default())),
        other => Err(GdpError::Features {
            source_name: other.into(),
            msg: "this front-end cannot compute features from audio; pass precomputed features (--features F.npy)".into(),
        }),
    }
}

/// `[T, D]` speech features at `fps` frames per second.
#[derive(Debug, Clone, PartialEq)]
pub struct SpeechFeatures {
    /// `[T, D]`
    pub frames: Array2<f32>,
    pub fps: f32,
    /// Where they came from (a file path or a front-end name), for error messages.
    pub source_name: String,
}

impl SpeechFeatures {
    pub fn new(frames: Array2<f32>, fps: f32, source_name: impl Into<String>) -> Result<Self> {
        let source_name = source_name.into();
        let fail = |msg: String| {
            Err(GdpError::Features {
                source_name: source_name.clone(),
                msg,
            })
        };
        if frames.nrows() == 0 || frames.ncols() == 0 {
            return fail(format!("empty feature matrix {:?}", frames.dim()));
        }
        if !(fps.is_finite() && fps > 0.0) {
            return fail(format!("frame rate must be positive, got {fps}"));
        }
        if let Some(i) = frames.iter().position(|v| !v.is_finite()) {
            return fail(format!(
                "non-finite value at frame {}, channel {}",
                i / frames.ncols(),
                i % frames.ncols()
            ));
        }
        Ok(Self {
            frames,
            fps,
            source_name,
        })
    }

    pub fn num_frames(&self) -> usize {
        self.frames.nrows()
    }

    pub fn dim(&self) -> usize {
        self.frames.ncols()
    }

    pub fn duration_secs(&self) -> f64 {
        self.num_frames() as f64 / self.fps as f64
    }

    /// Linear interpolation to `target_fps` (VOCA resamples DeepSpeech's 50 fps to the scan rate the
    /// same way). Output frame j sits at time j / target_fps; the clip keeps its duration.
    pub fn resample(&self, target_fps: f32) -> Result<SpeechFeatures> {
        if (target_fps - self.fps).abs() < 1e-6 {
            return Ok(self.clone());
        }
        let n_in = self.num_frames();
        let n_out = ((n_in as f64 * target_fps as f64 / self.fps as f64).round() as usize).max(1);
        let step = resample_step(self.fps, target_fps);
        let mut out = Array2::zeros((n_out, self.dim()));
        for (j, mut row) in out.rows_mut().into_iter().enumerate() {
            let (lo, hi, frac) = resample_position(j, step, Some(n_in));
            row.assign(&(&self.frames.row(lo) * (1.0 - frac) + &self.frames.row(hi) * frac));
        }
        SpeechFeatures::new(out, target_fps, self.source_name.clone())
    }
}

/// Input frames per output frame when resampling from `from_fps` to `to_fps`.
pub fn resample_step(from_fps: f32, to_fps: f32) -> f64 {
    from_fps as f64 / to_fps as f64
}

/// Where output frame `j` reads in the input: the two frames around `j * step` and the weight of
/// the later one. With the input's length `n_in` known, past its end the last frame repeats; a
/// stream that has not ended yet passes `None`.
pub fn resample_position(j: usize, step: f64, n_in: Option<usize>) -> (usize, usize, f32) {
    let mut pos = j as f64 * step;
    if let Some(n) = n_in {
        pos = pos.min((n - 1) as f64);
    }
    let lo = pos.floor() as usize;
    let hi = n_in.map_or(lo + 1, |n| (lo + 1).min(n - 1));
    (lo, hi, (pos - lo as f64) as f32)
}

#[cfg(test)]
mod tests {
    use super::*;
    use ndarray::Array;

    fn ramp(n: usize, fps: f32) -> SpeechFeatures {
        SpeechFeatures::new(
            Array::from_shape_fn((n, 2), |(t, c)| t as f32 * (c as f32 + 1.0)),
            fps,
            "ramp",
        )
        .unwrap()
    }

    #[test]
    fn resampling_a_ramp_keeps_it_a_ramp_and_the_duration() {
        let f = ramp(50, 50.0).resample(60.0).unwrap();
        assert_eq!(f.num_frames(), 60);
        for j in 0..59 {
            // frame j at j/60 s is frame j·50/60 of the 50 fps ramp
            assert!((f.frames[[j, 0]] - j as f32 * 50.0 / 60.0).abs() < 1e-4);
            assert!((f.frames[[j, 1]] - 2.0 * j as f32 * 50.0 / 60.0).abs() < 1e-4);
        }
    }

    #[test]
    fn rejects_empty_and_non_finite_features() {
        assert!(SpeechFeatures::new(Array2::zeros((0, 3)), 50.0, "x")
            .unwrap_err()
            .to_string()
            .contains("empty"));
        let mut a = Array2::zeros((3, 3));
        a[[2, 1]] = f32::NAN;
        let e = SpeechFeatures::new(a, 50.0, "feat.npy")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("feat.npy") && e.contains("frame 2, channel 1"),
            "{e}"
        );
    }
}

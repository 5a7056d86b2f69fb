//! `Precomputed`: features read from a `[T, D]` `.npy` (e.g. VOCASET's DeepSpeech features at 50 fps).

use std::path::Path;

use crate::audio::AudioClip;
use crate::error::{GdpError, Result};

use super::{npy::read_features_npy, FrontEnd, SpeechFeatures};

/// How far the features' duration may differ from the clip's before it is an error.
const DURATION_TOLERANCE_SECS: f64 = 0.25;

#[derive(Debug, Clone)]
pub struct Precomputed {
    features: SpeechFeatures,
}

impl Precomputed {
    pub fn load(path: &Path, fps: f32) -> Result<Self> {
        Ok(Self {
            features: read_features_npy(path, fps)?,
        })
    }

    pub fn features_without_audio(&self) -> &SpeechFeatures {
        &self.features
    }
}

impl FrontEnd for Precomputed {
    fn name(&self) -> &str {
        "precomputed"
    }

    fn dim(&self) -> usize {
        self.features.dim()
    }

    /// The stored features, after checking they cover the clip.
    fn features(&self, clip: &AudioClip) -> Result<SpeechFeatures> {
        let (have, want) = (self.features.duration_secs(), clip.duration_secs());
        if (have - want).abs() > DURATION_TOLERANCE_SECS {
            return Err(GdpError::Features {
                source_name: self.features.source_name.clone(),
                msg: format!(
                    "covers {have:.2} s at {} fps but {} is {want:.2} s long",
                    self.features.fps,
                    clip.source.display()
                ),
            });
        }
        Ok(self.features.clone())
    }
}

//! What the user controls in the window — speaking style, noise, compare, wireframe, camera,
//! playback — and what the panel only shows. The panel and the keys edit `ViewState`; the app reads
//! it and recomputes the animation when `needs_update` is set. Data flows one way: app → panel.

use gdp_core::audio::Noise;

use crate::playback::Playback;
use crate::render::OrbitCamera;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NoiseKind {
    None,
    Gaussian,
    Babble,
    Outliers,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NoiseChoice {
    pub kind: NoiseKind,
    pub snr_db: f32,
    pub outliers_per_sec: f32,
}

impl Default for NoiseChoice {
    fn default() -> Self {
        Self {
            kind: NoiseKind::None,
            snr_db: 10.0,
            outliers_per_sec: 8.0,
        }
    }
}

impl NoiseChoice {
    pub fn to_noise(self) -> Noise {
        match self.kind {
            NoiseKind::None => Noise::None,
            NoiseKind::Gaussian => Noise::Gaussian {
                snr_db: self.snr_db,
            },
            NoiseKind::Babble => Noise::Babble {
                snr_db: self.snr_db,
            },
            NoiseKind::Outliers => Noise::Outliers {
                per_sec: self.outliers_per_sec,
            },
        }
    }
}

/// The user-controlled state.
pub struct ViewState {
    pub style_weights: Vec<f32>,
    pub noise: NoiseChoice,
    /// The motion layer: blinks, gaze, brows, head.
    pub motion: gdp_core::motion::MotionConfig,
    pub compare: bool,
    pub wireframe: bool,
    pub camera: OrbitCamera,
    pub playback: Playback,
    /// Style, noise or motion changed: the animation must be recomputed (debounced to one job at a time).
    pub needs_update: bool,
}

/// What the panel shows and does not change.
pub struct Readout<'a> {
    pub subject_names: &'a [String],
    pub supports_noise: bool,
    pub has_babble: bool,
    /// The name of the `--character` shown instead of the face (the compare colours need the face).
    pub character: Option<&'a str>,
    pub frame_ms: f32,
    pub last_inference: &'a str,
    pub adapter: &'a str,
    pub audio_note: &'a str,
    pub status: &'a str,
}

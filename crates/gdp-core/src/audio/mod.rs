//! Audio in: decoding WAV/FLAC into a 16 kHz mono `AudioClip`, band-limited resampling, and the
//! noise injector used to test robustness.

pub mod clip;
pub mod noise;
pub mod resample;

pub use clip::AudioClip;
pub use noise::{Noise, NoiseInjector};

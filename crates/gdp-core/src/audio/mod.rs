//! Audio in: decoding WAV/FLAC/MP3/M4A/Ogg Vorbis into a 16 kHz mono `AudioClip`, band-limited resampling, and the
//! noise injector used to test robustness.

pub mod clip;
mod compressed;
pub mod noise;
pub mod resample;

pub use clip::AudioClip;
pub use noise::{Noise, NoiseInjector};

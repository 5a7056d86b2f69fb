//! `NoiseInjector`: degrades a clip to test robustness (the paper's Table 2 noise column):
//! white gaussian noise or babble (other voices) at a signal-to-noise ratio, or outliers
//! (clicks and dropouts) at a rate per second. Deterministic for a given seed.

use crate::error::{GdpError, Result};

use super::AudioClip;

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Noise {
    None,
    /// White gaussian noise at `snr_db`.
    Gaussian {
        snr_db: f32,
    },
    /// The babble clip (looped) at `snr_db`.
    Babble {
        snr_db: f32,
    },
    /// Full-scale clicks and 10–50 ms dropouts, `per_sec` events per second in all.
    Outliers {
        per_sec: f32,
    },
}

impl Noise {
    /// Parses `none`, `gaussian:SNR_DB`, `babble:SNR_DB` or `outliers:EVENTS_PER_SEC`.
    pub fn parse(spec: &str) -> Result<Self> {
        let bad = GdpError::Noise;
        let (kind, value) = spec.split_once(':').unwrap_or((spec, ""));
        let number = || -> Result<f32> {
            value
                .trim()
                .parse::<f32>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| bad(format!("`{spec}`: `{value}` is not a number")))
        };
        match kind.trim() {
            "none" => Ok(Noise::None),
            "gaussian" => Ok(Noise::Gaussian { snr_db: number()? }),
            "babble" => Ok(Noise::Babble { snr_db: number()? }),
            "outliers" => Ok(Noise::Outliers { per_sec: number()?.max(0.0) }),
            other => Err(bad(format!("unknown noise `{other}`; use none, gaussian:SNR_DB, babble:SNR_DB or outliers:PER_SEC"))),
        }
    }
}

/// A small deterministic generator (SplitMix64), enough for noise and event times.
struct Rng(u64);

impl Rng {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in (0, 1].
    fn uniform(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 1.0) / (1u64 << 53) as f64
    }

    fn gaussian(&mut self) -> f64 {
        (-2.0 * self.uniform().ln()).sqrt() * (2.0 * std::f64::consts::PI * self.uniform()).cos()
    }
}

fn power(x: &[f32]) -> f64 {
    x.iter().map(|&v| v as f64 * v as f64).sum::<f64>() / x.len().max(1) as f64
}

#[derive(Debug, Clone)]
pub struct NoiseInjector {
    pub noise: Noise,
    pub seed: u64,
    /// Speech of other voices at 16 kHz for `Noise::Babble` (see assets/noise/).
    babble: Option<Vec<f32>>,
}

impl NoiseInjector {
    pub fn new(noise: Noise, seed: u64) -> Self {
        Self {
            noise,
            seed,
            babble: None,
        }
    }

    /// Adds the babble recording used by `Noise::Babble`.
    pub fn with_babble(mut self, babble: &AudioClip) -> Self {
        self.babble = Some(babble.samples().to_vec());
        self
    }

    /// The degraded clip (same length and rate).
    pub fn apply(&self, clip: &AudioClip) -> Result<AudioClip> {
        let mut rng = Rng(self.seed);
        let mut out = clip.samples().to_vec();
        let signal = power(&out);
        let scale_for = |snr_db: f32, noise_power: f64| {
            (signal / noise_power.max(1e-20) / 10f64.powf(snr_db as f64 / 10.0)).sqrt()
        };
        match self.noise {
            Noise::None => {}
            Noise::Gaussian { snr_db } => {
                let scale = scale_for(snr_db, 1.0);
                out.iter_mut()
                    .for_each(|s| *s += (rng.gaussian() * scale) as f32);
            }
            Noise::Babble { snr_db } => {
                let babble = self
                    .babble
                    .as_ref()
                    .filter(|b| !b.is_empty())
                    .ok_or_else(|| GdpError::Audio {
                        path: clip.source.clone(),
                        msg: "babble noise needs a babble recording (NoiseInjector::with_babble)"
                            .into(),
                    })?;
                let offset = (rng.next_u64() % babble.len() as u64) as usize;
                let scale = scale_for(snr_db, power(babble));
                for (i, s) in out.iter_mut().enumerate() {
                    *s += (babble[(i + offset) % babble.len()] as f64 * scale) as f32;
                }
            }
            Noise::Outliers { per_sec } => {
                let rate = AudioClip::SAMPLE_RATE_HZ as f64;
                let events = (clip.duration_secs() * per_sec.max(0.0) as f64).round() as usize;
                for _ in 0..events {
                    let at = (rng.uniform() * out.len() as f64) as usize % out.len();
                    if rng.uniform() < 0.5 {
                        // A click: a few samples at full scale with random sign.
                        let sign = if rng.uniform() < 0.5 { -1.0 } else { 1.0 };
                        for s in out.iter_mut().skip(at).take(3) {
                            *s = sign * 0.95;
                        }
                    } else {
                        let len = ((0.01 + 0.04 * rng.uniform()) * rate) as usize;
                        out.iter_mut().skip(at).take(len).for_each(|s| *s = 0.0);
                    }
                }
            }
        }
        AudioClip::from_samples(out, AudioClip::SAMPLE_RATE_HZ, clip.source.clone())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tone() -> AudioClip {
        let s: Vec<f32> = (0..32_000).map(|i| 0.3 * (i as f32 * 0.05).sin()).collect();
        AudioClip::from_samples(s, 16_000, "tone").unwrap()
    }

    fn snr_db(clean: &AudioClip, noisy: &AudioClip) -> f64 {
        let diff: Vec<f32> = clean
            .samples()
            .iter()
            .zip(noisy.samples())
            .map(|(a, b)| b - a)
            .collect();
        10.0 * (power(clean.samples()) / power(&diff)).log10()
    }

    #[test]
    fn gaussian_and_babble_hit_the_requested_snr() {
        let clean = tone();
        for snr in [20.0, 10.0, 0.0] {
            let noisy = NoiseInjector::new(Noise::Gaussian { snr_db: snr }, 1)
                .apply(&clean)
                .unwrap();
            assert!((snr_db(&clean, &noisy) - snr as f64).abs() < 0.3);
            let babble = AudioClip::from_samples(
                (0..8_000)
                    .map(|i| ((i * 37 % 101) as f32 / 50.0 - 1.0) * 0.2)
                    .collect(),
                16_000,
                "b",
            )
            .unwrap();
            let noisy = NoiseInjector::new(Noise::Babble { snr_db: snr }, 1)
                .with_babble(&babble)
                .apply(&clean)
                .unwrap();
            assert!((snr_db(&clean, &noisy) - snr as f64).abs() < 0.3);
        }
        assert_eq!(
            NoiseInjector::new(Noise::Gaussian { snr_db: 5.0 }, 9)
                .apply(&clean)
                .unwrap(),
            NoiseInjector::new(Noise::Gaussian { snr_db: 5.0 }, 9)
                .apply(&clean)
                .unwrap(),
            "deterministic for a seed"
        );
    }

    #[test]
    fn noise_specs_parse_and_bad_ones_are_errors() {
        assert_eq!(
            Noise::parse("gaussian:10").unwrap(),
            Noise::Gaussian { snr_db: 10.0 }
        );
        assert_eq!(
            Noise::parse("babble:0").unwrap(),
            Noise::Babble { snr_db: 0.0 }
        );
        assert_eq!(
            Noise::parse("outliers:8").unwrap(),
            Noise::Outliers { per_sec: 8.0 }
        );
        assert_eq!(Noise::parse("none").unwrap(), Noise::None);
        assert!(Noise::parse("pink:3")
            .unwrap_err()
            .to_string()
            .contains("unknown noise `pink`"));
        assert!(Noise::parse("gaussian:loud")
            .unwrap_err()
            .to_string()
            .contains("`loud` is not a number"));
    }

    #[test]
    fn outliers_add_clicks_and_dropouts_and_babble_needs_a_recording() {
        let clean = tone();
        let noisy = NoiseInjector::new(Noise::Outliers { per_sec: 20.0 }, 3)
            .apply(&clean)
            .unwrap();
        let changed = clean
            .samples()
            .iter()
            .zip(noisy.samples())
            .filter(|(a, b)| a != b)
            .count();
        assert!(changed > 100, "{changed} samples changed");
        let e = NoiseInjector::new(Noise::Babble { snr_db: 0.0 }, 1)
            .apply(&clean)
            .unwrap_err()
            .to_string();
        assert!(e.contains("needs a babble recording"));
    }
}

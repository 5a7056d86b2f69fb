//! Per-frame prosody from the audio so far, causally: loudness (dBFS), whether someone is speaking
//! (above the tracked noise floor), pitch (YIN), and how far loudness and pitch stand above the
//! speaker's running average (z-scores): what drives blinks, brows and head motion.

/// Samples a frame's analysis reads, ending at the frame's time (40 ms at 16 kHz).
pub(super) const WINDOW: usize = 640;
/// YIN runs at 8 kHz (the window's sample pairs averaged: a quarter of the work, and pitch needs
/// no more): its integration length and lag range (70–400 Hz).
const YIN_RATE_HZ: f32 = 8_000.0;
const YIN_LEN: usize = 200;
const MIN_LAG: usize = 20;
const MAX_LAG: usize = 114;
/// A dip of YIN's normalised difference below this is a pitch period.
const YIN_THRESHOLD: f32 = 0.2;

/// What one frame's audio says.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(super) struct Prosody {
    /// Loudness of the window, dBFS.
    pub level_db: f32,
    /// Someone is speaking (or was within the last 150 ms).
    pub speaking: bool,
    /// Voiced, with this pitch in Hz.
    pub pitch_hz: Option<f32>,
    /// Pitch above the speaker's running mean, in running standard deviations (0 unvoiced).
    pub pitch_z: f32,
    /// Loudness above the running mean of speech, in running standard deviations (0 in silence).
    pub level_z: f32,
    /// Seconds since speech last stopped (0 while speaking).
    pub silence_s: f32,
    /// Seconds of the speech run that ended last, or of the current one.
    pub speech_run_s: f32,
}

/// An exponentially weighted mean and variance.
#[derive(Debug, Clone)]
struct RunningStats {
    mean: f32,
    var: f32,
    count: u32,
}

impl RunningStats {
    fn new(mean: f32, var: f32) -> Self {
        Self {
            mean,
            var,
            count: 0,
        }
    }

    /// Adds `x` with weight `1/n` for the first `n < warmup` values, then `alpha`.
    fn push(&mut self, x: f32, alpha: f32) {
        self.count = self.count.saturating_add(1);
        let a = alpha.max(1.0 / self.count as f32);
        let d = x - self.mean;
        self.mean += a * d;
        self.var = (1.0 - a) * (self.var + a * d * d);
    }

    fn z(&self, x: f32) -> f32 {
        (x - self.mean) / self.var.max(1e-6).sqrt()
    }
}

/// Tracks prosody frame by frame.
#[derive(Debug, Clone)]
pub(super) struct ProsodyTracker {
    dt: f32,
    noise_floor_db: f32,
    hangover_s: f32,
    level: RunningStats,
    pitch: RunningStats,
    silence_s: f32,
    speech_s: f32,
    last_run_s: f32,
}

impl ProsodyTracker {
    pub fn new(fps: f32) -> Self {
        Self {
            dt: 1.0 / fps,
            noise_floor_db: -60.0,
            hangover_s: 0.0,
            level: RunningStats::new(-25.0, 36.0),
            pitch: RunningStats::new(0.0, 16.0),
            silence_s: 10.0,
            speech_s: 0.0,
            last_run_s: 0.0,
        }
    }

    /// The prosody of the `WINDOW` samples ending at this frame's time.
    pub fn frame(&mut self, window: &[f32]) -> Prosody {
        let energy = window.iter().map(|v| v * v).sum::<f32>() / window.len().max(1) as f32;
        let level_db = 10.0 * (energy + 1e-10).log10();
        // The floor falls at once to a quieter level and rises 2 dB a second, so speech never
        // lifts it far; speech is 12 dB above it and louder than -45 dBFS (room noise is not).
        self.noise_floor_db = if level_db < self.noise_floor_db {
            level_db
        } else {
            self.noise_floor_db + 2.0 * self.dt
        };
        let loud = level_db > (self.noise_floor_db + 12.0).max(-45.0);
        self.hangover_s = if loud {
            0.15
        } else {
            (self.hangover_s - self.dt).max(0.0)
        };
        let speaking = loud || self.hangover_s > 0.0;
        if speaking {
            if self.silence_s > 0.0 {
                self.speech_s = 0.0;
            }
            self.silence_s = 0.0;
            self.speech_s += self.dt;
            self.last_run_s = self.speech_s;
        } else {
            self.silence_s += self.dt;
        }
        let pitch_hz = if loud { yin_pitch(window) } else { None };
        let mut p = Prosody {
            level_db,
            speaking,
            pitch_hz,
            silence_s: self.silence_s,
            speech_run_s: self.last_run_s,
            ..Prosody::default()
        };
        if loud {
            p.level_z = self.level.z(level_db);
            self.level.push(level_db, self.dt / 4.0);
        }
        if let Some(hz) = pitch_hz {
            let semitones = 12.0 * (hz / 100.0).log2();
            p.pitch_z = self.pitch.z(semitones);
            self.pitch.push(semitones, self.dt / 4.0);
        }
        p
    }
}

/// The pitch of `window` by YIN (de Cheveigné and Kawahara 2002), `None` when unvoiced.
fn yin_pitch(window: &[f32]) -> Option<f32> {
    let halved: Vec<f32> = window
        .chunks_exact(2)
        .map(|p| 0.5 * (p[0] + p[1]))
        .collect();
    if halved.len() < YIN_LEN + MAX_LAG {
        return None;
    }
    let x = &halved[halved.len() - YIN_LEN - MAX_LAG..];
    let mut running = 0.0f32;
    let mut previous = f32::MAX;
    let mut best: Option<(usize, f32)> = None;
    for lag in 1..=MAX_LAG {
        let d = squared_difference(&x[..YIN_LEN], &x[lag..lag + YIN_LEN]);
        running += d;
        let normalised = d * lag as f32 / running.max(1e-12);
        if lag >= MIN_LAG {
            // The first dip under the threshold, at its bottom.
            if let Some((_, v)) = best {
                if normalised > v {
                    break;
                }
            }
            if normalised < YIN_THRESHOLD && normalised < previous {
                best = Some((lag, normalised));
            } else if best.is_some() {
                break;
            }
        }
        previous = normalised;
    }
    best.map(|(lag, _)| YIN_RATE_HZ / lag as f32)
}

/// Σ (a − b)², in eight running sums (so that the loop vectorises; `a.len()` a multiple of 8).
fn squared_difference(a: &[f32], b: &[f32]) -> f32 {
    let mut acc = [0.0f32; 8];
    for (a, b) in a.chunks_exact(8).zip(b.chunks_exact(8)) {
        for i in 0..8 {
            let d = a[i] - b[i];
            acc[i] += d * d;
        }
    }
    acc.iter().sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn yin_finds_a_tone_s_pitch_and_none_in_noise() {
        for hz in [90.0f32, 140.0, 220.0, 330.0] {
            let w: Vec<f32> = (0..WINDOW)
                .map(|i| (2.0 * std::f32::consts::PI * hz * i as f32 / 16_000.0).sin() * 0.3)
                .collect();
            let got = yin_pitch(&w).unwrap_or(0.0);
            assert!((got / hz - 1.0).abs() < 0.03, "{hz} Hz: {got}");
        }
        let mut s = 1u32;
        let noise: Vec<f32> = (0..WINDOW)
            .map(|_| {
                s = s.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
                (s >> 8) as f32 / (1u32 << 24) as f32 - 0.5
            })
            .collect();
        assert_eq!(yin_pitch(&noise), None);
    }

    #[test]
    fn silence_and_room_noise_are_not_speech() {
        let mut t = ProsodyTracker::new(60.0);
        let quiet = vec![0.003f32; WINDOW]; // about -50 dBFS
        for _ in 0..120 {
            assert!(!t.frame(&quiet).speaking);
            assert!(!t.frame(&[0.0; WINDOW]).speaking);
        }
    }
}

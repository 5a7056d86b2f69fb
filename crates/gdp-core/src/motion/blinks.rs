//! Eye blinks with human statistics. While speaking people blink about 10–25 times a minute, each
//! blink 100–400 ms, more at phrase ends and in pauses, fewer on stressed words (Bentivoglio et al.
//! 1997; Nakano and Kitazawa 2010). A blink starts with a hazard per second set by what the speech
//! is doing; both eyes close together, the right a few ms later and not always quite as far.

use super::prosody::Prosody;
use super::rng::Rng;

/// Blinks per second while speaking, at a pause or phrase end, on a stressed word, and idle.
const RATE_SPEAKING: f32 = 0.3;
const RATE_PAUSE: f32 = 1.2;
const RATE_STRESSED: f32 = 0.05;
const RATE_IDLE: f32 = 0.28;
/// No blink starts within this long of the last one's end.
const REFRACTORY_S: f32 = 0.7;

#[derive(Debug, Clone)]
struct Blink {
    elapsed_s: f32,
    duration_s: f32,
    right_delay_s: f32,
    right_depth: f32,
}

/// The blink state, frame by frame.
#[derive(Debug, Clone)]
pub(super) struct Blinker {
    dt: f32,
    current: Option<Blink>,
    since_last_s: f32,
}

/// A blink's closure at `phase` (0 at its start, 1 at its end): quick to close, slower to open.
fn closure(phase: f32) -> f32 {
    const CLOSING: f32 = 0.35;
    if !(0.0..1.0).contains(&phase) {
        0.0
    } else if phase < CLOSING {
        0.5 - 0.5 * (std::f32::consts::PI * phase / CLOSING).cos()
    } else {
        0.5 + 0.5 * (std::f32::consts::PI * (phase - CLOSING) / (1.0 - CLOSING)).cos()
    }
}

impl Blinker {
    pub fn new(fps: f32) -> Self {
        Self {
            dt: 1.0 / fps,
            current: None,
            since_last_s: 1.0,
        }
    }

    /// The hazard of a blink starting now, per second.
    fn rate(p: &Prosody) -> f32 {
        if p.speaking {
            if p.level_z > 1.0 || p.pitch_z > 1.2 {
                RATE_STRESSED
            } else {
                RATE_SPEAKING
            }
        } else if p.silence_s < 0.6 && p.speech_run_s > 0.3 {
            RATE_PAUSE
        } else {
            RATE_IDLE
        }
    }

    /// `[left, right]` eyelid closure in [0, 1] for this frame.
    pub fn frame(&mut self, p: &Prosody, rng: &mut Rng) -> [f32; 2] {
        let start = self.current.is_none()
            && self.since_last_s >= REFRACTORY_S
            && rng.unit() < Self::rate(p) * self.dt;
        // Draws happen every frame, blink or not, so the stream of draws stays in step.
        let (duration, delay, depth) = (
            rng.range(0.12, 0.34),
            rng.range(0.0, 0.012),
            rng.range(0.9, 1.0),
        );
        if start {
            self.current = Some(Blink {
                elapsed_s: 0.0,
                duration_s: duration,
                right_delay_s: delay,
                right_depth: depth,
            });
        }
        let Some(b) = &mut self.current else {
            self.since_last_s += self.dt;
            return [0.0, 0.0];
        };
        let left = closure(b.elapsed_s / b.duration_s);
        let right = b.right_depth * closure((b.elapsed_s - b.right_delay_s) / b.duration_s);
        b.elapsed_s += self.dt;
        if b.elapsed_s >= b.duration_s + b.right_delay_s {
            self.current = None;
            self.since_last_s = 0.0;
        }
        [left, right]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Blinks a minute over ten minutes of frames with prosody `p`.
    fn rate(p: Prosody) -> f32 {
        let (mut b, mut rng) = (Blinker::new(60.0), Rng::new(3));
        let mut count = 0;
        let mut was = 0.0;
        for _ in 0..600 * 60 {
            let [left, _] = b.frame(&p, &mut rng);
            if was < 0.5 && left >= 0.5 {
                count += 1;
            }
            was = left;
        }
        count as f32 / 10.0
    }

    #[test]
    fn more_blinks_in_pauses_fewer_on_stressed_words() {
        let speaking = Prosody {
            speaking: true,
            speech_run_s: 2.0,
            ..Prosody::default()
        };
        let stressed = Prosody {
            level_z: 1.5,
            ..speaking
        };
        let pause = Prosody {
            speaking: false,
            silence_s: 0.3,
            speech_run_s: 2.0,
            ..Prosody::default()
        };
        let (speaking, stressed, pause) = (rate(speaking), rate(stressed), rate(pause));
        eprintln!("measured: blinks a minute: {pause:.1} in pauses, {speaking:.1} speaking, {stressed:.1} on stressed words");
        assert!((10.0..=25.0).contains(&speaking), "{speaking}");
        assert!(pause > 2.0 * speaking && stressed < 0.5 * speaking);
    }
}

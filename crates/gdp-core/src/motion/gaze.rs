//! Where the eyes look: fixations of 0.4–2 s joined by small saccades, and now and then (more in
//! pauses, as when thinking) a look away of 6–12° that comes back. A saccade takes ~50 ms.

use super::prosody::Prosody;
use super::rng::Rng;

/// Degrees → radians.
const DEG: f32 = std::f32::consts::PI / 180.0;
/// Time constant of the eyes' move to a new target (a saccade settles in ~3 of them).
const SACCADE_TAU_S: f32 = 0.015;

#[derive(Debug, Clone)]
pub(super) struct Gaze {
    dt: f32,
    /// `[yaw, pitch]` now and where it is going, radians (yaw > 0: to the face's left).
    at: [f32; 2],
    target: [f32; 2],
    fixation_left_s: f32,
    looking_away: bool,
}

impl Gaze {
    pub fn new(fps: f32) -> Self {
        Self {
            dt: 1.0 / fps,
            at: [0.0; 2],
            target: [0.0; 2],
            fixation_left_s: 0.8,
            looking_away: false,
        }
    }

    /// `[yaw, pitch]` of both eyes for this frame, radians.
    pub fn frame(&mut self, p: &Prosody, rng: &mut Rng) -> [f32; 2] {
        self.fixation_left_s -= self.dt;
        let (u, a, b, duration) = (rng.unit(), rng.normal(), rng.normal(), rng.unit());
        if self.fixation_left_s <= 0.0 {
            let away_chance = if p.speaking { 0.08 } else { 0.2 };
            if !self.looking_away && u < away_chance {
                let side = if a >= 0.0 { 1.0 } else { -1.0 };
                self.target = [side * (6.0 + 6.0 * duration) * DEG, (-3.0 + 2.0 * b) * DEG];
                self.fixation_left_s = 0.4 + 0.8 * duration;
                self.looking_away = true;
            } else {
                self.target = [1.5 * a * DEG, 1.0 * b * DEG];
                self.fixation_left_s = 0.4 + 1.6 * duration;
                self.looking_away = false;
            }
        }
        let k = 1.0 - (-self.dt / SACCADE_TAU_S).exp();
        for i in 0..2 {
            self.at[i] += k * (self.target[i] - self.at[i]);
        }
        self.at
    }
}

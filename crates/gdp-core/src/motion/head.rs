//! Head motion and brows from prosody. The head nods (chin down a few degrees) on stressed words
//! and lifts a little on high pitch, drifts slowly in yaw and roll while speaking, and settles to
//! rest in silence; every angle goes through two one-pole smoothers, so it is smooth to the second
//! derivative. Brows rise on pitch accents (Cavé et al. 1996: brow raises align with F0 rises).

use super::prosody::Prosody;
use super::rng::Rng;

const DEG: f32 = std::f32::consts::PI / 180.0;

/// One step of a one-pole low-pass with time constant `tau_s`.
fn smooth(state: &mut f32, target: f32, tau_s: f32, dt: f32) -> f32 {
    *state += (1.0 - (-dt / tau_s).exp()) * (target - *state);
    *state
}

#[derive(Debug, Clone, Default)]
pub(super) struct HeadAndBrows {
    dt: f32,
    /// How much the speaker is talking, 0–1 (attack 0.15 s, release 0.8 s).
    activity: f32,
    /// Time left of the current nod's push, and time since the last one began.
    nod_left_s: f32,
    since_nod_s: f32,
    /// Slow random drifts (Ornstein–Uhlenbeck) of yaw and roll, degrees.
    drift: [f32; 2],
    /// Two smoothing stages per angle (yaw, pitch, roll) and for the brows.
    stage1: [f32; 4],
    stage2: [f32; 4],
    was_stressed: bool,
}

impl HeadAndBrows {
    pub fn new(fps: f32) -> Self {
        Self {
            dt: 1.0 / fps,
            since_nod_s: 1.0,
            ..Self::default()
        }
    }

    /// `([yaw, pitch, roll] radians, brow raise 0–1)` for this frame.
    pub fn frame(&mut self, p: &Prosody, rng: &mut Rng) -> ([f32; 3], f32) {
        let dt = self.dt;
        let tau = if p.speaking { 0.15 } else { 0.8 };
        smooth(&mut self.activity, f32::from(u8::from(p.speaking)), tau, dt);
        let stressed = p.speaking && (p.level_z > 1.0 || p.pitch_z > 1.0);
        self.since_nod_s += dt;
        if stressed && !self.was_stressed && self.since_nod_s > 0.45 {
            self.nod_left_s = 0.16;
            self.since_nod_s = 0.0;
        }
        self.was_stressed = stressed;
        let nod = if self.nod_left_s > 0.0 { 4.0 } else { 0.0 };
        self.nod_left_s -= dt;
        // dx = -x/τ dt + σ √(2/τ) dW: stationary standard deviation σ (yaw 2.5°, roll 1.5°).
        for (i, (sigma, tau_s)) in [(2.5f32, 1.2f32), (1.5, 1.6)].into_iter().enumerate() {
            let w = rng.normal();
            self.drift[i] += -self.drift[i] / tau_s * dt + sigma * (2.0 / tau_s * dt).sqrt() * w;
        }
        let lift = -0.8 * p.pitch_z.clamp(-2.0, 2.0) * f32::from(u8::from(p.pitch_hz.is_some()));
        let brow = if p.pitch_hz.is_some() {
            ((p.pitch_z - 0.6) / 1.4).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let targets = [
            self.activity * self.drift[0],
            self.activity * (nod + lift),
            self.activity * self.drift[1],
            brow,
        ];
        let taus = [0.12, 0.09, 0.15, 0.08];
        let mut out = [0.0f32; 4];
        for i in 0..4 {
            // Brows rise quickly and fall slowly.
            let t1 = if i == 3 && targets[3] < self.stage1[3] {
                0.3
            } else {
                taus[i]
            };
            let s1 = smooth(&mut self.stage1[i], targets[i], t1, dt);
            out[i] = smooth(&mut self.stage2[i], s1, taus[i], dt);
        }
        (
            [
                out[0].clamp(-8.0, 8.0) * DEG,
                out[1].clamp(-8.0, 8.0) * DEG,
                out[2].clamp(-8.0, 8.0) * DEG,
            ],
            out[3],
        )
    }
}

//! A face that lives: blinks, gaze, brows and head motion from the speech, on top of the network's
//! mouth. GDPnet animates the lower face only; this layer adds what an animator expects of a
//! talking character, from the same audio, causally (each frame from the audio up to its time), so
//! offline and live give the same motion, deterministic for a seed.
//!
//! `FaceMotion` `[T]` frames at the animation's rate: eyelid closure per eye, gaze (both eyes),
//! brow raise, head rotation. [`apply`] puts them on a mesh; [`arkit`] names them as ARKit curves.

pub mod apply;
pub mod arkit;
mod blinks;
mod gaze;
mod head;
mod prosody;
mod rng;

use blinks::Blinker;
use gaze::Gaze;
use head::HeadAndBrows;
use prosody::{ProsodyTracker, WINDOW};
use rng::Rng;

/// The layer's switches: on or off, how much (0 still … 1 natural … 2 lively), and the seed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotionConfig {
    pub enabled: bool,
    pub amount: f32,
    pub seed: u64,
}

impl Default for MotionConfig {
    fn default() -> Self {
        Self {
            enabled: true,
            amount: 1.0,
            seed: 0,
        }
    }
}

impl MotionConfig {
    pub const OFF: Self = Self {
        enabled: false,
        amount: 0.0,
        seed: 0,
    };
}

/// One frame of the layer.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct MotionFrame {
    /// Eyelid closure `[left, right]`, 0 open … 1 shut (ARKit eyeBlinkLeft/Right).
    pub blink: [f32; 2],
    /// Both eyes' `[yaw, pitch]`, radians: yaw > 0 looks to the face's left, pitch > 0 down.
    pub gaze: [f32; 2],
    /// Brow raise 0–1 (browInnerUp; the outer brows follow at 0.6 of it).
    pub brow: f32,
    /// Head `[yaw, pitch, roll]`, radians: yaw > 0 turns to the face's left, pitch > 0 nods the
    /// chin down, roll > 0 tilts toward the face's left shoulder.
    pub head: [f32; 3],
}

impl MotionFrame {
    /// Every part scaled by `amount` (eyelids saturate at shut).
    fn scaled(self, amount: f32) -> Self {
        Self {
            blink: self.blink.map(|b| (b * amount).min(1.0)),
            gaze: self.gaze.map(|g| g * amount),
            brow: (self.brow * amount).min(1.0),
            head: self.head.map(|h| h * amount),
        }
    }
}

/// Makes motion frames as 16 kHz audio arrives: frame `t` once the audio reaches `t / fps`.
#[derive(Debug, Clone)]
pub struct MotionGenerator {
    config: MotionConfig,
    fps: f32,
    rng: Rng,
    prosody: ProsodyTracker,
    blinks: Blinker,
    gaze: Gaze,
    head: HeadAndBrows,
    /// The last [`WINDOW`] samples heard, a ring written at `heard % WINDOW` (zeros before the
    /// start), and how many were heard.
    recent: Vec<f32>,
    heard: usize,
    /// The window in time order, assembled for each frame.
    window: Vec<f32>,
    next_frame: usize,
}

impl MotionGenerator {
    pub fn new(config: MotionConfig, fps: f32) -> Self {
        Self {
            config,
            fps,
            rng: Rng::new(config.seed),
            prosody: ProsodyTracker::new(fps),
            blinks: Blinker::new(fps),
            gaze: Gaze::new(fps),
            head: HeadAndBrows::new(fps),
            recent: vec![0.0; WINDOW],
            heard: 0,
            window: vec![0.0; WINDOW],
            next_frame: 0,
        }
    }

    pub fn config(&self) -> MotionConfig {
        self.config
    }

    /// The sample the frame `t`'s analysis window ends at.
    fn end_sample(&self, t: usize) -> usize {
        (t as f64 * 16_000.0 / f64::from(self.fps)).round() as usize
    }

    /// Adds `samples` (16 kHz mono) and returns the frames their end reaches, in order.
    pub fn push(&mut self, samples: &[f32]) -> Vec<MotionFrame> {
        let mut out = Vec::new();
        for &s in samples {
            while self.end_sample(self.next_frame) <= self.heard {
                out.push(self.next());
            }
            self.recent[self.heard % WINDOW] = s;
            self.heard += 1;
        }
        while self.end_sample(self.next_frame) <= self.heard {
            out.push(self.next());
        }
        out
    }

    /// Frames past the end of the audio, up to `frames` in all (silence is assumed after it).
    pub fn finish_to(&mut self, frames: usize) -> Vec<MotionFrame> {
        let mut out = Vec::new();
        while self.next_frame < frames {
            // Exactly the silence that makes the next frame due: one frame each time.
            let due = self.end_sample(self.next_frame).saturating_sub(self.heard);
            out.extend(self.push(&vec![0.0; due]));
        }
        out
    }

    fn next(&mut self) -> MotionFrame {
        self.next_frame += 1;
        if !self.config.enabled {
            return MotionFrame::default();
        }
        let split = self.heard % WINDOW;
        self.window[..WINDOW - split].copy_from_slice(&self.recent[split..]);
        self.window[WINDOW - split..].copy_from_slice(&self.recent[..split]);
        let p = self.prosody.frame(&self.window);
        let blink = self.blinks.frame(&p, &mut self.rng);
        let gaze = self.gaze.frame(&p, &mut self.rng);
        let (head, brow) = self.head.frame(&p, &mut self.rng);
        MotionFrame {
            blink,
            gaze,
            brow,
            head,
        }
        .scaled(self.config.amount)
    }
}

/// The layer's frames for a whole clip: `frames` frames at `fps` from 16 kHz `samples`.
pub fn face_motion(
    samples: &[f32],
    fps: f32,
    frames: usize,
    config: MotionConfig,
) -> Vec<MotionFrame> {
    let mut generator = MotionGenerator::new(config, fps);
    let mut out = generator.push(samples);
    out.truncate(frames);
    out.extend(generator.finish_to(frames));
    out
}

#[cfg(test)]
mod tests;

//! `Playback`: the clock the animation follows. With an audio device the audio player's position
//! is the clock (so lips stay in sync even when the device stalls); without one, wall time scaled
//! by the speed. Time comes in through `tick(now)`, so tests drive it with synthetic instants.

use std::num::NonZero;
use std::time::{Duration, Instant};

use gdp_core::AudioClip;

/// Audio output, when the machine has a device.
pub struct AudioOut {
    _device: rodio::MixerDeviceSink,
    player: rodio::Player,
    samples: Vec<f32>,
}

impl AudioOut {
    /// Opens the default output; `Err` (with the reason) when there is none, e.g. under CI.
    pub fn open(clip: &AudioClip) -> Result<Self, String> {
        let mut device =
            rodio::DeviceSinkBuilder::open_default_sink().map_err(|e| e.to_string())?;
        device.log_on_drop(false);
        let player = rodio::Player::connect_new(device.mixer());
        player.pause();
        let out = Self {
            _device: device,
            player,
            samples: clip.samples().to_vec(),
        };
        out.queue();
        Ok(out)
    }

    pub fn is_paused(&self) -> bool {
        self.player.is_paused()
    }

    pub fn play(&self) {
        self.player.play();
    }

    fn queue(&self) {
        let rate = NonZero::new(AudioClip::SAMPLE_RATE_HZ).expect("non-zero rate");
        self.player.append(rodio::buffer::SamplesBuffer::new(
            NonZero::new(1).expect("one channel"),
            rate,
            self.samples.clone(),
        ));
    }

    /// Swaps in other audio (e.g. the noisy clip) keeping the position.
    pub fn replace(&mut self, clip: &AudioClip, position_secs: f64) {
        self.samples = clip.samples().to_vec();
        let paused = self.player.is_paused();
        self.player.clear();
        self.queue();
        if let Err(e) = self.player.try_seek(Duration::from_secs_f64(position_secs)) {
            eprintln!("audio: could not seek to {position_secs:.2} s ({e}); the sound may be out of step until the next seek");
        }
        if !paused {
            self.player.play();
        }
    }
}

pub struct Playback {
    pub playing: bool,
    pub looping: bool,
    speed: f32,
    position_secs: f64,
    duration_secs: f64,
    last_tick: Option<Instant>,
    pub audio: Option<AudioOut>,
}

impl Playback {
    pub fn new(duration_secs: f64, audio: Option<AudioOut>) -> Self {
        Self {
            playing: false,
            looping: true,
            speed: 1.0,
            position_secs: 0.0,
            duration_secs,
            last_tick: None,
            audio,
        }
    }

    pub fn position_secs(&self) -> f64 {
        self.position_secs
    }

    pub fn duration_secs(&self) -> f64 {
        self.duration_secs
    }

    pub fn speed(&self) -> f32 {
        self.speed
    }

    pub fn set_speed(&mut self, speed: f32) {
        self.speed = speed.clamp(0.1, 4.0);
        if let Some(a) = &self.audio {
            a.player.set_speed(self.speed);
        }
    }

    pub fn set_playing(&mut self, playing: bool) {
        if playing && self.position_secs >= self.duration_secs {
            self.seek(0.0);
        }
        self.playing = playing;
        self.last_tick = None;
        if let Some(a) = &self.audio {
            if playing {
                a.player.play()
            } else {
                a.player.pause()
            }
        }
    }

    pub fn seek(&mut self, secs: f64) {
        self.position_secs = secs.clamp(0.0, self.duration_secs);
        if let Some(a) = &self.audio {
            if a.player.empty() {
                a.queue();
            }
            if let Err(e) = a
                .player
                .try_seek(Duration::from_secs_f64(self.position_secs))
            {
                eprintln!("audio: could not seek to {:.2} s ({e}); the sound may be out of step until the next seek", self.position_secs);
            }
        }
    }

    /// Advances the clock to `now`; returns the position to show.
    pub fn tick(&mut self, now: Instant) -> f64 {
        if self.playing {
            let audio_pos = self
                .audio
                .as_ref()
                .filter(|a| !a.player.empty())
                .map(|a| a.player.get_pos().as_secs_f64());
            self.position_secs = match (audio_pos, self.last_tick) {
                (Some(pos), _) => pos,
                (None, Some(last)) => {
                    self.position_secs + now.duration_since(last).as_secs_f64() * self.speed as f64
                }
                (None, None) => self.position_secs,
            };
            if self.position_secs >= self.duration_secs {
                if self.looping {
                    self.seek(0.0);
                } else {
                    self.position_secs = self.duration_secs;
                    self.set_playing(false);
                }
            }
        }
        self.last_tick = Some(now);
        self.position_secs
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wall_clock_playback_advances_with_speed_loops_and_stops() {
        let t0 = Instant::now();
        let mut p = Playback::new(2.0, None);
        p.set_playing(true);
        p.tick(t0);
        assert!((p.tick(t0 + Duration::from_millis(500)) - 0.5).abs() < 1e-9);
        p.set_speed(2.0);
        assert!((p.tick(t0 + Duration::from_millis(1000)) - 1.5).abs() < 1e-9);
        p.tick(t0 + Duration::from_millis(1300));
        assert_eq!(p.position_secs(), 0.0, "looped back to the start");
        p.looping = false;
        p.seek(1.9);
        p.tick(t0 + Duration::from_millis(1400));
        assert_eq!(p.position_secs(), 2.0);
        assert!(!p.playing, "stops at the end without looping");
        p.set_playing(false);
        assert_eq!(
            p.tick(t0 + Duration::from_secs(9)),
            2.0,
            "paused: the clock holds"
        );
    }
}

//! Live animation: `--mic` (the default input device) and `--stream clip.wav` (a file fed at real
//! time through the same streaming path). A worker thread runs `gdp_core::stream::Streamer`; the
//! window shows the newest final frame. For a file, the audio is played back delayed by the
//! look-ahead, so sound and lips line up as they would after a live system's audio delay.

use std::sync::mpsc::{channel, Receiver, Sender};
use std::time::{Duration, Instant};

use anyhow::{bail, Context, Result};
use gdp_core::audio::resample::StreamResampler;
use gdp_core::live::LiveReceivers;
use gdp_core::stream::{StreamFrame, Streamer};
use gdp_core::AudioClip;
use rodio::cpal::traits::{DeviceTrait, HostTrait, StreamTrait};

/// Where the live speech comes from.
pub enum LiveSource {
    Clip(AudioClip),
    Microphone,
}

pub struct Live {
    frames: Receiver<Result<StreamFrame, String>>,
    /// The newest frame.
    pub latest: Option<StreamFrame>,
    pub lookahead_ms: f64,
    /// What the panel says about the source.
    pub note: String,
    /// The live receivers each frame is sent to ("VMC receiver 127.0.0.1:39539").
    pub sending_to: Vec<String>,
    pub error: Option<String>,
    /// Frames received, and when the first and the newest came.
    pub count: usize,
    pub first_at: Option<Instant>,
    pub last_at: Option<Instant>,
    /// Keeps the microphone open.
    _input: Option<rodio::cpal::Stream>,
}

/// Runs `streamer` over the 16 kHz pieces arriving on `audio`, sending every frame to the live
/// `receivers` and on to the window.
fn worker(
    mut streamer: Streamer,
    mut receivers: LiveReceivers,
    audio: Receiver<Vec<f32>>,
    rate_hz: u32,
    frames: Sender<Result<StreamFrame, String>>,
) {
    let mut resampler = StreamResampler::new(rate_hz, AudioClip::SAMPLE_RATE_HZ);
    let mut send = |out: gdp_core::Result<Vec<StreamFrame>>| match out {
        Ok(fs) => fs.into_iter().all(|f| {
            for e in receivers.send(&f) {
                eprintln!("warning: {e} (the stream goes on; later failures are counted)");
            }
            frames.send(Ok(f)).is_ok()
        }),
        Err(e) => {
            // The window is the only one to tell; if it is gone, so is the need.
            frames.send(Err(e.to_string())).ok();
            false
        }
    };
    for piece in audio {
        if !send(streamer.push(&resampler.push(&piece))) {
            return;
        }
    }
    let tail = resampler.finish();
    if send(streamer.push(&tail)) {
        send(streamer.finish());
    }
}

impl Live {
    /// Streams `source` through `streamer`, each frame to `receivers` too.
    pub fn start(source: LiveSource, streamer: Streamer, receivers: LiveReceivers) -> Result<Self> {
        let lookahead_ms = streamer.lookahead_ms();
        let sending_to = receivers.names().map(str::to_string).collect();
        let (audio_tx, audio_rx) = channel::<Vec<f32>>();
        let (frames_tx, frames_rx) = channel();
        let (rate, input, note) = match source {
            LiveSource::Clip(clip) => {
                let piece = AudioClip::SAMPLE_RATE_HZ as usize / 100;
                let samples = clip.samples().to_vec();
                std::thread::spawn(move || {
                    let started = Instant::now();
                    for (k, chunk) in samples.chunks(piece).enumerate() {
                        let due = Duration::from_secs_f64(
                            ((k + 1) * piece) as f64 / AudioClip::SAMPLE_RATE_HZ as f64,
                        );
                        if let Some(wait) = due.checked_sub(started.elapsed()) {
                            std::thread::sleep(wait);
                        }
                        if audio_tx.send(chunk.to_vec()).is_err() {
                            return;
                        }
                    }
                });
                (
                    AudioClip::SAMPLE_RATE_HZ,
                    None,
                    format!("live: {} fed at real time", clip.source.display()),
                )
            }
            LiveSource::Microphone => {
                let (stream, rate, name) = open_microphone(audio_tx)?;
                (
                    rate,
                    Some(stream),
                    format!("live: microphone {name} at {rate} Hz"),
                )
            }
        };
        std::thread::spawn(move || worker(streamer, receivers, audio_rx, rate, frames_tx));
        Ok(Self {
            frames: frames_rx,
            latest: None,
            lookahead_ms,
            note,
            sending_to,
            error: None,
            count: 0,
            first_at: None,
            last_at: None,
            _input: input,
        })
    }

    /// Frames per second arriving, between the first and the newest.
    pub fn arrival_fps(&self) -> Option<f64> {
        let secs = self.last_at?.duration_since(self.first_at?).as_secs_f64();
        (secs > 0.0).then(|| (self.count - 1) as f64 / secs)
    }

    /// Takes the frames that arrived; keeps the newest.
    pub fn poll(&mut self) {
        while let Ok(frame) = self.frames.try_recv() {
            match frame {
                Ok(f) => {
                    self.count += 1;
                    let now = Instant::now();
                    self.first_at.get_or_insert(now);
                    self.last_at = Some(now);
                    self.latest = Some(f);
                }
                Err(e) => self.error = Some(e),
            }
        }
    }
}

/// The default input device, mixed to mono, sending pieces on `tx`; with its rate and name.
fn open_microphone(tx: Sender<Vec<f32>>) -> Result<(rodio::cpal::Stream, u32, String)> {
    let host = rodio::cpal::default_host();
    let Some(device) = host.default_input_device() else {
        bail!(
            "no audio input device (no microphone found by {:?})",
            host.id()
        );
    };
    let name = device
        .description()
        .map(|d| d.to_string())
        .unwrap_or_else(|_| "default".into());
    let supported = device
        .default_input_config()
        .context("the input device has no usable configuration")?;
    let config = supported.config();
    let channels = config.channels as usize;
    let format = supported.sample_format();
    let err = |e: rodio::cpal::Error| eprintln!("microphone: {e}");
    let mono = move |data: &rodio::cpal::Data| -> Option<Vec<f32>> {
        use rodio::cpal::SampleFormat;
        let interleaved: Vec<f32> = match format {
            SampleFormat::F32 => data.as_slice::<f32>()?.to_vec(),
            SampleFormat::I16 => data
                .as_slice::<i16>()?
                .iter()
                .map(|&s| s as f32 / 32768.0)
                .collect(),
            SampleFormat::I32 => data
                .as_slice::<i32>()?
                .iter()
                .map(|&s| s as f32 / 2_147_483_648.0)
                .collect(),
            _ => return None,
        };
        Some(
            interleaved
                .chunks_exact(channels)
                .map(|f| f.iter().sum::<f32>() / channels as f32)
                .collect(),
        )
    };
    let stream = device
        .build_input_stream_raw(
            config,
            format,
            move |data: &rodio::cpal::Data, _: &rodio::cpal::InputCallbackInfo| {
                if let Some(piece) = mono(data) {
                    // The streamer is gone only when the window closed.
                    tx.send(piece).ok();
                }
            },
            err,
            None,
        )
        .with_context(|| {
            format!(
                "opening the microphone {name} ({format:?}, {} Hz, {channels} channels)",
                config.sample_rate
            )
        })?;
    stream.play().context("starting the microphone")?;
    Ok((stream, config.sample_rate, name))
}

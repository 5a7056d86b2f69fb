//! `gdp stream`: raw PCM on stdin (or a WAV paced like a live source), one JSON line per animation
//! frame on stdout as soon as it is final — its time and the ARKit weights — flushed per frame;
//! with `--vmc` and `--live-link`, the same weights to a VTuber tool (VMC protocol) and to Unreal
//! Engine (Live Link Face packets) as each frame comes.

use std::io::{BufWriter, Read, Write};
use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::{bail, Context, Result};
use gdp_core::audio::clip::{MAX_RATE_HZ, MIN_RATE_HZ};
use gdp_core::audio::resample::StreamResampler;
use gdp_core::cli::{
    LiveReceiverArgs, ModelArgs, MotionArgs, StreamWindowArgs, StyleArgs, WhisperArgs,
};
use gdp_core::live::LiveReceivers;
use gdp_core::npy_recorder::NpyRecorder;
use gdp_core::rig::arkit::in_arkit_spelling;
use gdp_core::shipped::Shipped;
use gdp_core::stream::{StreamFrame, Streamer};
use gdp_core::AudioClip;

use crate::animate::{check_writable, OutputKind};

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum PcmFormat {
    /// Signed 16-bit little-endian.
    S16le,
    /// 32-bit float little-endian.
    F32le,
}

impl PcmFormat {
    fn bytes(self) -> usize {
        match self {
            Self::S16le => 2,
            Self::F32le => 4,
        }
    }

    fn decode(self, b: &[u8]) -> f32 {
        match self {
            Self::S16le => i16::from_le_bytes([b[0], b[1]]) as f32 / 32768.0,
            Self::F32le => f32::from_le_bytes([b[0], b[1], b[2], b[3]]),
        }
    }
}

#[derive(clap::Args)]
pub struct StreamArgs {
    /// Sample format of the PCM on stdin.
    #[arg(long, value_enum, default_value = "s16le")]
    pub format: PcmFormat,
    /// Sample rate of the PCM on stdin, 8000–192000 (resampled to 16 kHz as it arrives).
    #[arg(long, default_value_t = 16_000)]
    pub rate: u32,
    /// Interleaved channels on stdin (mixed to mono).
    #[arg(long, default_value_t = 1)]
    pub channels: usize,
    /// Read this WAV/FLAC instead of stdin, paced at real time like a live source (for demos).
    #[arg(long, value_name = "CLIP")]
    pub realtime: Option<PathBuf>,
    /// Also record the animation to this .npy ([T, N, 3] float32, as `gdp animate --out x.npy`),
    /// written as it goes: after every frame it is a valid file of the frames so far, so Ctrl-C or
    /// a closed pipe keeps everything streamed.
    #[arg(long)]
    pub out: Option<PathBuf>,
    #[command(flatten)]
    pub style: StyleArgs,
    #[command(flatten)]
    pub net: ModelArgs,
    #[command(flatten)]
    pub whisper: WhisperArgs,
    /// Threads the stream runs on (its passes are too small to split well: more threads cost more
    /// CPU for the same latency on a 2-core CPU).
    #[arg(long, default_value_t = gdp_core::stream::DEFAULT_THREADS)]
    pub threads: usize,
    #[command(flatten)]
    pub live: LiveReceiverArgs,
    #[command(flatten)]
    pub motion: MotionArgs,
    #[command(flatten)]
    pub window: StreamWindowArgs,
}

/// Appends the next piece of mono samples; `false` once the input has ended.
type PcmSource = Box<dyn FnMut(&mut Vec<f32>) -> Result<bool>>;

/// Writes frames as JSON lines, sends them to live receivers, and records them for `--out`.
struct Sink<W: Write> {
    out: W,
    names: Vec<String>,
    live: LiveReceivers,
    recorder: Option<NpyRecorder>,
    /// stdout was closed by its reader (`gdp stream | head`): the stream stops, the recording is kept.
    stdout_closed: bool,
    /// The recording carries the motion layer (--mesh-motion).
    mesh_motion: bool,
}

impl<W: Write> Sink<W> {
    fn write(&mut self, frames: Vec<StreamFrame>, streamer: &Streamer) -> Result<()> {
        match self.write_frames(frames, streamer) {
            Err(e) if is_broken_pipe(&e) => {
                self.stdout_closed = true;
                Ok(())
            }
            other => other,
        }
    }

    fn write_frames(&mut self, frames: Vec<StreamFrame>, streamer: &Streamer) -> Result<()> {
        for f in frames {
            let weights: serde_json::Map<String, serde_json::Value> = self
                .names
                .iter()
                .zip(&f.weights)
                .map(|(n, w)| {
                    (
                        n.clone(),
                        serde_json::json!((f64::from(*w) * 1e5).round() / 1e5),
                    )
                })
                .collect();
            let mut line = serde_json::json!({"frame": f.index, "time": (f.time_secs * 1e4).round() / 1e4, "weights": weights});
            if let Some(m) = &f.motion {
                let r = |v: f32| (f64::from(v) * 1e5).round() / 1e5;
                line["head"] = serde_json::json!(m.head.map(r));
                line["gaze"] = serde_json::json!(m.gaze.map(r));
            }
            // The live receivers first: they animate a character now, stdout may be a slow pipe.
            for e in self.live.send(&f) {
                eprintln!("warning: {e} (the stream goes on; later failures are counted)");
            }
            // The recording first too: it must hold every frame a reader has seen.
            if let Some(recorder) = &mut self.recorder {
                if self.mesh_motion {
                    recorder.push(&streamer.moved(&f))?;
                } else {
                    recorder.push(&f.vertices)?;
                }
            }
            writeln!(self.out, "{line}")?;
            self.out.flush()?;
        }
        Ok(())
    }
}

/// Whether `e` is a write to a pipe whose reader has gone.
fn is_broken_pipe(e: &anyhow::Error) -> bool {
    e.downcast_ref::<std::io::Error>()
        .is_some_and(|e| e.kind() == std::io::ErrorKind::BrokenPipe)
}

pub fn run(args: StreamArgs) -> Result<()> {
    if !(MIN_RATE_HZ..=MAX_RATE_HZ).contains(&args.rate) {
        bail!(
            "--rate {} Hz is outside the supported {MIN_RATE_HZ}–{MAX_RATE_HZ} Hz",
            args.rate
        );
    }
    if !(1..=64).contains(&args.channels) {
        bail!("--channels {} is not 1–64", args.channels);
    }
    if let Some(out) = &args.out {
        match OutputKind::of(out)? {
            OutputKind::Npy => check_writable(out, OutputKind::Npy)?,
            _ => bail!(
                "{}: gdp stream records .npy only; write the .npy, then `gdp animate` makes the other files",
                out.display()
            ),
        }
    }
    let template_path = args.net.template_path()?;
    let rig = Shipped::FaceRig.if_present();
    let streamer = Streamer::load(
        &args.net.model_path()?,
        args.whisper.streaming(),
        &template_path,
        rig.as_deref(),
        &args.style.style,
        args.window.config()?,
    )?
    .with_threads(args.threads)?;
    // The motion layer's eye and brow shapes come from the face's rig, when it has one.
    let shapes = match &rig {
        Some(path) => Some(gdp_core::Rig::load(path)?.in_millimetres()),
        None => None,
    };
    let mut streamer = streamer.with_motion(args.motion.config()?, shapes.as_ref());
    let names = in_arkit_spelling(&streamer.weight_names());
    let live = LiveReceivers::new(&args.live.spec(), &names, streamer.fps())?;
    for receiver in live.names() {
        eprintln!(
            "sending each frame's {} weights to the {receiver}",
            names.len()
        );
    }
    let (rate, mut source): (u32, PcmSource) = match &args.realtime {
        Some(path) => (
            AudioClip::SAMPLE_RATE_HZ,
            paced_clip(AudioClip::load(path)?),
        ),
        None => (args.rate, stdin_pcm(args.format, args.channels)),
    };
    let mut resampler = StreamResampler::new(rate, AudioClip::SAMPLE_RATE_HZ);
    let input_lookahead_ms = resampler.lookahead_input_samples() * 1e3 / rate as f64;
    let c = streamer.config();
    eprintln!(
        "streaming at {} fps: look-ahead {:.0} ms (encoder windows {} ms of context, {} ms hops, {} ms of right context; GdpNet's window){}",
        streamer.fps(),
        streamer.lookahead_ms() + input_lookahead_ms,
        c.context_frames * 20,
        c.hop_frames * 20,
        c.right_frames * 20,
        if input_lookahead_ms > 0.0 { format!(", of which {input_lookahead_ms:.1} ms for resampling {rate} Hz") } else { String::new() }
    );
    let recorder = args
        .out
        .as_deref()
        .map(|path| NpyRecorder::create(path, streamer.template().num_vertices()))
        .transpose()?;
    let stdout = std::io::stdout();
    let mut sink = Sink {
        out: BufWriter::new(stdout.lock()),
        names,
        live,
        recorder,
        stdout_closed: false,
        mesh_motion: args.motion.mesh_motion,
    };
    let streamed = stream_all(&mut streamer, &mut resampler, &mut source, &mut sink);
    for (receiver, failed) in sink.live.failures() {
        eprintln!("warning: {failed} frames could not be sent to the {receiver}");
    }
    if sink.stdout_closed {
        eprintln!("stdout was closed: the stream stopped there");
    }
    if let Some(recorder) = sink.recorder.take() {
        let path = recorder.path().to_path_buf();
        if recorder.frames() == 0 && streamed.is_err() {
            // Nothing was streamed: no empty recording left behind.
            let _ = std::fs::remove_file(&path);
        } else {
            let frames = recorder.finish()?;
            eprintln!("{frames} frames -> {}", path.display());
        }
    }
    streamed
}

/// Feeds the source through the stream into the sink until the input ends or stdout is closed.
fn stream_all<W: Write>(
    streamer: &mut Streamer,
    resampler: &mut StreamResampler,
    source: &mut PcmSource,
    sink: &mut Sink<W>,
) -> Result<()> {
    let mut chunk = Vec::new();
    loop {
        chunk.clear();
        let more = source(&mut chunk)?;
        let samples = resampler.push(&chunk);
        let frames = streamer.push(&samples)?;
        sink.write(frames, streamer)?;
        if sink.stdout_closed {
            return Ok(());
        }
        if !more {
            break;
        }
    }
    let tail = resampler.finish();
    let frames = streamer.push(&tail)?;
    sink.write(frames, streamer)?;
    let frames = streamer.finish()?;
    sink.write(frames, streamer)
}

/// Reads stdin in pieces of up to 10 ms at 48 kHz; `false` at the end of input. A trailing partial
/// sample is an error (the stream was cut mid-sample).
fn stdin_pcm(format: PcmFormat, channels: usize) -> PcmSource {
    let frame_bytes = format.bytes() * channels;
    let mut pending: Vec<u8> = Vec::new();
    let mut stdin = std::io::stdin();
    let mut buf = vec![0u8; 480 * frame_bytes];
    let mut first = true;
    Box::new(move |out| {
        let n = stdin.read(&mut buf).context("reading PCM from stdin")?;
        pending.extend_from_slice(&buf[..n]);
        if first && (pending.len() >= 12 || n == 0) {
            first = false;
            if let Some(kind) = container_on_stdin(&pending) {
                bail!("stdin starts with a {kind} header, and gdp stream reads raw PCM: give the file with --realtime FILE, or pipe raw samples (ffmpeg -i FILE -f s16le -ac 1 -ar 16000 -)");
            }
        }
        if first {
            return Ok(true);
        }
        let whole = pending.len() / frame_bytes * frame_bytes;
        for frame in pending[..whole].chunks_exact(frame_bytes) {
            let sum: f32 = frame
                .chunks_exact(format.bytes())
                .map(|b| format.decode(b))
                .sum();
            out.push(sum / channels as f32);
        }
        pending.drain(..whole);
        if n == 0 && !pending.is_empty() {
            bail!(
                "stdin ended inside a sample: {} stray bytes (is --format or --channels right?)",
                pending.len()
            );
        }
        Ok(n > 0)
    })
}

/// The audio file format whose header `bytes` start with, if any (read as PCM, a header would be
/// a burst of noise).
fn container_on_stdin(bytes: &[u8]) -> Option<&'static str> {
    if bytes.starts_with(b"RIFF") || bytes.starts_with(b"RIFX") {
        Some("WAV")
    } else if bytes.starts_with(b"fLaC") {
        Some("FLAC")
    } else if bytes.starts_with(b"OggS") {
        Some("Ogg")
    } else if bytes.starts_with(b"ID3") {
        Some("MP3")
    } else {
        None
    }
}

/// A clip handed out 10 ms at a time, each piece when the wall clock reaches it.
fn paced_clip(clip: AudioClip) -> PcmSource {
    let started = Instant::now();
    let piece = AudioClip::SAMPLE_RATE_HZ as usize / 100;
    let mut at = 0usize;
    Box::new(move |out| {
        let samples = clip.samples();
        let due = Duration::from_secs_f64((at + piece) as f64 / AudioClip::SAMPLE_RATE_HZ as f64);
        if let Some(wait) = due.checked_sub(started.elapsed()) {
            std::thread::sleep(wait);
        }
        let end = (at + piece).min(samples.len());
        out.extend_from_slice(&samples[at..end]);
        at = end;
        Ok(at < samples.len())
    })
}

//! `gdp bench-stream`: the live path's latency and cost. A clip is fed at real time in 10 ms pieces,
//! as a microphone would deliver it; for each frame, latency = when the frame came out − when the
//! speech at its time arrived (the look-ahead plus the compute). p50 and p99 per thread count, and
//! the CPU the process used per second of speech: paced so, and with the same pieces fed back to
//! back (the same work without the waits; a core that idles between passes runs them slower, so
//! the paced share is the larger, by how much depending on the CPU and its power management).

use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use gdp_core::cli::{ModelArgs, StreamWindowArgs, WhisperArgs};
use gdp_core::shipped::Shipped;
use gdp_core::stream::Streamer;
use gdp_core::AudioClip;

#[derive(clap::Args)]
pub struct BenchStreamArgs {
    /// The clip to stream (default: the test clip of the checkout).
    #[arg(long)]
    pub clip: Option<PathBuf>,
    #[command(flatten)]
    pub net: ModelArgs,
    #[command(flatten)]
    pub whisper: WhisperArgs,
    /// Thread counts.
    #[arg(long, value_delimiter = ',', default_value = "1,2")]
    pub threads: Vec<usize>,
    #[command(flatten)]
    pub window: StreamWindowArgs,
}

/// User + system CPU seconds of this process so far (Linux `/proc/self/stat`).
fn cpu_secs() -> Result<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").context("reading /proc/self/stat")?;
    let after = stat
        .rsplit_once(") ")
        .map(|(_, s)| s)
        .context("parsing /proc/self/stat")?;
    let fields: Vec<&str> = after.split_whitespace().collect();
    let ticks: f64 = fields[11].parse::<f64>()? + fields[12].parse::<f64>()?;
    Ok(ticks / 100.0)
}

fn percentile(sorted: &[f64], p: f64) -> f64 {
    sorted[((sorted.len() - 1) as f64 * p).round() as usize]
}

pub fn run(args: BenchStreamArgs) -> Result<()> {
    let clip_path = args.clip.unwrap_or_else(|| {
        gdp_core::shipped::workspace_dir().join("tests/data/speech/espeak_fox_16k.wav")
    });
    let clip = AudioClip::load(&clip_path)?;
    let piece = AudioClip::SAMPLE_RATE_HZ as usize / 100;
    println!(
        "| threads | look-ahead | latency p50 | latency p99 | CPU per second of speech | the same, back to back |"
    );
    println!("|---|---|---|---|---|---|");
    for &threads in &args.threads {
        let load = || -> Result<Streamer> {
            let rig = Shipped::FaceRig.if_present();
            Ok(Streamer::load(
                &args.net.model_path()?,
                args.whisper.streaming(),
                &args.net.template_path()?,
                rig.as_deref(),
                "0",
                args.window.config()?,
            )?
            .with_threads(threads)?)
        };
        let mut streamer = load()?;
        let mut latencies = Vec::new();
        let cpu0 = cpu_secs()?;
        let started = Instant::now();
        for (k, chunk) in clip.samples().chunks(piece).enumerate() {
            let due = Duration::from_secs_f64(
                ((k + 1) * piece) as f64 / AudioClip::SAMPLE_RATE_HZ as f64,
            );
            if let Some(wait) = due.checked_sub(started.elapsed()) {
                std::thread::sleep(wait);
            }
            let frames = streamer.push(chunk)?;
            let now = started.elapsed().as_secs_f64();
            latencies.extend(frames.iter().map(|f| now - f.time_secs));
        }
        // The end of speech is not live: frames owed at the end are not latencies.
        streamer.finish()?;
        let cpu = (cpu_secs()? - cpu0) / clip.duration_secs();
        let mut unpaced = load()?;
        let cpu0 = cpu_secs()?;
        for chunk in clip.samples().chunks(piece) {
            unpaced.push(chunk)?;
        }
        let cpu_back_to_back = (cpu_secs()? - cpu0) / clip.duration_secs();
        latencies.sort_by(f64::total_cmp);
        println!(
            "| {threads} | {:.0} ms | {:.0} ms | {:.0} ms | {:.0} % of one core | {:.0} % |",
            streamer.lookahead_ms(),
            percentile(&latencies, 0.5) * 1e3,
            percentile(&latencies, 0.99) * 1e3,
            cpu * 100.0,
            cpu_back_to_back * 100.0
        );
    }
    println!(
        "({:.1} s of {}, fed at real time in 10 ms pieces, then back to back)",
        clip.duration_secs(),
        clip_path.display()
    );
    Ok(())
}

//! `gdp bench-motion`: what the motion layer (blinks, gaze, brows, head) costs per second of
//! speech, beside what the network and its front-end cost on the same clip in the same run.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Result;
use gdp_core::features::{FrontEnd, WhisperEncoder};
use gdp_core::motion::{face_motion, MotionConfig};
use gdp_core::shipped::Shipped;
use gdp_core::{AudioClip, GdpNet, Template};

#[derive(clap::Args)]
pub struct BenchMotionArgs {
    /// The clip (default: the test clip of the checkout).
    #[arg(long)]
    pub clip: Option<PathBuf>,
    /// Runs of each, the fastest kept.
    #[arg(long, default_value_t = 5)]
    pub runs: usize,
}

/// The fastest of `runs` timings of `f`, seconds.
fn fastest(runs: usize, mut f: impl FnMut() -> Result<()>) -> Result<f64> {
    let mut best = f64::MAX;
    for _ in 0..runs.max(1) {
        let t = Instant::now();
        f()?;
        best = best.min(t.elapsed().as_secs_f64());
    }
    Ok(best)
}

pub fn run(args: BenchMotionArgs) -> Result<()> {
    let clip = args.clip.unwrap_or_else(|| {
        gdp_core::shipped::workspace_dir().join("tests/data/speech/espeak_fox_16k.wav")
    });
    let audio = AudioClip::load(&clip)?;
    let net = GdpNet::load(Shipped::Model.or_default(None)?)?;
    let template = Template::load(Shipped::Template.or_default(None)?)?;
    let whisper = WhisperEncoder::load(Shipped::Whisper.or_default(None)?)?;
    let style = net.style("0")?;
    let frames = (audio.duration_secs() * 60.0).round() as usize;
    let network = fastest(args.runs, || {
        net.animate_template(&whisper.features(&audio)?, &style, &template)?;
        Ok(())
    })?;
    let motion = fastest(args.runs, || {
        face_motion(audio.samples(), 60.0, frames, MotionConfig::default());
        Ok(())
    })?;
    let speech = audio.duration_secs();
    println!(
        "{:.1} s of speech: front-end + network {:.1} ms ({:.2} ms per s), motion layer {:.2} ms ({:.3} ms per s): the layer is {:.1} % of the network's time",
        speech,
        network * 1e3,
        network * 1e3 / speech,
        motion * 1e3,
        motion * 1e3 / speech,
        100.0 * motion / network
    );
    Ok(())
}

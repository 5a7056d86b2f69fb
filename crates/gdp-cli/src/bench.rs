//! `gdp bench`: GdpNet throughput beside PyTorch on the same weights and features, in one run.
//!
//! The PyTorch side (`python -m gdp_train.bench_peer`) writes random models and features and times
//! itself; this side loads the very same files and times the Rust engine under the same thread
//! counts and batch sizes, then prints frames/s for both and their ratio.

use std::path::PathBuf;
use std::process::Command;
use std::time::Instant;

use anyhow::{bail, Result};
use gdp_core::{features::npy::read_features_npy, GdpNet};
use serde::Deserialize;

use crate::python_peer::{comma_list, run_peer};

#[derive(clap::Args)]
pub struct BenchArgs {
    /// Python with torch installed (the venv .ci/run makes).
    #[arg(long, default_value = "python3")]
    pub python: PathBuf,
    /// Vertex counts to benchmark (5023 = FLAME/VOCASET, 468 = MediaPipe face).
    #[arg(long, value_delimiter = ',', default_value = "5023,468")]
    pub vertices: Vec<usize>,
    /// Clip lengths in animation frames (240 = 4 s, 3600 = 60 s at 60 fps).
    #[arg(long, value_delimiter = ',', default_value = "240,3600")]
    pub frames: Vec<usize>,
    /// Thread counts.
    #[arg(long, value_delimiter = ',', default_value = "1,2")]
    pub threads: Vec<usize>,
    /// Frames per batch (the shortest clip is also run at batch 1).
    #[arg(long, default_value_t = 256)]
    pub batch: usize,
    /// Also measure peak memory for a 10-minute clip at the first vertex count.
    #[arg(long)]
    pub memory: bool,
    /// Internal: run only the memory probe for this many frames (used by --memory in a child process).
    #[arg(long, hide = true)]
    pub memory_probe: Option<usize>,
    /// Working folder for the shared models and features.
    #[arg(long, default_value = "target/bench-gdpnet")]
    pub dir: PathBuf,
}

#[derive(Deserialize)]
struct PeerTiming {
    vertices: usize,
    frames: usize,
    threads: usize,
    batch: usize,
    secs: f64,
}

pub fn run(args: BenchArgs) -> Result<()> {
    if let Some(frames) = args.memory_probe {
        return memory_probe(&args, frames);
    }
    let peers: Vec<PeerTiming> = run_peer(
        &args.python,
        "gdp_train.bench_peer",
        &args.dir,
        &[
            "--vertices".into(),
            comma_list(&args.vertices),
            "--frames".into(),
            comma_list(&args.frames),
            "--threads".into(),
            comma_list(&args.threads),
            "--batch".into(),
            args.batch.to_string(),
        ],
        "the PyTorch peer",
    )?;

    println!("GdpNet forward (dense + attention, D=384, S=8, W=16), best of 5; frames/s");
    println!(
        "{:>6} {:>6} {:>6} {:>7} {:>12} {:>12} {:>8}",
        "N", "frames", "batch", "threads", "rust", "pytorch", "ratio"
    );
    for p in &peers {
        let net = GdpNet::load(args.dir.join(format!("model_{}.safetensors", p.vertices)))?;
        let feats = read_features_npy(
            &args.dir.join(format!("features_{}.npy", p.frames)),
            net.config().fps,
        )?;
        let style = net.style("0")?;
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(p.threads)
            .build()?;
        let secs = pool.install(|| -> Result<f64> {
            let mut best = f64::INFINITY;
            net.animate_blocks(&feats, &style, p.batch, |_, _| {})?; // warm-up
            for _ in 0..if p.batch > 1 { 5 } else { 2 } {
                let t0 = Instant::now();
                net.animate_blocks(&feats, &style, p.batch, |_, block| {
                    std::hint::black_box(block);
                })?;
                best = best.min(t0.elapsed().as_secs_f64());
            }
            Ok(best)
        })?;
        let (rust_fps, torch_fps) = (p.frames as f64 / secs, p.frames as f64 / p.secs);
        println!(
            "{:>6} {:>6} {:>6} {:>7} {:>12.0} {:>12.0} {:>7.2}x",
            p.vertices,
            p.frames,
            p.batch,
            p.threads,
            rust_fps,
            torch_fps,
            rust_fps / torch_fps
        );
    }
    if args.memory {
        let exe = std::env::current_exe()?;
        let status = Command::new(exe)
            .args([
                "bench",
                "--memory-probe",
                "36000",
                "--vertices",
                &args.vertices[0].to_string(),
                "--dir",
            ])
            .arg(&args.dir)
            .status()?;
        if !status.success() {
            bail!("memory probe failed");
        }
    }
    Ok(())
}

/// Peak resident memory of this process in bytes (Linux `VmHWM`).
fn peak_rss_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    line.split_whitespace()
        .nth(1)?
        .parse::<u64>()
        .ok()
        .map(|kb| kb * 1024)
}

fn memory_probe(args: &BenchArgs, frames: usize) -> Result<()> {
    let n = args.vertices[0];
    let net = GdpNet::load(args.dir.join(format!("model_{n}.safetensors")))?;
    let dim = net.config().feature_dim;
    // 50 fps features for `frames` animation frames at 60 fps.
    let feature_frames = frames * 5 / 6;
    let feats = gdp_core::SpeechFeatures::new(
        ndarray::Array2::from_shape_fn((feature_frames, dim), |(t, c)| {
            ((t * 31 + c * 7) % 97) as f32 / 97.0 - 0.5
        }),
        50.0,
        "synthetic",
    )?;
    let before = peak_rss_bytes().unwrap_or(0);
    let t0 = Instant::now();
    let out = net.animate(&feats, &net.style("0")?)?;
    let secs = t0.elapsed().as_secs_f64();
    let after = peak_rss_bytes().unwrap_or(0);
    let output_bytes = (out.len() * 4) as u64;
    let features_bytes = (feats.frames.len() * 4 * 2) as u64; // input + its 60 fps resampling
    let mib = |b: u64| b as f64 / (1024.0 * 1024.0);
    println!(
        "10-minute clip ({} frames, N={n}): {:.2} s; peak RSS grew {:.0} MiB = output {:.0} MiB + features {:.0} MiB + {:.0} MiB working memory",
        out.nrows(),
        secs,
        mib(after - before),
        mib(output_bytes),
        mib(features_bytes),
        mib((after - before).saturating_sub(output_bytes + features_bytes)),
    );
    Ok(())
}

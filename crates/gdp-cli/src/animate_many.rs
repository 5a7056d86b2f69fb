//! `gdp animate a.wav b.wav … --out-dir D`: many clips in one process (the model and the front-end
//! loaded once), resumable (finished outputs are skipped; every write is atomic), with a progress
//! bar on a terminal and a plain line per clip when the output is piped; `--shard i/n` takes every
//! n-th clip from the i-th.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::time::Instant;

use anyhow::{bail, Context, Result};
use gdp_core::features::front_end_by_name;
use gdp_core::{AudioClip, GdpNet, Template};
use rayon::prelude::*;

use crate::animate::{AnimateArgs, OutputWriter};

/// The clips this shard animates, each with its output path; an error when two would write the same file.
fn jobs(args: &AnimateArgs, dir: &Path) -> Result<Vec<(PathBuf, PathBuf)>> {
    let clips: Vec<PathBuf> = args
        .input
        .clip
        .iter()
        .chain(&args.more_clips)
        .cloned()
        .collect();
    if clips.is_empty() {
        bail!("--out-dir needs clips: gdp animate a.wav b.wav … --out-dir D");
    }
    let (shard, shards) = args.shard.unwrap_or((0, 1));
    let mut seen = std::collections::HashMap::new();
    let mut out = Vec::new();
    for (i, clip) in clips.into_iter().enumerate() {
        let stem = clip
            .file_stem()
            .with_context(|| format!("{}: no file name", clip.display()))?
            .to_owned();
        let target = dir.join(Path::new(&stem).with_extension(&args.format));
        if let Some(other) = seen.insert(target.clone(), clip.clone()) {
            bail!(
                "{} and {} would both write {}; rename one",
                other.display(),
                clip.display(),
                target.display()
            );
        }
        if i % shards == shard {
            out.push((clip, target));
        }
    }
    Ok(out)
}

pub fn run(args: &AnimateArgs, dir: &Path) -> Result<()> {
    if args.input.features.is_some() {
        bail!("--out-dir animates clips; precomputed --features take --out");
    }
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let jobs = jobs(args, dir)?;
    let started = Instant::now();
    let net = GdpNet::load(args.input.model_path()?)?;
    let template = Template::load(args.input.template_path()?)?;
    let style = net.style(&args.style)?;
    let front_end = front_end_by_name(
        &net.config().front_end,
        &args.input.whisper_path()?,
        args.input.encoder_window.window()?,
    )?;
    let todo: Vec<&(PathBuf, PathBuf)> = jobs.iter().filter(|(_, out)| !out.exists()).collect();
    let writer = match todo.first() {
        Some((_, out)) => Some(OutputWriter::new(args, &template, out)?),
        None => None,
    };
    let skipped = jobs.len() - todo.len();
    let bar = std::io::stderr().is_terminal().then(|| {
        let bar = indicatif::ProgressBar::new(todo.len() as u64);
        bar.set_style(
            indicatif::ProgressStyle::with_template(
                "{bar:30} {pos}/{len} clips, {elapsed} elapsed, ETA {eta}  {msg}",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        bar
    });
    // Clips run side by side, as many at once as the pool has threads: one clip's encoder keeps two
    // cores only partly busy (its layers are sequential), two clips keep both busy. The products
    // inside each clip still split over the same pool when a thread is free.
    let done = AtomicUsize::new(0);
    let audio_ms = AtomicU64::new(0);
    todo.par_iter()
        .with_max_len(1)
        .try_for_each(|(clip, out)| -> Result<()> {
            let t0 = Instant::now();
            let audio = AudioClip::load(clip)?;
            let animation =
                net.animate_template(&front_end.features(&audio)?, &style, &template)?;
            let writer = writer
                .as_ref()
                .context("a writer exists while clips remain")?;
            writer
                .write(out, &template, &animation, false)
                .with_context(|| format!("writing {}", out.display()))?;
            audio_ms.fetch_add(
                (audio.duration_secs() * 1e3).round() as u64,
                Ordering::Relaxed,
            );
            let k = done.fetch_add(1, Ordering::Relaxed) + 1;
            let line = format!(
                "{} ({:.1} s) -> {} in {:.3} s",
                clip.display(),
                audio.duration_secs(),
                out.display(),
                t0.elapsed().as_secs_f64()
            );
            match &bar {
                Some(bar) => {
                    bar.set_message(line);
                    bar.inc(1);
                }
                None => eprintln!("[{k}/{}] {line}", todo.len()),
            }
            Ok(())
        })?;
    let audio_secs = audio_ms.into_inner() as f64 / 1e3;
    if let Some(bar) = bar {
        bar.finish();
    }
    let wall = started.elapsed().as_secs_f64();
    eprintln!(
        "{} clips animated ({skipped} already done), {audio_secs:.1} s of speech in {wall:.2} s: {:.0}× real time (model loading included)",
        todo.len(),
        audio_secs / wall.max(1e-9)
    );
    Ok(())
}

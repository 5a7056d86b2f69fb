//! `gdp animate a.wav b.wav … --out-dir D`: many clips in one process (the model and the front-end
//! loaded once), resumable (an output is skipped only when its record says it is complete and was
//! made from the same clip and options, see [`crate::output_record`]; every write is atomic;
//! `--force` redoes all), with a progress bar on a terminal and a plain line per clip when the
//! output is piped; `--shard i/n` takes every n-th clip from the i-th; `--keep-going` goes on past
//! bad clips and lists them at the end.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

use anyhow::{bail, Context, Result};
use gdp_core::features::front_end_by_name;
use gdp_core::shipped::Shipped;
use gdp_core::{AudioClip, GdpNet, Template};
use rayon::prelude::*;

use crate::animate::{AnimateArgs, OutputWriter};
use crate::output_record::{file_sha256, forget, is_done, recipe, record};

/// The clips this shard animates, each with its output path; an error when two would write the same file.
fn jobs(args: &AnimateArgs, dir: &Path, format: &str) -> Result<Vec<(PathBuf, PathBuf)>> {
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
        let target = dir.join(Path::new(&stem).with_extension(format));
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

/// The recipe of every output of this batch: what besides the clip shapes it.
fn batch_recipe(
    args: &AnimateArgs,
    format: &str,
    model: &Path,
    template: &Path,
    whisper: Option<&Path>,
) -> Result<String> {
    let mut parts = vec![
        ("gdp", env!("CARGO_PKG_VERSION").to_string()),
        ("model", file_sha256(model)?),
        ("template", file_sha256(template)?),
        ("style", args.style.style.clone()),
        ("motion", format!("{:?}", args.motion.config()?)),
        ("mesh motion", args.motion.mesh_motion.to_string()),
        ("format", format.to_string()),
        (
            "encoder window",
            format!("{:?}", args.input.encoder_window.window()?),
        ),
    ];
    if let Some(whisper) = whisper {
        parts.push(("whisper", file_sha256(whisper)?));
    }
    let rig = args.rig.clone().or_else(|| Shipped::FaceRig.if_present());
    if let Some(rig) = rig.filter(|_| format != "npy") {
        parts.push(("rig", file_sha256(&rig)?));
    }
    if let Some(character) = &args.character {
        parts.push(("character", file_sha256(character)?));
    }
    Ok(recipe(&parts))
}

/// One clip to animate: its path, its output, and its bytes' hash.
struct Job<'a> {
    clip: &'a Path,
    out: &'a Path,
    clip_sha256: String,
}

pub fn run(args: &AnimateArgs, dir: &Path) -> Result<()> {
    if args.input.features.is_some() {
        bail!("--out-dir animates clips; precomputed --features take --out");
    }
    let format = args.format.as_deref().unwrap_or("npy");
    let jobs = jobs(args, dir, format)?;
    // Clips that cannot be read are named before any work starts.
    let unreadable: Vec<String> = jobs
        .iter()
        .filter(|(clip, _)| !clip.is_file())
        .map(|(clip, _)| clip.display().to_string())
        .collect();
    if !unreadable.is_empty() && !args.keep_going {
        bail!(
            "{} of {} clips are not readable files: {}; remove them, or add --keep-going to animate the rest",
            unreadable.len(),
            jobs.len(),
            unreadable.join(", ")
        );
    }
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let started = Instant::now();
    let model_path = args.input.net.model_path()?;
    let template_path = args.input.net.template_path()?;
    let net = GdpNet::load(&model_path)?;
    let template = Template::load(&template_path)?;
    let style = net.style(&args.style.style)?;
    let whisper_path = args.input.whisper.offline_path().ok();
    let front_end = front_end_by_name(
        &net.config().front_end,
        &args.input.whisper.offline_path()?,
        args.input.encoder_window.window()?,
    )?;
    let uses_whisper = net.config().front_end != "mfcc";
    let recipe = batch_recipe(
        args,
        format,
        &model_path,
        &template_path,
        whisper_path.as_deref().filter(|_| uses_whisper),
    )?;
    let failures = Mutex::new(Vec::<(PathBuf, String)>::new());
    let mut todo = Vec::new();
    let mut skipped = 0;
    for (clip, out) in &jobs {
        match file_sha256(clip) {
            Ok(clip_sha256) if !args.force && is_done(out, &recipe, &clip_sha256) => skipped += 1,
            Ok(clip_sha256) => todo.push(Job {
                clip,
                out,
                clip_sha256,
            }),
            Err(e) => failures
                .lock()
                .map_err(|_| anyhow::anyhow!("a clip's worker panicked"))?
                .push((clip.clone(), format!("{e:#}"))),
        }
    }
    let writer = match todo.first() {
        Some(job) => Some(OutputWriter::new(args, &template, job.out)?),
        None => None,
    };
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
    let animate_one = |job: &Job| -> Result<()> {
        let t0 = Instant::now();
        let audio = AudioClip::load(job.clip)?;
        let animation = net.animate_template(&front_end.features(&audio)?, &style, &template)?;
        let writer = writer
            .as_ref()
            .context("a writer exists while clips remain")?;
        let motion = writer.motion_for(&animation, audio.samples());
        forget(job.out)?;
        writer
            .write(job.out, &template, &animation, &motion, false)
            .with_context(|| format!("writing {}", job.out.display()))?;
        record(job.out, &recipe, &job.clip_sha256)?;
        audio_ms.fetch_add(
            (audio.duration_secs() * 1e3).round() as u64,
            Ordering::Relaxed,
        );
        let k = done.fetch_add(1, Ordering::Relaxed) + 1;
        let line = format!(
            "{} ({:.1} s) -> {} in {:.3} s",
            job.clip.display(),
            audio.duration_secs(),
            job.out.display(),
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
    };
    todo.par_iter()
        .with_max_len(1)
        .try_for_each(|job| match animate_one(job) {
            Err(e) if args.keep_going => {
                if let Ok(mut failures) = failures.lock() {
                    failures.push((job.clip.to_path_buf(), format!("{e:#}")));
                }
                Ok(())
            }
            other => other,
        })?;
    let audio_secs = audio_ms.into_inner() as f64 / 1e3;
    if let Some(bar) = bar {
        bar.finish();
    }
    let wall = started.elapsed().as_secs_f64();
    let failures = failures
        .into_inner()
        .map_err(|_| anyhow::anyhow!("a clip's worker panicked"))?;
    eprintln!(
        "{} clips animated ({skipped} already done), {audio_secs:.1} s of speech in {wall:.2} s: {:.0}× real time (model loading included)",
        done.into_inner(),
        audio_secs / wall.max(1e-9)
    );
    if !failures.is_empty() {
        eprintln!("{} clip(s) failed:", failures.len());
        for (clip, error) in &failures {
            eprintln!("  {}: {error}", clip.display());
        }
        bail!(
            "{} of {} clips failed (listed above)",
            failures.len(),
            jobs.len()
        );
    }
    Ok(())
}

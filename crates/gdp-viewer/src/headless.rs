//! `--render-frames DIR` and `--video OUT.mp4`: the animation rendered offscreen, one PNG per
//! frame, and (with ffmpeg on PATH) an MP4 with the clip's audio muxed in.

use std::io::IsTerminal;
use std::path::Path;
use std::process::Command;

use anyhow::{bail, Context, Result};
use gdp_core::motion::MotionFrame;
use gdp_core::{Animation, AudioClip};

use crate::character_view::CharacterView;
use crate::offscreen::Offscreen;
use crate::render::framing::{bounds, frame_points};
use crate::render::{FaceGeometry, OrbitCamera};

/// Renders every frame of `animation` (with `character`, that scene driven by it) as PNGs into `dir`.
pub fn render_frames(
    animation: &Animation,
    motion: &[MotionFrame],
    character: Option<&mut CharacterView>,
    dir: &Path,
    size: (u32, u32),
    wireframe: bool,
) -> Result<usize> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let (geometry, (lo, hi)) = match &character {
        Some(c) => (c.geometry(), c.bounds()),
        None => (
            FaceGeometry::new(&animation.triangles, animation.num_vertices()),
            bounds(animation),
        ),
    };
    let character = match character {
        Some(c) => {
            c.retarget(animation, motion)?;
            Some(&*c)
        }
        None => None,
    };
    let mut offscreen = Offscreen::new(geometry, size.0, size.1)?;
    eprintln!(
        "rendering {} frames on {}",
        animation.num_frames(),
        offscreen.adapter
    );
    let camera = OrbitCamera::framing(lo, hi);
    let moved = match character {
        Some(_) => animation.clone(),
        None => crate::pipeline::with_motion_in_vertices(animation, motion),
    };
    let mut render_secs = 0.0;
    let bar = std::io::stderr().is_terminal().then(|| {
        let bar = indicatif::ProgressBar::new(animation.num_frames() as u64);
        bar.set_style(
            indicatif::ProgressStyle::with_template("{bar:30} {pos}/{len} frames, ETA {eta}")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        bar
    });
    for t in 0..animation.num_frames() {
        let started = std::time::Instant::now();
        let image = match character {
            Some(c) => {
                offscreen.render(&c.frame(t, animation), Some(&c.colors), &camera, wireframe)?
            }
            None => offscreen.render(&frame_points(&moved, t), None, &camera, wireframe)?,
        };
        render_secs += started.elapsed().as_secs_f64();
        let path = dir.join(format!("frame_{t:05}.png"));
        let tmp = dir.join(format!(".frame_{t:05}.png.tmp"));
        image
            .save_with_format(&tmp, image::ImageFormat::Png)
            .with_context(|| format!("writing {}", tmp.display()))?;
        std::fs::rename(&tmp, &path).with_context(|| format!("writing {}", path.display()))?;
        if let Some(bar) = &bar {
            bar.inc(1);
        }
    }
    if let Some(bar) = bar {
        bar.finish_and_clear();
    }
    // A longer sequence rendered here before must not leave its last frames behind.
    gdp_core::atomic::remove_stale_frames(dir, "frame_", "png", animation.num_frames())?;
    eprintln!(
        "{}×{}: {:.1} ms a frame to render and read back (normals, caps, draw), PNG encoding not counted",
        size.0,
        size.1,
        render_secs * 1e3 / animation.num_frames().max(1) as f64
    );
    Ok(animation.num_frames())
}

/// That a video can be written to `out`, before any frame is rendered: ffmpeg is on PATH, `out`'s
/// folder exists and `out` is not a folder.
pub fn check_video_output(out: &Path) -> Result<()> {
    if Command::new("ffmpeg").arg("-version").output().is_err() {
        bail!("--video needs ffmpeg on PATH (Debian: apt install ffmpeg); --render-frames DIR writes PNGs without it");
    }
    let parent = match out.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    if !parent.is_dir() {
        bail!(
            "cannot write {}: the folder {} does not exist",
            out.display(),
            parent.display()
        );
    }
    if out.is_dir() {
        bail!("cannot write {}: it is a folder", out.display());
    }
    Ok(())
}

/// Renders to a temporary folder and encodes `out` with ffmpeg, muxing `clip` when given.
pub fn render_video(
    animation: &Animation,
    motion: &[MotionFrame],
    character: Option<&mut CharacterView>,
    clip: Option<&AudioClip>,
    out: &Path,
    size: (u32, u32),
    wireframe: bool,
) -> Result<()> {
    check_video_output(out)?;
    // Removed when dropped, whether ffmpeg or the rendering fails or not.
    let scratch = tempfile::Builder::new()
        .prefix("gdp-video-")
        .tempdir()
        .context("making a temporary folder for the video's frames")?;
    let dir = scratch.path();
    render_frames(animation, motion, character, dir, size, wireframe)?;
    let mut cmd = Command::new("ffmpeg");
    cmd.args([
        "-loglevel",
        "error",
        "-y",
        "-framerate",
        &animation.fps.to_string(),
        "-i",
    ])
    .arg(dir.join("frame_%05d.png"));
    if let Some(clip) = clip {
        let wav = dir.join("audio.wav");
        write_wav(&wav, clip)?;
        cmd.arg("-i").arg(&wav).args(["-c:a", "aac", "-shortest"]);
    }
    let tmp = out.with_extension("tmp.mp4");
    cmd.args(["-c:v", "libx264", "-pix_fmt", "yuv420p"])
        .arg(&tmp);
    let status = cmd.status().context("running ffmpeg")?;
    let frames = dir.display().to_string();
    if let Err(e) = scratch.close() {
        eprintln!("warning: could not remove the temporary frames in {frames}: {e}");
    }
    if !status.success() {
        let _ = std::fs::remove_file(&tmp); // what ffmpeg left of it; `out` is untouched
        bail!("ffmpeg failed ({status}) writing {}", out.display());
    }
    std::fs::rename(&tmp, out).with_context(|| format!("writing {}", out.display()))?;
    Ok(())
}

fn write_wav(path: &Path, clip: &AudioClip) -> Result<()> {
    let spec = hound::WavSpec {
        channels: 1,
        sample_rate: AudioClip::SAMPLE_RATE_HZ,
        bits_per_sample: 16,
        sample_format: hound::SampleFormat::Int,
    };
    let mut w = hound::WavWriter::create(path, spec)?;
    // round(x · 32768), clamped: a clip read from 16-bit PCM (x = i / 32768) keeps its own samples.
    for &s in clip.samples() {
        w.write_sample((s * 32768.0).round().clamp(-32768.0, 32767.0) as i16)?;
    }
    w.finalize()?;
    Ok(())
}

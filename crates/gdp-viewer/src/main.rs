//! gdp-viewer: speech in, a talking 3D face out — in a window (wgpu + egui, runs on lavapipe) or
//! headless (`--render-frames`, `--video`).

use gdp_viewer::character_view::CharacterView;
use gdp_viewer::{app, gpu, headless, pipeline};

use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use clap::Parser;
use gdp_core::audio::Noise;
use gdp_core::cli::{InputArgs, StyleArgs};

#[derive(Parser)]
#[command(
    name = "gdp-viewer",
    version,
    about = "Speech-driven 3D facial animation (GDPnet): a window with the talking face, or headless rendering"
)]
pub struct Args {
    #[command(flatten)]
    pub input: InputArgs,
    /// Render a ready animation ([T, N, 3] .npy at --animation-fps, on --template) instead of running a
    /// model; with --render-frames or --video (style and noise need the model, so no window).
    #[arg(long, conflicts_with_all = ["model", "features"])]
    pub animation: Option<PathBuf>,
    /// Frame rate of --animation.
    #[arg(long, default_value_t = 60.0)]
    pub animation_fps: f32,
    #[command(flatten)]
    pub style: StyleArgs,
    /// Write one PNG per frame into DIR instead of opening a window.
    #[arg(long, value_name = "DIR")]
    pub render_frames: Option<PathBuf>,
    /// Write an MP4 with the clip's audio (needs ffmpeg on PATH) instead of opening a window.
    #[arg(long, value_name = "OUT.mp4")]
    pub video: Option<PathBuf>,
    /// Image size for --render-frames / --video, WIDTHxHEIGHT.
    #[arg(long, default_value = "640x640", value_parser = parse_size)]
    pub size: (u32, u32),
    /// Draw the wireframe over the face.
    #[arg(long)]
    pub wireframe: bool,
    /// Open the window paused at this time (seconds) instead of playing from the start: a still to
    /// inspect, e.g. the lips at a p/b/m. Space plays on.
    #[arg(long, value_name = "SECS", value_parser = parse_secs)]
    pub paused_at: Option<f64>,
    /// Show this glTF character (ARKit-named morph targets, any topology) talking instead of the
    /// default face: the animation is solved onto the face's rig and retargeted by shape name.
    #[arg(long, value_name = "AVATAR.glb")]
    pub character: Option<PathBuf>,
    /// Open the window, play this many frames, print `fps=<number>` (frames shown per second of wall
    /// time) and exit: the viewer's frame rate, measured.
    #[arg(long, value_name = "N", conflicts_with_all = ["render_frames", "video", "animation", "paused_at"])]
    pub measure_fps: Option<usize>,
    /// Animate the default microphone live (exits with a message when there is none).
    #[arg(long, conflicts_with_all = ["stream", "render_frames", "video", "animation"])]
    pub mic: bool,
    /// Play a WAV/FLAC through the live streaming path (fed at real time), instead of animating it whole.
    #[arg(long, value_name = "CLIP", conflicts_with_all = ["render_frames", "video", "animation"])]
    pub stream: Option<PathBuf>,
    #[command(flatten)]
    pub window: gdp_core::cli::StreamWindowArgs,
    /// (With --mic or --stream.)
    #[command(flatten)]
    pub live: gdp_core::cli::LiveReceiverArgs,
    #[command(flatten)]
    pub motion: gdp_core::cli::MotionArgs,
}

fn parse_secs(s: &str) -> Result<f64, String> {
    s.parse::<f64>()
        .ok()
        .filter(|t| t.is_finite() && *t >= 0.0)
        .ok_or_else(|| format!("`{s}` is not a time in seconds (0 or more)"))
}

fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s
        .split_once('x')
        .ok_or_else(|| format!("`{s}` is not WIDTHxHEIGHT"))?;
    let parse = |v: &str| {
        v.parse::<u32>()
            .ok()
            .filter(|&v| (16..=8192).contains(&v))
            .ok_or_else(|| format!("`{v}` is not a size in 16..=8192"))
    };
    Ok((parse(w)?, parse(h)?))
}

/// The animation to show when it does not come from a model (`--animation`).
fn precomputed_animation(args: &Args) -> Result<Option<gdp_core::Animation>> {
    let Some(path) = &args.animation else {
        return Ok(None);
    };
    let template = gdp_core::Template::load(args.input.net.template_path()?)?;
    let frames: ndarray::Array3<f32> = ndarray_npy_read(path)?;
    if frames.dim().1 != template.num_vertices() || frames.dim().2 != 3 {
        bail!(
            "{}: animation is {:?} but the template has {} vertices",
            path.display(),
            frames.dim(),
            template.num_vertices()
        );
    }
    Ok(Some(gdp_core::Animation {
        frames,
        fps: args.animation_fps,
        triangles: template.triangles,
    }))
}

fn ndarray_npy_read(path: &std::path::Path) -> Result<ndarray::Array3<f32>> {
    let bytes = std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
    <ndarray::Array3<f32> as ndarray_npy::ReadNpyExt>::read_npy(bytes.as_slice())
        .with_context(|| format!("{}: not a [T, N, 3] float32 .npy", path.display()))
}

/// What to draw: `--character`, else the shipped face with eyes and teeth when the template is it.
fn scene(args: &Args, template: &gdp_core::Template) -> Result<Option<CharacterView>> {
    match &args.character {
        Some(path) => Ok(Some(CharacterView::load(path)?)),
        None => CharacterView::shipped_face(template),
    }
}

/// `--mic` / `--stream`: the live window.
fn run_live(args: &Args) -> Result<()> {
    use gdp_core::shipped::Shipped;
    use gdp_viewer::live::{Live, LiveSource};
    let template_path = args.input.net.template_path()?;
    let rig = Shipped::FaceRig.if_present();
    let streamer = gdp_core::stream::Streamer::load(
        &args.input.net.model_path()?,
        args.input.whisper.streaming(),
        &template_path,
        rig.as_deref(),
        &args.style.style,
        args.window.config()?,
    )?;
    let shapes = match &rig {
        Some(path) => Some(gdp_core::Rig::load(path)?.in_millimetres()),
        None => None,
    };
    let streamer = streamer.with_motion(args.motion.config()?, shapes.as_ref());
    let template = streamer.template().clone();
    let receivers = gdp_core::live::LiveReceivers::new(
        &args.live.spec(),
        &streamer.weight_names(),
        streamer.fps(),
    )?;
    let (source, audio) = match &args.stream {
        Some(path) => {
            let clip = gdp_core::AudioClip::load(path)?;
            (LiveSource::Clip(clip.clone()), Some(clip))
        }
        None => (LiveSource::Microphone, None),
    };
    let live = match Live::start(source, streamer, receivers) {
        Ok(l) => l,
        Err(e) if args.mic => {
            eprintln!("gdp-viewer --mic: {e:#}");
            std::process::exit(1);
        }
        Err(e) => return Err(e),
    };
    eprintln!("{}; look-ahead {:.0} ms", live.note, live.lookahead_ms);
    for receiver in &live.sending_to {
        eprintln!("sending each frame to the {receiver}");
    }
    let scene = scene(args, &template)?;
    open_window("GDPnet live", "run under xvfb-run", |cc| {
        gdp_viewer::live_app::LiveApp::new(cc, live, scene, template, audio)
    })
}

/// Runs `make`'s app in a window; a failure to start it or to open the window is an error (with `hint`).
fn open_window<A: eframe::App + 'static>(
    title: &str,
    hint: &str,
    make: impl FnOnce(&eframe::CreationContext<'_>) -> Result<A>,
) -> Result<()> {
    let mut setup_error = None;
    let result = eframe::run_native(
        title,
        window_options(),
        Box::new(|cc| match make(cc) {
            Ok(app) => Ok(Box::new(app)),
            Err(e) => {
                setup_error = Some(e.to_string());
                Err(e.into())
            }
        }),
    );
    if let Some(e) = setup_error {
        bail!("could not start the viewer: {e}");
    }
    result.map_err(|e| anyhow::anyhow!("could not open a window: {e} (no display? {hint})"))
}

fn main() -> Result<()> {
    let args = Args::parse();
    gdp_core::shipped::use_embedded(gdp_core::embedded_assets!());
    gdp_core::nn::kernel_path::check_environment()?;
    if args.mic || args.stream.is_some() {
        return run_live(&args);
    }
    if args.live.vmc.is_some() || args.live.live_link.is_some() {
        bail!("--vmc and --live-link send a live stream's frames: add --mic or --stream CLIP");
    }
    let headless = args.render_frames.is_some() || args.video.is_some();
    if args.animation.is_some() && !headless {
        bail!("--animation renders headless: add --render-frames DIR or --video OUT.mp4");
    }
    // Where the output goes is checked before any work.
    if let Some(out) = &args.video {
        headless::check_video_output(out)?;
    }
    if let Some(dir) = &args.render_frames {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    if let Some(animation) = precomputed_animation(&args)? {
        let mut character = scene(
            &args,
            &gdp_core::Template::load(args.input.net.template_path()?)?,
        )?;
        // The clip is only read for a video's sound track.
        let clip = match &args.video {
            Some(_) => args
                .input
                .clip
                .as_ref()
                .map(gdp_core::AudioClip::load)
                .transpose()?,
            None => None,
        };
        // The motion layer from the clip when one is given (for the video's sound or alone),
        // else from silence.
        let motion_clip = match &clip {
            Some(c) => Some(c.clone()),
            None => args
                .input
                .clip
                .as_ref()
                .map(gdp_core::AudioClip::load)
                .transpose()?,
        };
        let config = args.motion.config()?;
        let motion = if config.enabled {
            gdp_core::motion::face_motion(
                motion_clip.as_ref().map_or(&[][..], |c| c.samples()),
                animation.fps,
                animation.num_frames(),
                config,
            )
        } else {
            Vec::new()
        };
        return render_headless(
            &args,
            &animation,
            &motion,
            character.as_mut(),
            clip.as_ref(),
        );
    }
    let pipeline = pipeline::Pipeline::load(&args.input)?;
    let style = pipeline.net.style(&args.style.style)?;
    let mut character = scene(&args, &pipeline.template)?;
    if headless {
        let animated = pipeline.animate(&style, Noise::None, args.motion.config()?)?;
        eprintln!(
            "{} frames: front-end {:.3} s, network {:.3} s",
            animated.animation.num_frames(),
            animated.front_end_secs,
            animated.network_secs
        );
        return render_headless(
            &args,
            &animated.animation,
            &animated.motion,
            character.as_mut(),
            pipeline.clip.as_ref(),
        );
    }
    run_window(
        pipeline,
        style,
        args.motion.config()?,
        args.paused_at,
        character,
        args.measure_fps,
    )
}

/// Writes the frames (`--render-frames`) and the video (`--video`, with `clip`'s sound) that `args`
/// ask for.
fn render_headless(
    args: &Args,
    animation: &gdp_core::Animation,
    motion: &[gdp_core::motion::MotionFrame],
    mut character: Option<&mut CharacterView>,
    clip: Option<&gdp_core::AudioClip>,
) -> Result<()> {
    if let Some(dir) = &args.render_frames {
        let n = headless::render_frames(
            animation,
            motion,
            character.as_deref_mut(),
            dir,
            args.size,
            args.wireframe,
        )?;
        eprintln!("wrote {n} frames to {}", dir.display());
    }
    if let Some(out) = &args.video {
        headless::render_video(
            animation,
            motion,
            character,
            clip,
            out,
            args.size,
            args.wireframe,
        )?;
        eprintln!("wrote {}", out.display());
    }
    Ok(())
}

fn run_window(
    pipeline: pipeline::Pipeline,
    style: gdp_core::Style,
    motion: gdp_core::motion::MotionConfig,
    paused_at: Option<f64>,
    character: Option<CharacterView>,
    measure_fps: Option<usize>,
) -> Result<()> {
    let first = pipeline.animate(&style, Noise::None, motion)?;
    let duration = first.animation.duration_secs();
    if let Some(at) = paused_at.filter(|&at| at > duration) {
        bail!("--paused-at {at} s is past the clip's end ({duration:.2} s)");
    }
    open_window(
        "GDPnet viewer",
        "run under xvfb-run, or use --render-frames DIR",
        |cc| {
            app::ViewerApp::new(cc, pipeline, style, first, motion, paused_at, character)
                .map(|a| a.measuring_fps(measure_fps))
        },
    )
}

/// The window both apps open: lavapipe when there is no GPU, no vsync, a depth buffer.
fn window_options() -> eframe::NativeOptions {
    let mut wgpu_options = egui_wgpu::WgpuConfiguration::default();
    // Repaints are requested only while playing or computing; without vsync a software
    // rasteriser is not held to the display's refresh on top of its own cost.
    wgpu_options.surface.present_mode = wgpu::PresentMode::AutoNoVsync;
    if let egui_wgpu::WgpuSetup::CreateNew(create) = &mut wgpu_options.wgpu_setup {
        // A hardware GPU when present, else lavapipe: eframe's default would refuse a CPU adapter.
        create.native_adapter_selector = Some(std::sync::Arc::new(|adapters, _surface| {
            gpu::pick_adapter(adapters).ok_or_else(|| {
                "no graphics adapter (install mesa-vulkan-drivers for lavapipe)".to_string()
            })
        }));
    }
    eframe::NativeOptions {
        viewport: eframe::egui::ViewportBuilder::default()
            .with_inner_size([1280.0, 760.0])
            .with_title("GDPnet viewer"),
        renderer: eframe::Renderer::Wgpu,
        depth_buffer: 32,
        wgpu_options,
        ..Default::default()
    }
}

//! `gdp animate`: speech in, animated mesh out.

use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use gdp_core::{features::npy::read_features_npy, GdpNet, Template};

use crate::defaults;

#[derive(clap::Args)]
pub struct AnimateArgs {
    /// Speech clip (WAV). Not usable until the speech front-end lands; use --features meanwhile.
    pub audio: Option<PathBuf>,
    /// Precomputed speech features, a [T, D] float .npy (e.g. DeepSpeech features), instead of audio.
    #[arg(long, conflicts_with = "audio")]
    pub features: Option<PathBuf>,
    /// Frame rate of --features.
    #[arg(long, default_value_t = 50.0)]
    pub features_fps: f32,
    /// Model weights (.safetensors). Default: assets/models/gdpnet-default.safetensors.
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// Neutral face mesh (.obj or .ply) with the model's vertex count. Default: the shipped face.
    #[arg(long)]
    pub template: Option<PathBuf>,
    /// Speaking style: a subject name, its index, or a blend `F1=0.5,M2=0.5`. Default: subject 0.
    #[arg(long, default_value = "0")]
    pub style: String,
    /// Output: a `.npy` file ([T, N, 3] float32 positions) or a folder for an OBJ sequence.
    #[arg(long, short)]
    pub out: PathBuf,
}

pub fn run(args: AnimateArgs) -> Result<()> {
    let model_path = defaults::model_path(args.model)?;
    let net = GdpNet::load(&model_path)?;
    let template = Template::load(defaults::template_path(args.template)?)?;
    let style = net.style(&args.style)?;
    let features = match (&args.features, &args.audio) {
        (Some(f), _) => read_features_npy(f, args.features_fps)?,
        (None, Some(a)) => bail!("{}: audio input needs the speech front-end, which is not built yet; pass --features F.npy", a.display()),
        (None, None) => bail!("give a speech clip or --features F.npy"),
    };
    let started = std::time::Instant::now();
    let animation = net.animate_template(&features, &style, &template)?;
    let secs = started.elapsed().as_secs_f64();
    let is_npy = args.out.extension().is_some_and(|e| e.eq_ignore_ascii_case("npy"));
    if is_npy {
        animation.write_npy(&args.out)?;
    } else {
        animation.write_obj_sequence(&args.out).with_context(|| format!("writing OBJ frames to {}", args.out.display()))?;
    }
    eprintln!(
        "{} frames ({:.2} s of speech at {} fps, {} vertices) in {:.3} s -> {}",
        animation.num_frames(),
        animation.duration_secs(),
        animation.fps,
        animation.num_vertices(),
        secs,
        args.out.display()
    );
    Ok(())
}

//! `gdp animate`: speech in, animated mesh out.

use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use gdp_core::features::front_end_by_name;
use gdp_core::audio::{Noise, NoiseInjector};
use gdp_core::cli::{EncoderWindowArgs, InputArgs, SpeechInput};
use gdp_core::shipped::Shipped;
use gdp_core::{AudioClip, GdpNet, SpeechFeatures, Template};


/// The speech features for a model trained with the `front_end` front-end.
fn speech_features(input: &InputArgs, front_end: &str) -> Result<SpeechFeatures> {
    Ok(match input.speech_input()? {
        SpeechInput::Clip(clip) => front_end_by_name(front_end, &input.whisper_path()?, input.encoder_window.window()?)?.features(&clip)?,
        SpeechInput::Features { features, .. } => features,
    })
}

#[derive(clap::Args)]
pub struct AnimateArgs {
    #[command(flatten)]
    pub input: InputArgs,
    /// Speaking style: a subject name, its index, or a blend `F1=0.5,M2=0.5`. Default: subject 0.
    #[arg(long, default_value = "0")]
    pub style: String,
    /// Output: a `.npy` file ([T, N, 3] float32 positions) or a folder for an OBJ sequence.
    #[arg(long, short)]
    pub out: PathBuf,
}

pub fn run(args: AnimateArgs) -> Result<()> {
    let net = GdpNet::load(args.input.model_path()?)?;
    let template = Template::load(args.input.template_path()?)?;
    let style = net.style(&args.style)?;
    let started = std::time::Instant::now();
    let features = speech_features(&args.input, &net.config().front_end)?;
    let front_end_secs = started.elapsed().as_secs_f64();
    let animation = net.animate_template(&features, &style, &template)?;
    let total_secs = started.elapsed().as_secs_f64();
    let is_npy = args.out.extension().is_some_and(|e| e.eq_ignore_ascii_case("npy"));
    if is_npy {
        animation.write_npy(&args.out)?;
    } else {
        animation.write_obj_sequence(&args.out).with_context(|| format!("writing OBJ frames to {}", args.out.display()))?;
    }
    eprintln!(
        "{} frames ({:.2} s at {} fps, {} vertices) in {:.3} s (front-end {:.3} s) -> {}",
        animation.num_frames(),
        animation.duration_secs(),
        animation.fps,
        animation.num_vertices(),
        total_secs,
        front_end_secs,
        args.out.display()
    );
    Ok(())
}

#[derive(clap::Args)]
pub struct FeaturesArgs {
    /// Speech clip (WAV or FLAC); or use --list.
    #[arg(required_unless_present = "list")]
    pub audio: Option<PathBuf>,
    /// `whisper-tiny.en` (384-d) or `mfcc` (39-d), both at 50 fps.
    #[arg(long, default_value = "whisper-tiny.en")]
    pub front_end: String,
    /// Whisper tiny.en encoder weights. Default: the shipped conversion.
    #[arg(long)]
    pub whisper: Option<PathBuf>,
    /// Output `.npy` ([T, D] float32) for the single clip.
    #[arg(long, short, required_unless_present = "list")]
    pub out: Option<PathBuf>,
    /// A text file of `INPUT.wav<TAB>OUTPUT.npy` lines, all computed with one loaded model.
    #[arg(long, conflicts_with_all = ["audio", "out"])]
    pub list: Option<PathBuf>,
    /// Degrade the audio first: none, gaussian:SNR_DB, babble:SNR_DB (the shipped babble clip) or outliers:PER_SEC.
    #[arg(long, default_value = "none")]
    pub noise: String,
    /// Seed of the noise.
    #[arg(long, default_value_t = 7)]
    pub noise_seed: u64,
    #[command(flatten)]
    pub encoder_window: EncoderWindowArgs,
}

/// `gdp features`: the speech features of clips, as the trainer caches them.
pub fn features(args: FeaturesArgs) -> Result<()> {
    let whisper = if args.front_end == "mfcc" { PathBuf::new() } else { Shipped::Whisper.or_default(args.whisper)? };
    let front_end = front_end_by_name(&args.front_end, &whisper, args.encoder_window.window()?)?;
    let jobs: Vec<(PathBuf, PathBuf)> = match (&args.list, args.audio, args.out) {
        (Some(list), _, _) => std::fs::read_to_string(list)
            .with_context(|| format!("reading {}", list.display()))?
            .lines()
            .filter(|l| !l.trim().is_empty())
            .map(|l| {
                let (a, o) = l.split_once('\t').with_context(|| format!("{}: `{l}` is not INPUT<TAB>OUTPUT", list.display()))?;
                Ok((PathBuf::from(a), PathBuf::from(o)))
            })
            .collect::<Result<_>>()?,
        (None, Some(a), Some(o)) => vec![(a, o)],
        _ => bail!("give a clip and --out, or --list"),
    };
    let mut injector = NoiseInjector::new(Noise::parse(&args.noise)?, args.noise_seed);
    if matches!(injector.noise, Noise::Babble { .. }) {
        injector = injector.with_babble(&AudioClip::load(Shipped::Babble.or_default(None)?)?);
    }
    for (i, (audio, out)) in jobs.iter().enumerate() {
        let feats = front_end.features(&injector.apply(&AudioClip::load(audio)?)?)?;
        gdp_core::features::npy::write_matrix_npy(out, &feats.frames)?;
        eprintln!("[{}/{}] {} frames × {} at {} fps -> {}", i + 1, jobs.len(), feats.num_frames(), feats.dim(), feats.fps, out.display());
    }
    Ok(())
}

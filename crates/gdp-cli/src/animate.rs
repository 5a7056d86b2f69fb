//! `gdp animate`: speech in, animated mesh out.

use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use gdp_core::audio::{Noise, NoiseInjector};
use gdp_core::cli::{
    EncoderWindowArgs, InputArgs, MotionArgs, SpeechInput, StyleArgs, WhisperArgs,
};
use gdp_core::export::{pca, principal_component_rig, write_rig_glb, ArkitCurves, RetargetPlan};
use gdp_core::features::front_end_by_name;
use gdp_core::motion::apply::apply_to_animation;
use gdp_core::motion::arkit::override_solved;
use gdp_core::motion::{face_motion, MotionConfig, MotionFrame};
use gdp_core::rig::{BlendshapeSolver, SolverConfig, MILLIMETRES_PER_METRE};
use gdp_core::shipped::Shipped;
use gdp_core::{Animation, AudioClip, GdpNet, Rig, SpeechFeatures, Template};

/// The speech features for a model trained with the `front_end` front-end, and the clip's 16 kHz
/// samples (empty for features without a clip).
fn speech_features(input: &InputArgs, front_end: &str) -> Result<(SpeechFeatures, Vec<f32>)> {
    Ok(match input.speech_input()? {
        SpeechInput::Clip(clip) => (
            front_end_by_name(
                front_end,
                &input.whisper.offline_path()?,
                input.encoder_window.window()?,
            )?
            .features(&clip)?,
            clip.samples().to_vec(),
        ),
        SpeechInput::Features { features, clip } => (
            features,
            clip.map(|c| c.samples().to_vec()).unwrap_or_default(),
        ),
    })
}

#[derive(clap::Args)]
pub struct AnimateArgs {
    #[command(flatten)]
    pub input: InputArgs,
    #[command(flatten)]
    pub style: StyleArgs,
    /// Output, by extension: `.npy` ([T, N, 3] float32 positions); `.glb` (the rig's morph targets and a
    /// weights animation at 60 fps; with --character, that character animated); `.csv` (Live Link
    /// Face's columns); `.json` (ARKit curves); a name without an extension is a folder for an OBJ
    /// sequence (frame_00000.obj, …). Any other extension is refused.
    #[arg(
        long,
        short,
        required_unless_present = "out_dir",
        conflicts_with = "out_dir"
    )]
    pub out: Option<PathBuf>,
    /// More clips, after the first: with --out-dir, all animated in one process.
    #[arg(requires = "out_dir")]
    pub more_clips: Vec<PathBuf>,
    /// Animate every clip given into this folder, `<clip name>.<--format>`; finished outputs are
    /// skipped (a rerun resumes), each written atomically.
    #[arg(long)]
    pub out_dir: Option<PathBuf>,
    /// The output kind for --out-dir: npy, glb, csv or json [default: npy]. (--out takes its kind
    /// from its extension.)
    #[arg(long, value_parser = ["npy", "glb", "csv", "json"])]
    pub format: Option<String>,
    /// With --out-dir, only clips `i`, `i + n`, `i + 2n`, … of those given (0-based): `--shard i/n`
    /// splits one list across machines or array jobs.
    #[arg(long, value_name = "I/N", value_parser = parse_shard)]
    pub shard: Option<(usize, usize)>,
    /// A glTF character with ARKit-named morph targets (any topology, any of the usual spellings) to
    /// animate: `--character avatar.glb --out avatar_talking.glb`.
    #[arg(long)]
    pub character: Option<PathBuf>,
    /// With --out-dir: go on past clips that cannot be read or animated, list them with their
    /// errors at the end, and exit non-zero.
    #[arg(long)]
    pub keep_going: bool,
    /// With --out-dir: redo every output, even those a rerun would skip as done.
    #[arg(long)]
    pub force: bool,
    #[command(flatten)]
    pub motion: MotionArgs,
    /// The rig (glTF, metres) whose neutral is the template: the solve's targets for .glb/.csv/.json.
    /// Default: the shipped face's, when the template is the shipped face.
    #[arg(long)]
    pub rig: Option<PathBuf>,
}

fn parse_shard(s: &str) -> Result<(usize, usize), String> {
    let (i, n) = s
        .split_once('/')
        .ok_or_else(|| format!("`{s}` is not I/N"))?;
    let (i, n) = (
        i.parse::<usize>().map_err(|e| format!("`{i}`: {e}"))?,
        n.parse::<usize>().map_err(|e| format!("`{n}`: {e}"))?,
    );
    if n == 0 || i >= n {
        return Err(format!("shard {i}/{n}: need 0 <= I < N"));
    }
    Ok((i, n))
}

/// What `--out`'s extension asks for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum OutputKind {
    Npy,
    Glb,
    LiveLinkCsv,
    CurvesJson,
    ObjSequence,
}

impl OutputKind {
    /// The kind `path`'s extension names; an error for an extension that names none.
    pub(crate) fn of(path: &std::path::Path) -> Result<Self> {
        let Some(ext) = path.extension() else {
            return Ok(Self::ObjSequence);
        };
        Ok(match ext.to_string_lossy().to_ascii_lowercase().as_str() {
            "npy" => Self::Npy,
            "glb" => Self::Glb,
            "csv" => Self::LiveLinkCsv,
            "json" => Self::CurvesJson,
            other => bail!(
                "{}: gdp animate writes no .{other} files: give .npy, .glb, .csv, .json, or a folder name without an extension for OBJ frames{}",
                path.display(),
                if matches!(other, "mp4" | "mov" | "mkv" | "webm") {
                    " (for a video: gdp-viewer CLIP --video OUT.mp4)"
                } else {
                    ""
                }
            ),
        })
    }
}

/// That `out` can be written before any work starts: its folder exists, and it is not a folder
/// itself unless it is an OBJ sequence's.
pub(crate) fn check_writable(out: &std::path::Path, kind: OutputKind) -> Result<()> {
    let parent = match out.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => std::path::Path::new("."),
    };
    if !parent.is_dir() {
        bail!(
            "cannot write {}: the folder {} does not exist",
            out.display(),
            parent.display()
        );
    }
    if kind != OutputKind::ObjSequence && out.is_dir() {
        bail!("cannot write {}: it is a folder", out.display());
    }
    Ok(())
}

/// The rig the template is the neutral of (in mm, as the template), or `None` when there is none.
fn template_rig(args: &AnimateArgs, template: &Template) -> Result<Option<Rig>> {
    let path = match &args.rig {
        Some(p) => p.clone(),
        None => match Shipped::FaceRig.if_present() {
            Some(p) => p,
            None => return Ok(None),
        },
    };
    let rig = Rig::load(&path)?.in_millimetres();
    if rig.fits(template, 0.01) {
        Ok(Some(rig))
    } else if args.rig.is_some() {
        bail!("{}: the rig's neutral is not the template {} (vertex count or positions differ by more than 0.01 mm)", path.display(), template.path.display())
    } else {
        Ok(None)
    }
}

/// Everything writing an animation needs that does not depend on the clip — the rig, its solver
/// (BᵀB once), the retarget plan and the character's document — made once, used for every clip.
pub(crate) struct OutputWriter {
    kind: OutputKind,
    /// The template's rig and its solver, for .glb/.csv/.json; `None` for .npy and OBJ, or a .glb of
    /// a template without a rig (principal components then).
    solver: Option<(Rig, BlendshapeSolver)>,
    /// Where a .glb's weights go: the user's --character, else the rig's own file.
    plan: Option<RetargetPlan>,
    /// For .npy and OBJ: the template's rig, whose eye and brow shapes the motion layer moves.
    shapes: Option<Rig>,
    pub(crate) motion: MotionConfig,
    /// Whether .npy and OBJ carry the motion layer (--mesh-motion).
    mesh_motion: bool,
}

impl OutputWriter {
    /// The writer for outputs like `out` (by extension).
    pub(crate) fn new(
        args: &AnimateArgs,
        template: &Template,
        out: &std::path::Path,
    ) -> Result<Self> {
        let kind = OutputKind::of(out)?;
        let motion = args.motion.config()?;
        if args.character.is_some() && kind != OutputKind::Glb {
            bail!("--character writes the animated character as glTF: give --out NAME.glb");
        }
        if matches!(kind, OutputKind::Npy | OutputKind::ObjSequence) {
            return Ok(Self {
                kind,
                solver: None,
                plan: None,
                shapes: template_rig(args, template)?,
                motion,
                mesh_motion: args.motion.mesh_motion,
            });
        }
        let rig = match template_rig(args, template)? {
            Some(rig) => rig,
            None if kind == OutputKind::Glb => return Ok(Self { kind, solver: None, plan: None, shapes: None, motion, mesh_motion: args.motion.mesh_motion }),
            None => bail!("{} has no ARKit rig to solve for; pass --rig RIG.glb (its neutral must be the template)", template.path.display()),
        };
        let solver = BlendshapeSolver::new(&rig, SolverConfig::default())?;
        let plan = match (kind, &args.character) {
            (OutputKind::Glb, Some(character)) => {
                let plan = RetargetPlan::new(character, solver.names())?;
                for (node, mesh, drives) in &plan.targets.nodes {
                    eprintln!(
                        "{}: node {node} (mesh `{mesh}`): {} of {} morph targets driven",
                        character.display(),
                        drives.iter().flatten().count(),
                        drives.len()
                    );
                }
                if !plan.targets.missing.is_empty() {
                    eprintln!(
                        "warning: {} lacks shapes the model drives, so they will not show: {}",
                        character.display(),
                        plan.targets.missing.join(", ")
                    );
                }
                Some(plan)
            }
            // The rig's own file, animated: its eyes, teeth and materials come along.
            (OutputKind::Glb, None) => Some(RetargetPlan::new(&rig.path, solver.names())?),
            _ => None,
        };
        Ok(Self {
            kind,
            solver: Some((rig, solver)),
            plan,
            shapes: None,
            motion,
            mesh_motion: args.motion.mesh_motion,
        })
    }

    /// The motion layer's frames for `animation`, from the clip's 16 kHz `samples` (silence when
    /// there are none); none when the layer is off.
    pub(crate) fn motion_for(&self, animation: &Animation, samples: &[f32]) -> Vec<MotionFrame> {
        if !self.motion.enabled {
            return Vec::new();
        }
        face_motion(samples, animation.fps, animation.num_frames(), self.motion)
    }

    /// Writes one clip's animation to `out`; `verbose` says how close the rig comes.
    pub(crate) fn write(
        &self,
        out: &std::path::Path,
        template: &Template,
        animation: &Animation,
        motion: &[MotionFrame],
        verbose: bool,
    ) -> Result<()> {
        // Rigs carry the motion in their curves and nodes; meshes in their vertices only when
        // asked (--mesh-motion), else they are the network's face.
        let moved = || {
            let mut moved = animation.clone();
            if self.mesh_motion {
                apply_to_animation(&mut moved, &template.vertices, motion, self.shapes.as_ref());
            }
            moved
        };
        match (self.kind, &self.solver) {
            (OutputKind::Npy, _) => moved().write_npy(out)?,
            (OutputKind::ObjSequence, _) => {
                moved()
                    .write_obj_sequence(out)
                    .with_context(|| format!("writing OBJ frames to {}", out.display()))?;
            }
            (_, None) => {
                let moved = moved();
                let (pcs, solved) = principal_component_rig(
                    template,
                    moved.frames.view(),
                    animation.fps,
                    pca::MAX_COMPONENTS,
                )?;
                eprintln!(
                    "no rig for {}: morph targets are the animation's {} principal components; replay error {:.5} mm rms, {:.5} mm max",
                    template.path.display(),
                    pcs.targets.len(),
                    solved.residual_rms,
                    solved.residual_max
                );
                write_rig_glb(
                    &pcs.scaled(1.0 / MILLIMETRES_PER_METRE),
                    Some((solved.fps, &solved.weights)),
                    out,
                )?;
            }
            (kind, Some((_, solver))) => {
                let started = std::time::Instant::now();
                let mut solved = solver.solve(animation.frames.view(), animation.fps)?;
                override_solved(&mut solved, motion);
                if verbose {
                    eprintln!(
                        "blendshape solve: {} targets, {} frames in {:.1} ms; residual {:.3} mm rms, {:.3} mm max",
                        solved.names.len(),
                        solved.weights.nrows(),
                        started.elapsed().as_secs_f64() * 1e3,
                        solved.residual_rms,
                        solved.residual_max
                    );
                }
                match (kind, &self.plan) {
                    (OutputKind::Glb, Some(plan)) => {
                        for note in plan.write_glb(&solved, motion, out)? {
                            if verbose {
                                eprintln!("{note}");
                            }
                        }
                    }
                    (OutputKind::LiveLinkCsv, _) => ArkitCurves::from_solved(&solved)
                        .with_motion(motion)
                        .write_live_link_csv(out)?,
                    _ => ArkitCurves::from_solved(&solved)
                        .with_motion(motion)
                        .write_json(out)?,
                }
            }
        }
        Ok(())
    }
}

/// One clip to `--out` (`--out-dir` is [`crate::animate_many::run`]'s).
pub fn run(args: AnimateArgs) -> Result<()> {
    let out = args.out.clone().context("give --out or --out-dir")?;
    // Everything the options say is checked before any long work.
    if let Some(more) = args.more_clips.first() {
        bail!(
            "--out writes one clip's animation, and {} more clip(s) were given ({} …): use --out-dir DIR for many",
            args.more_clips.len(),
            more.display()
        );
    }
    if let Some(format) = &args.format {
        bail!(
            "--format {format} applies to --out-dir; --out takes its kind from its extension ({})",
            out.display()
        );
    }
    if args.shard.is_some() {
        bail!("--shard splits an --out-dir batch; --out animates one clip");
    }
    if args.keep_going || args.force {
        bail!("--keep-going and --force apply to --out-dir batches");
    }
    check_writable(&out, OutputKind::of(&out)?)?;
    let net = GdpNet::load(args.input.net.model_path()?)?;
    let template = Template::load(args.input.net.template_path()?)?;
    let style = net.style(&args.style.style)?;
    let writer = OutputWriter::new(&args, &template, &out)?;
    let started = std::time::Instant::now();
    let progress = crate::progress::Spinner::start(match &args.input.clip {
        Some(clip) => format!("animating {}", clip.display()),
        None => "animating the features".into(),
    });
    let (features, samples) = speech_features(&args.input, &net.config().front_end)?;
    let front_end_secs = started.elapsed().as_secs_f64();
    let animation = net.animate_template(&features, &style, &template)?;
    let motion = writer.motion_for(&animation, &samples);
    let total_secs = started.elapsed().as_secs_f64();
    progress.set_message(format!("writing {}", out.display()));
    writer.write(&out, &template, &animation, &motion, true)?;
    progress.finish();
    eprintln!(
        "{} frames ({:.2} s at {} fps, {} vertices) in {:.3} s (front-end {:.3} s) -> {}",
        animation.num_frames(),
        animation.duration_secs(),
        animation.fps,
        animation.num_vertices(),
        total_secs,
        front_end_secs,
        out.display()
    );
    Ok(())
}

#[derive(clap::Args)]
pub struct FeaturesArgs {
    /// Speech clip (WAV, FLAC, MP3, M4A/AAC or Ogg Vorbis); or use --list.
    #[arg(required_unless_present = "list")]
    pub audio: Option<PathBuf>,
    /// `whisper-tiny.en` (384-d), `whisper-base` (512-d, multilingual: its converted weights by
    /// --whisper) or `mfcc` (39-d), all at 50 fps.
    #[arg(long, default_value = "whisper-tiny.en")]
    pub front_end: String,
    #[command(flatten)]
    pub whisper: WhisperArgs,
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
    let whisper = if args.front_end == "mfcc" {
        PathBuf::new()
    } else {
        args.whisper.offline_path()?
    };
    let front_end = front_end_by_name(&args.front_end, &whisper, args.encoder_window.window()?)?;
    let jobs: Vec<(PathBuf, PathBuf)> = match (&args.list, args.audio, args.out) {
        (Some(list), _, _) => std::fs::read_to_string(list)
            .with_context(|| format!("reading {}", list.display()))?
            .lines()
            .filter(|l| !l.trim().is_empty())
            .map(|l| {
                let (a, o) = l.split_once('\t').with_context(|| {
                    format!("{}: `{l}` is not INPUT<TAB>OUTPUT", list.display())
                })?;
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
        eprintln!(
            "[{}/{}] {} frames × {} at {} fps -> {}",
            i + 1,
            jobs.len(),
            feats.num_frames(),
            feats.dim(),
            feats.fps,
            out.display()
        );
    }
    Ok(())
}

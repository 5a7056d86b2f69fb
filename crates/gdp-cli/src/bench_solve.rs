//! `gdp bench-solve`: frames per second of the blendshape solve on one thread — the shipped face's
//! 19 targets and 468 vertices, on the shipped model's animation of a clip (no peer runs the same
//! solve; the figure is the 10,000 frames/s target).

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Result;
use gdp_core::features::{FrontEnd, WhisperEncoder};
use gdp_core::rig::{BlendshapeSolver, SolverConfig};
use gdp_core::shipped::Shipped;
use gdp_core::{AudioClip, GdpNet, Rig, Template};

#[derive(clap::Args)]
pub struct BenchSolveArgs {
    /// The clip to animate (default: the test clip of the checkout).
    #[arg(long)]
    pub clip: Option<PathBuf>,
    /// Seconds to keep solving for.
    #[arg(long, default_value_t = 2.0)]
    pub secs: f64,
}

pub fn run(args: BenchSolveArgs) -> Result<()> {
    let clip = args.clip.unwrap_or_else(|| {
        gdp_core::shipped::workspace_dir().join("tests/data/speech/espeak_fox_16k.wav")
    });
    let net = GdpNet::load(Shipped::Model.or_default(None)?)?;
    let template = Template::load(Shipped::Template.or_default(None)?)?;
    let features = WhisperEncoder::load(Shipped::Whisper.or_default(None)?)?
        .features(&AudioClip::load(&clip)?)?;
    let animation = net.animate_template(&features, &net.style("0")?, &template)?;
    let rig = Rig::load(Shipped::FaceRig.or_default(None)?)?.in_millimetres();
    let solver = BlendshapeSolver::new(&rig, SolverConfig::default())?;
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build()?;
    let (frames, secs, residual) = pool.install(|| -> Result<(usize, f64, f32)> {
        let started = Instant::now();
        let (mut frames, mut residual) = (0, 0.0);
        while started.elapsed().as_secs_f64() < args.secs {
            let solved = solver.solve(animation.frames.view(), animation.fps)?;
            frames += solved.weights.nrows();
            residual = solved.residual_rms;
        }
        Ok((frames, started.elapsed().as_secs_f64(), residual))
    })?;
    println!(
        "blendshape solve, K = {}, N = {}, 1 thread: {:.0} frames/s ({frames} frames in {secs:.2} s; residual {residual:.3} mm rms)",
        rig.targets.len(),
        rig.num_vertices(),
        frames as f64 / secs
    );
    Ok(())
}

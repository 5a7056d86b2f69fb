//! `gdp`: animate speech clips with GDPnet, export meshes, and benchmark the engine.

mod animate;
mod animate_many;
mod bench;
mod bench_front_end;
mod bench_motion;
mod bench_solve;
mod bench_stream;
mod output_record;
mod progress;
mod python_peer;
mod stream;

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(
    name = "gdp",
    version,
    about = "GDPnet speech-driven 3D facial animation on the CPU"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Animate a face from speech: .npy [T, N, 3], .glb, Live Link .csv, ARKit .json, or OBJ frames.
    Animate(animate::AnimateArgs),
    /// Animate live speech: raw PCM on stdin → one JSON line per frame (time, ARKit weights) as soon as it is final.
    Stream(stream::StreamArgs),
    /// Compute a clip's speech features (Whisper or MFCC, 50 fps) into a [T, D] .npy.
    Features(animate::FeaturesArgs),
    /// Time GdpNet against PyTorch on the same weights, in one run, and print the ratios.
    Bench(bench::BenchArgs),
    /// Time the Rust Whisper front-end against ctranslate2 on the same audio, in one run.
    BenchFrontEnd(bench_front_end::BenchFrontEndArgs),
    /// Time the motion layer (blinks, gaze, brows, head) beside the network on the same clip.
    BenchMotion(bench_motion::BenchMotionArgs),
    /// Time the blendshape solve (frames/s on one thread) on the shipped face.
    BenchSolve(bench_solve::BenchSolveArgs),
    /// Time the live path: latency from speech to frame (p50, p99) and CPU per second of speech.
    BenchStream(bench_stream::BenchStreamArgs),
    /// List the kernel paths (GDP_KERNELS=NAME): which this CPU runs, and the one in use.
    Kernels {
        /// Only the names of the paths this CPU runs, one a line.
        #[arg(long)]
        names: bool,
    },
    /// Print a model's configuration (sizes, switches, subject names).
    Info {
        /// Model weights (.safetensors).
        #[arg(long)]
        model: Option<std::path::PathBuf>,
    },
}

fn main() -> anyhow::Result<()> {
    let cli = Cli::parse();
    // The shipped model, face and encoders travel inside the binary: an installed `gdp` needs
    // nothing beside it (files in its asset folders or GDP_ASSETS still override them).
    gdp_core::shipped::use_embedded(gdp_core::embedded_assets!());
    // A bad GDP_KERNELS is refused here rather than warned about at the first product.
    let path = gdp_core::nn::kernel_path::check_environment()?;
    match cli.command {
        Command::Animate(args) => match args.out_dir.clone() {
            Some(dir) => animate_many::run(&args, &dir),
            None => animate::run(args),
        },
        Command::Features(args) => animate::features(args),
        Command::Stream(args) => stream::run(args),
        Command::Bench(args) => bench::run(args),
        Command::BenchFrontEnd(args) => bench_front_end::run(args),
        Command::BenchSolve(args) => bench_solve::run(args),
        Command::BenchMotion(args) => bench_motion::run(args),
        Command::BenchStream(args) => bench_stream::run(args),
        Command::Kernels { names } => {
            print_kernel_paths(path, names);
            Ok(())
        }
        Command::Info { model } => {
            let path = gdp_core::shipped::Shipped::Model.or_default(model)?;
            let net = gdp_core::GdpNet::load(&path)?;
            println!("{}", serde_json::to_string_pretty(net.config())?);
            Ok(())
        }
    }
}

/// `gdp kernels`: every path, whether this CPU runs it, and the one `GDP_KERNELS` gives.
fn print_kernel_paths(in_use: gdp_core::nn::KernelPath, names_only: bool) {
    for path in gdp_core::nn::KernelPath::ALL {
        match (path.missing(), names_only) {
            (None, true) => println!("{path}"),
            (None, false) => {
                let mark = if path == in_use { "  (in use)" } else { "" };
                println!("{:<9} runs{mark}", path.name());
            }
            (Some(lacking), false) => {
                println!("{:<9} not on this CPU: needs {lacking}", path.name())
            }
            (Some(_), true) => {}
        }
    }
}

//! `gdp`: animate speech clips with GDPnet, export meshes, and benchmark the engine.

mod animate;
mod bench;
mod defaults;

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(name = "gdp", version, about = "GDPnet speech-driven 3D facial animation on the CPU")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Animate a face from speech and write the result (.npy [T, N, 3] or a folder of OBJ frames).
    Animate(animate::AnimateArgs),
    /// Time GdpNet against PyTorch on the same weights, in one run, and print the ratios.
    Bench(bench::BenchArgs),
    /// Print a model's configuration (sizes, switches, subject names).
    Info {
        /// Model weights (.safetensors).
        #[arg(long)]
        model: Option<std::path::PathBuf>,
    },
}

fn main() -> anyhow::Result<()> {
    match Cli::parse().command {
        Command::Animate(args) => animate::run(args),
        Command::Bench(args) => bench::run(args),
        Command::Info { model } => {
            let path = defaults::model_path(model)?;
            let net = gdp_core::GdpNet::load(&path)?;
            println!("{}", serde_json::to_string_pretty(net.config())?);
            Ok(())
        }
    }
}

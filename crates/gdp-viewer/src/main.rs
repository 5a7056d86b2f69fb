//! gdp-viewer: the talking-face window (wgpu + egui). Until the viewer lands this binary only
//! parses its arguments and says what is missing.

use clap::Parser;

#[derive(Parser)]
#[command(name = "gdp-viewer", version, about = "GDPnet talking-face viewer (not built yet: this binary only checks its arguments; use `gdp animate` meanwhile)")]
struct Args {
    /// Speech clip (WAV or FLAC).
    clip: std::path::PathBuf,
}

fn main() -> anyhow::Result<()> {
    let args = Args::parse();
    anyhow::bail!("the viewer is not built yet; animate {} with `gdp animate` instead", args.clip.display())
}

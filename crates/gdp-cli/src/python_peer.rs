//! The Python side of a benchmark (`gdp bench`, `gdp bench-front-end`): `python -m MODULE` run in
//! the checkout's `training/`, timing itself and printing one JSON object per line.

use std::fmt::Display;
use std::path::Path;
use std::process::Command;

use anyhow::{bail, Context, Result};
use serde::de::DeserializeOwned;

/// Runs `python -m module args…` in `training/` and parses each line of its stdout as a `T`;
/// `peer` names it in errors ("the PyTorch peer").
pub fn run_peer<T: DeserializeOwned>(
    python: &Path,
    module: &str,
    dir: &Path,
    args: &[String],
    peer: &str,
) -> Result<Vec<T>> {
    eprintln!("running {peer} with {} ...", python.display());
    let out = Command::new(python)
        .current_dir(gdp_core::shipped::workspace_dir().join("training"))
        .args(["-m", module, "--dir"])
        .arg(std::path::absolute(dir)?)
        .args(args)
        .output()
        .with_context(|| format!("starting {} for {peer}", python.display()))?;
    if !out.status.success() {
        bail!("{peer} failed:\n{}", String::from_utf8_lossy(&out.stderr));
    }
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(|line| serde_json::from_str(line).with_context(|| format!("{peer} printed {line:?}")))
        .collect()
}

/// `1,2,4`: a list argument as the peers read it.
pub fn comma_list<T: Display>(values: &[T]) -> String {
    values
        .iter()
        .map(|v| v.to_string())
        .collect::<Vec<_>>()
        .join(",")
}

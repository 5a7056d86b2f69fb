//! Running `gdp-viewer` from the tests, as on a machine without a display.

#![allow(dead_code, clippy::unwrap_used)]

use std::process::{Command, Output};

/// `gdp-viewer ARGS` with no display to open a window on.
pub fn viewer(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_gdp-viewer"))
        .args(args)
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .output()
        .unwrap()
}

//! Helpers for this workspace's tests (not part of the library's API): running a test on every
//! kernel path the CPU has, saying out loud what did not run, and folders that do not outlive a
//! test.
//!
//! Both write to the process's stderr directly rather than through `eprintln!`, which the test
//! harness captures for passing tests: a path not run must show in the log of a green run.
//! `scripts/test.sh` counts the `not run:` lines at the end.

use std::io::Write;
use std::ops::Deref;
use std::path::Path;
use std::process::Command;

use crate::nn::kernel_path::{self, KernelPath};
use crate::shipped::Shipped;
use crate::stream::Streamer;

/// A line on stderr that survives the test harness's capture.
fn say(line: &str) {
    let mut err = std::io::stderr().lock();
    let _ = writeln!(err, "{line}");
}

/// Says that `what` was not run and why (`not run: WHAT: WHY`): a check the machine cannot make is
/// reported, never passed in silence.
pub fn not_run(what: &str, why: &str) {
    say(&format!("not run: {what}: {why}"));
}

/// A fresh folder for one test's files (`gdp-NAME-` and a random suffix, in the system's temporary
/// folder), removed with everything in it when dropped: when the test returns or its assertion
/// unwinds. Derefs to its path.
pub struct Scratch(tempfile::TempDir);

impl Scratch {
    pub fn new(name: &str) -> Scratch {
        let dir = tempfile::Builder::new()
            .prefix(&format!("gdp-{name}-"))
            .tempdir()
            .unwrap_or_else(|e| panic!("a temporary folder for {name}: {e}"));
        Scratch(dir)
    }
}

impl Deref for Scratch {
    type Target = Path;
    fn deref(&self) -> &Path {
        self.0.path()
    }
}

impl AsRef<Path> for Scratch {
    fn as_ref(&self) -> &Path {
        self.0.path()
    }
}

/// A pool of `threads` workers for a test that compares one thread's result with several threads'.
pub fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("a test's thread pool")
}

/// A client the tests need is missing (ffmpeg, the glTF validator, Blender, a graphics adapter):
/// on a developer's machine a check [`not_run`], said so; where `GDP_REQUIRE_CLIENTS=1`
/// (`scripts/test.sh`, so CI, which installs them all) a failure.
pub fn client_missing(what: &str, why: &str) {
    assert!(
        std::env::var("GDP_REQUIRE_CLIENTS").as_deref() != Ok("1"),
        "{what}: {why}; GDP_REQUIRE_CLIENTS=1 requires it"
    );
    not_run(what, why);
}

/// What `gdp stream` and `gdp-viewer --stream` print for the shipped model and streaming encoder,
/// `look-ahead N ms`, read from [`Streamer::lookahead_ms`] (the tests compare the binaries' words
/// with the API, not with a number written down), and the milliseconds themselves.
pub fn shipped_stream_lookahead() -> (String, f64) {
    let streamer = Shipped::Model
        .or_default(None)
        .and_then(|model| {
            Streamer::load(
                &model,
                None,
                &Shipped::Template.or_default(None)?,
                None,
                "default",
                None,
            )
        })
        .unwrap_or_else(|e| panic!("the shipped model streams: {e}"));
    let ms = streamer.lookahead_ms();
    (format!("look-ahead {ms:.0} ms"), ms)
}

/// A flat grid of `rows × cols` vertices in the z = 0 plane, `step` apart from `origin` (x along a
/// row, y across rows), two triangles a cell: a stand-in character for the retargeting tests.
pub fn grid_mesh(
    rows: usize,
    cols: usize,
    step: [f32; 2],
    origin: [f32; 2],
) -> (Vec<[f32; 3]>, Vec<[u32; 3]>) {
    let positions = (0..rows * cols)
        .map(|i| {
            [
                origin[0] + (i % cols) as f32 * step[0],
                origin[1] + (i / cols) as f32 * step[1],
                0.0,
            ]
        })
        .collect();
    let cols_u32 = cols as u32;
    let triangles = (0..rows.saturating_sub(1))
        .flat_map(|r| {
            (0..cols.saturating_sub(1)).flat_map(move |c| {
                let i = (r * cols + c) as u32;
                [
                    [i, i + 1, i + cols_u32],
                    [i + 1, i + 1 + cols_u32, i + cols_u32],
                ]
            })
        })
        .collect();
    (positions, triangles)
}

/// Runs `body` on every kernel path this CPU has, each in a process of its own (the path is the
/// process's, decided at its first product): the test binary runs `test` alone again with
/// `GDP_KERNELS` set to each path. `test` must be the test's full name as the harness lists it
/// (`module::function` for unit tests, the function's name in an integration test); a child that
/// ran no test fails the parent. Paths the CPU lacks are reported by [`not_run`].
///
/// A body's stderr lines that start with `measured: ` are repeated by the parent, under the path's
/// name, so the largest difference on each path is in the log beside its bound.
///
/// Where `GDP_KERNELS` is already set (a child, or someone checking one path by hand), `body` runs
/// once, here, on that path.
pub fn on_every_kernel_path(test: &str, body: impl FnOnce(KernelPath)) {
    if std::env::var("GDP_KERNELS").is_ok_and(|v| !v.is_empty() && v != "auto") {
        let path = kernel_path::check_environment().unwrap_or_else(|e| panic!("{e}"));
        return body(path);
    }
    let exe = std::env::current_exe().expect("the test binary's path");
    let (paths, lacking) = KernelPath::on_this_cpu();
    for (path, why) in lacking {
        not_run(&format!("{test} on kernel path {path}"), why);
    }
    let mut failures = Vec::new();
    for path in paths {
        let child = Command::new(&exe)
            .args([test, "--exact", "--nocapture", "--test-threads=1"])
            .env("GDP_KERNELS", path.name())
            .output()
            .expect("the test binary runs again");
        let text = format!(
            "{}{}",
            String::from_utf8_lossy(&child.stdout),
            String::from_utf8_lossy(&child.stderr)
        );
        let passed = child.status.success() && text.contains(" 1 passed;");
        // What the body measured (its `measured: …` lines), with the path it was measured on.
        for line in text.lines().filter(|l| l.starts_with("measured: ")) {
            say(&format!("{test} on kernel path {path}: {line}"));
        }
        say(&format!(
            "{test} on kernel path {path}: {}",
            if passed { "passed" } else { "FAILED" }
        ));
        if !passed {
            failures.push(format!("── on kernel path {path} ──\n{text}"));
        }
    }
    assert!(
        failures.is_empty(),
        "{test} failed on {} kernel path(s):\n{}",
        failures.len(),
        failures.join("\n")
    );
}

/// `#[test] fn NAME() { BODY }` run by [`on_every_kernel_path`] under the test's own name (for a
/// unit test, its module path within the crate; for an integration test, the function's name).
#[macro_export]
macro_rules! kernel_path_test {
    ($(#[$meta:meta])* fn $name:ident() $body:block) => {
        $(#[$meta])*
        #[test]
        fn $name() {
            let module = module_path!().split_once("::").map_or("", |(_, rest)| rest);
            let name = match module {
                "" => stringify!($name).to_string(),
                module => format!("{module}::{}", stringify!($name)),
            };
            $crate::testing::on_every_kernel_path(&name, |_| $body);
        }
    };
}

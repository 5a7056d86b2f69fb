//! The command line never drops, mislabels or stale-keeps work: each case of the CLI issue either
//! gives the right output, or one clear line naming the problem and a non-zero exit before any long
//! work, with no output left behind. (Numbers in the test names are the issue's.)

#![allow(clippy::unwrap_used)]

mod clients;
mod stream_support;

use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

use clients::checkout;
use gdp_core::testing::Scratch;
use stream_support::{fox, fox_pcm, stream};

fn temp(name: &str) -> Scratch {
    Scratch::new(&format!("nlw-{name}"))
}

fn gdp(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_gdp"))
        .args(args)
        .output()
        .unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).to_string()
}

/// That `o` failed with a message containing every one of `needles`.
fn fails_saying(o: &Output, needles: &[&str]) {
    let err = stderr(o);
    assert!(!o.status.success(), "succeeded: {err}");
    for n in needles {
        assert!(err.contains(n), "{n:?} not in: {err}");
    }
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// The frames of a `.npy` recording that NumPy would load: the header's count of whole frames.
fn recorded_frames(path: &Path) -> usize {
    let bytes = std::fs::read(path).unwrap();
    let header = String::from_utf8_lossy(&bytes[10..128]).to_string();
    let shape = header.split("'shape': (").nth(1).unwrap();
    let dims: Vec<usize> = shape
        .split(')')
        .next()
        .unwrap()
        .split(',')
        .filter_map(|d| d.trim().parse().ok())
        .collect();
    let [t, n, 3] = dims[..] else {
        panic!("{header}")
    };
    let declared = 128 + t * n * 3 * 4;
    assert!(
        bytes.len() >= declared,
        "{} bytes, {declared} declared",
        bytes.len()
    );
    // What the header declares is a valid array.
    let view = <ndarray::ArrayView3<f32> as ndarray_npy::ViewNpyExt>::view_npy(&bytes[..declared]);
    assert_eq!(view.unwrap().dim(), (t, n, 3));
    t
}

#[test]
fn case_01_more_clips_with_out_is_refused_not_dropped() {
    let dir = temp("c01");
    let out = dir.join("x.npy");
    let o = gdp(&["animate", s(&fox()), "missing.wav", "--out", s(&out)]);
    fails_saying(&o, &["--out writes one clip", "missing.wav", "--out-dir"]);
    assert!(!out.exists());
}

#[test]
fn case_02_stream_writes_npy_only_and_says_so() {
    let dir = temp("c02");
    let out = dir.join("x.glb");
    let o = stream(&["--out", s(&out)], fox_pcm());
    fails_saying(&o, &["x.glb", "records .npy only"]);
    assert!(o.stdout.is_empty(), "no frame was streamed");
    assert!(!out.exists());
}

#[test]
fn case_03_an_extension_gdp_does_not_write_is_refused() {
    let dir = temp("c03");
    let out = dir.join("out.mp4");
    let o = gdp(&["animate", s(&fox()), "--out", s(&out)]);
    fails_saying(&o, &["out.mp4", "no .mp4 files", "gdp-viewer", "--video"]);
    assert!(!out.exists(), "no folder named out.mp4");
}

#[test]
fn case_04_outputs_and_options_are_checked_before_the_work() {
    let dir = temp("c04");
    // A bad character is named before the clip is even read (the clip here does not exist).
    let out = dir.join("a.glb");
    let o = gdp(&[
        "animate",
        "nope.wav",
        "--character",
        "/nonexistent/c.glb",
        "--out",
        s(&out),
    ]);
    fails_saying(&o, &["/nonexistent/c.glb"]);
    // A template without a rig asked for ARKit curves: named before the clip is read.
    let template = checkout().join("assets/face/mediapipe_canonical.obj");
    let out = dir.join("a.csv");
    let o = gdp(&[
        "animate",
        "nope.wav",
        "--template",
        s(&template),
        "--out",
        s(&out),
    ]);
    fails_saying(&o, &["no ARKit rig", "--rig"]);
    // An output folder that does not exist.
    let o = gdp(&["animate", "nope.wav", "--out", "/nonexistent/x.npy"]);
    fails_saying(&o, &["/nonexistent/x.npy", "does not exist"]);
    // The stream's recording: refused before any speech is read.
    let o = stream(&["--out", "/nonexistent/x.npy"], fox_pcm());
    fails_saying(&o, &["/nonexistent/x.npy", "does not exist"]);
    assert!(o.stdout.is_empty());
    assert!(
        std::fs::read_dir(&dir).unwrap().next().is_none(),
        "nothing written"
    );
}

#[test]
fn case_05_a_reused_obj_folder_keeps_no_stale_frames() {
    let dir = temp("c05");
    let frames = dir.join("frames");
    std::fs::create_dir_all(&frames).unwrap();
    // What a 691-frame clip left, and a file of the user's.
    for name in ["frame_00306.obj", "frame_00690.obj", "notes.txt"] {
        std::fs::write(frames.join(name), b"old").unwrap();
    }
    let o = gdp(&["animate", s(&fox()), "--out", s(&frames)]);
    assert!(o.status.success(), "{}", stderr(&o));
    let objs = std::fs::read_dir(&frames)
        .unwrap()
        .filter(|e| {
            e.as_ref()
                .unwrap()
                .path()
                .extension()
                .is_some_and(|x| x == "obj")
        })
        .count();
    assert_eq!(objs, 306, "the fox clip's 306 frames, no stale ones");
    assert!(frames.join("notes.txt").exists(), "the user's file stays");
}

#[test]
fn case_06_and_13_stream_input_is_checked() {
    fails_saying(
        &stream(&["--rate", "1"], vec![0; 3200]),
        &["--rate 1 Hz", "8000–192000"],
    );
    fails_saying(
        &stream(&["--channels", "0"], vec![0; 3200]),
        &["--channels 0"],
    );
    // A WAV file piped in is named, not read as PCM header and all.
    let o = stream(&[], std::fs::read(fox()).unwrap());
    fails_saying(&o, &["WAV header", "raw PCM", "--realtime"]);
    assert!(o.stdout.is_empty());
}

#[test]
fn case_07_resume_redoes_incomplete_or_differently_made_outputs_and_force_redoes_all() {
    let dir = temp("c07");
    let clips: Vec<PathBuf> = (0..2)
        .map(|i| {
            let p = dir.join(format!("clip{i}.wav"));
            std::fs::copy(fox(), &p).unwrap();
            p
        })
        .collect();
    let out = dir.join("out");
    let run = |extra: &[&str]| {
        let mut args = vec!["animate", s(&clips[0]), s(&clips[1]), "--out-dir", s(&out)];
        args.extend(extra);
        let o = gdp(&args);
        assert!(o.status.success(), "{}", stderr(&o));
        stderr(&o)
    };
    assert!(run(&[]).contains("2 clips animated (0 already done)"));
    let made = std::fs::read(out.join("clip0.npy")).unwrap();
    assert!(run(&[]).contains("0 clips animated (2 already done)"));
    // An emptied output is not done.
    std::fs::write(out.join("clip1.npy"), b"").unwrap();
    assert!(run(&[]).contains("1 clips animated (1 already done)"));
    // Another style: every output is redone, and differs.
    assert!(run(&["--style", "S05"]).contains("2 clips animated (0 already done)"));
    assert_ne!(std::fs::read(out.join("clip0.npy")).unwrap(), made);
    // A clip whose audio changed is redone.
    std::fs::copy(
        checkout().join("tests/data/speech/espeak_fox_16k.flac"),
        &clips[1],
    )
    .unwrap();
    let log = run(&["--style", "S05"]);
    assert!(log.contains("1 clips animated (1 already done)"), "{log}");
    assert!(run(&["--style", "S05", "--force"]).contains("2 clips animated (0 already done)"));
}

#[test]
fn case_08_keep_going_writes_the_good_clips_and_lists_the_bad() {
    let dir = temp("c08");
    let good = dir.join("good.wav");
    std::fs::copy(fox(), &good).unwrap();
    let text = dir.join("text.wav");
    std::fs::write(&text, b"not audio at all").unwrap();
    let missing = dir.join("missing.wav");
    let out = dir.join("out");
    let args = |extra: &'static str| {
        let mut a = vec![
            "animate",
            s(&text),
            s(&missing),
            s(&good),
            "--out-dir",
            s(&out),
        ];
        if !extra.is_empty() {
            a.push(extra);
        }
        a
    };
    // Without --keep-going the missing clip is named before any work.
    let o = gdp(&args(""));
    fails_saying(&o, &["missing.wav", "--keep-going"]);
    assert!(!out.join("good.npy").exists());
    let o = gdp(&args("--keep-going"));
    fails_saying(
        &o,
        &[
            "2 clip(s) failed",
            "text.wav",
            "missing.wav",
            "2 of 3 clips failed",
        ],
    );
    assert!(out.join("good.npy").is_file());
    assert!(!out.join("text.npy").exists() && !out.join("missing.npy").exists());
}

#[test]
fn case_09_a_missing_file_is_said_once() {
    let o = gdp(&["animate", "/nonexistent/clip.wav", "--out", "x.npy"]);
    let err = stderr(&o);
    assert!(!o.status.success());
    assert_eq!(err.matches("No such file").count(), 1, "{err}");
}

#[test]
fn case_10_help_names_every_output_and_the_shipped_styles() {
    let animate = String::from_utf8(gdp(&["animate", "--help"]).stdout).unwrap();
    for needle in [
        ".glb",
        ".csv",
        ".json",
        "S01=0.5,S04=0.5",
        "--keep-going",
        "--force",
    ] {
        assert!(animate.contains(needle), "{needle} not in animate --help");
    }
    let top = String::from_utf8(gdp(&["--help"]).stdout).unwrap();
    assert!(top.contains(".glb") && top.contains(".csv"), "{top}");
    let stream = String::from_utf8(gdp(&["stream", "--help"]).stdout).unwrap();
    assert!(
        stream.contains("--template <TEMPLATE>\n          Neutral face mesh"),
        "{stream}"
    );
    for help in [&animate, &stream] {
        assert!(
            !help.contains("F1=0.5") && !help.contains("A=0.5"),
            "{help}"
        );
    }
}

#[test]
fn case_11_options_that_do_not_apply_are_refused() {
    let o = gdp(&["animate", s(&fox()), "--out", "x.npy", "--format", "glb"]);
    fails_saying(&o, &["--format glb applies to --out-dir"]);
    let o = gdp(&["animate", s(&fox()), "--out", "x.npy", "--shard", "0/2"]);
    fails_saying(&o, &["--shard"]);
    let o = gdp(&["animate", s(&fox()), "--out", "x.npy", "--keep-going"]);
    fails_saying(&o, &["--keep-going"]);
    assert!(!Path::new("x.npy").exists());
}

#[test]
fn case_12_gdp_assets_is_the_only_folder_searched_when_set() {
    let empty = temp("c12");
    let o = Command::new(env!("CARGO_BIN_EXE_gdp"))
        .args(["animate", s(&fox()), "--out", s(&empty.join("x.npy"))])
        .env("GDP_ASSETS", empty.as_os_str())
        .output()
        .unwrap();
    fails_saying(&o, &[s(&empty), "only it is searched"]);
}

#[test]
fn case_14_long_work_shows_progress_on_a_terminal() {
    // `script` gives the command a terminal (util-linux, in every Debian).
    let dir = temp("c14");
    let out = dir.join("x.npy");
    let cmd = format!(
        "{} animate {} --out {}",
        env!("CARGO_BIN_EXE_gdp"),
        s(&fox()),
        s(&out)
    );
    let o = match Command::new("script")
        .args(["-qec", &cmd, "/dev/null"])
        .output()
    {
        Ok(o) => o,
        Err(e) => {
            return gdp_core::testing::not_run(
                "progress on a terminal",
                &format!("no `script` ({e})"),
            )
        }
    };
    let screen = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{screen}");
    assert!(
        screen.contains("animating") && screen.contains("espeak_fox_16k.wav"),
        "{screen}"
    );
    // Piped, no spinner: the plain summary line only.
    let piped = stderr(&gdp(&["animate", s(&fox()), "--out", s(&out)]));
    assert!(!piped.contains("animating"), "{piped}");
}

#[test]
fn stream_recording_survives_sigint_and_a_closed_pipe() {
    let dir = temp("rec");
    // Killed in the middle of a paced stream (SIGKILL: what Ctrl-C does to a process that does not
    // catch it, and what a parent that ignores SIGINT cannot pass on), the file holds every frame
    // streamed so far.
    let out = dir.join("live.npy");
    let mut child = Command::new(env!("CARGO_BIN_EXE_gdp"))
        .args(["stream", "--realtime", s(&fox()), "--out", s(&out)])
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut lines = BufReader::new(child.stdout.take().unwrap()).lines();
    for _ in 0..60 {
        lines.next().unwrap().unwrap();
    }
    let pid = child.id().to_string();
    assert!(Command::new("kill")
        .args(["-KILL", &pid])
        .status()
        .unwrap()
        .success());
    let seen = 60 + lines.count();
    assert!(!child.wait().unwrap().success(), "ended by the signal");
    let frames = recorded_frames(&out);
    assert!(
        frames >= 60 && frames <= seen + 1 && frames < 306,
        "{frames} recorded, {seen} seen"
    );

    // stdout closed by its reader after one line: the stream stops, the recording is kept.
    let out = dir.join("piped.npy");
    let mut child = Command::new(env!("CARGO_BIN_EXE_gdp"))
        .args(["stream", "--out", s(&out)])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdin = child.stdin.take().unwrap();
    let pcm = fox_pcm();
    let feeder = std::thread::spawn(move || stdin.write_all(&pcm).ok());
    let mut stdout = BufReader::new(child.stdout.take().unwrap());
    let mut first = String::new();
    stdout.read_line(&mut first).unwrap();
    drop(stdout);
    let done = child.wait_with_output().unwrap();
    feeder.join().unwrap();
    assert!(done.status.success(), "{}", stderr(&done));
    assert!(
        stderr(&done).contains("stdout was closed"),
        "{}",
        stderr(&done)
    );
    assert!(recorded_frames(&out) >= 1);
}

#[test]
fn case_15_an_mp3_clip_animates_like_its_wav() {
    let dir = temp("c15");
    let mp3 = dir.join("fox.mp3");
    let made = Command::new("ffmpeg")
        .args([
            "-loglevel",
            "error",
            "-y",
            "-i",
            s(&fox()),
            "-c:a",
            "libmp3lame",
            s(&mp3),
        ])
        .status();
    match made {
        Ok(status) => assert!(status.success()),
        Err(e) => {
            return gdp_core::testing::client_missing(
                "gdp animate on an MP3",
                &format!("no ffmpeg ({e})"),
            )
        }
    }
    let out = dir.join("fox.json");
    let o = gdp(&["animate", s(&mp3), "--out", s(&out)]);
    assert!(o.status.success(), "{}", stderr(&o));
    let curves: serde_json::Value = serde_json::from_slice(&std::fs::read(&out).unwrap()).unwrap();
    let jaw = curves["curves"]["jawOpen"].as_array().unwrap();
    // The fox clip's 306 frames, give or take the MP3's padding, and a jaw that moves.
    assert!((300..=320).contains(&jaw.len()), "{} frames", jaw.len());
    assert!(jaw.iter().any(|v| v.as_f64().unwrap() > 0.1));
}

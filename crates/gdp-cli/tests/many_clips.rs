//! `gdp animate a.wav b.wav … --out-dir D`: one process for many clips — every output as a single-clip
//! run writes it, finished outputs skipped on a rerun, `--shard i/n`, clashing names refused.

#![allow(clippy::unwrap_used)]

mod clients;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use clients::checkout;
use gdp_core::testing::Scratch;

fn temp(name: &str) -> Scratch {
    Scratch::new(&format!("many-{name}"))
}

/// `n` copies of the fox clip in `dir`, named clip0.wav, clip1.wav, …
fn clips(dir: &Path, n: usize) -> Vec<PathBuf> {
    let fox = checkout().join("tests/data/speech/espeak_fox_16k.wav");
    (0..n)
        .map(|i| {
            let p = dir.join(format!("clip{i}.wav"));
            std::fs::copy(&fox, &p).unwrap();
            p
        })
        .collect()
}

fn gdp(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_gdp"))
        .args(args)
        .output()
        .unwrap()
}

/// `gdp animate <inputs> --out-dir out <options>`.
fn animate_into(inputs: &[PathBuf], out: &Path, options: &[&str]) -> Output {
    let mut args: Vec<&str> = vec!["animate"];
    args.extend(inputs.iter().map(|p| p.to_str().unwrap()));
    args.extend(["--out-dir", out.to_str().unwrap()]);
    args.extend(options);
    gdp(&args)
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).to_string()
}

#[test]
fn many_clips_write_what_single_runs_write_and_resume() {
    let dir = temp("resume");
    let inputs = clips(&dir, 3);
    let out = dir.join("out");
    let first = animate_into(&inputs, &out, &["--format", "json"]);
    assert!(first.status.success(), "{}", stderr(&first));
    assert!(
        stderr(&first).contains("3 clips animated (0 already done)"),
        "{}",
        stderr(&first)
    );

    let single = dir.join("single.json");
    let one = gdp(&[
        "animate",
        inputs[0].to_str().unwrap(),
        "--out",
        single.to_str().unwrap(),
    ]);
    assert!(one.status.success(), "{}", stderr(&one));
    for i in 0..3 {
        assert_eq!(
            std::fs::read(out.join(format!("clip{i}.json"))).unwrap(),
            std::fs::read(&single).unwrap(),
            "clip{i}: as a single run writes it"
        );
    }

    std::fs::remove_file(out.join("clip1.json")).unwrap();
    let again = animate_into(&inputs, &out, &["--format", "json"]);
    assert!(again.status.success(), "{}", stderr(&again));
    assert!(
        stderr(&again).contains("1 clips animated (2 already done)"),
        "{}",
        stderr(&again)
    );
    assert_eq!(
        std::fs::read(out.join("clip1.json")).unwrap(),
        std::fs::read(&single).unwrap()
    );
}

#[test]
fn glb_outputs_of_many_clips_share_one_prepared_rig() {
    let dir = temp("glb");
    let inputs = clips(&dir, 2);
    let out = dir.join("out");
    let o = animate_into(&inputs, &out, &["--format", "glb"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let single = dir.join("single.glb");
    assert!(gdp(&[
        "animate",
        inputs[0].to_str().unwrap(),
        "--out",
        single.to_str().unwrap()
    ])
    .status
    .success());
    for name in ["clip0.glb", "clip1.glb"] {
        assert_eq!(
            std::fs::read(out.join(name)).unwrap(),
            std::fs::read(&single).unwrap(),
            "{name}"
        );
    }
}

#[test]
fn shards_split_the_clips_and_clashing_names_are_refused() {
    let dir = temp("shard");
    let inputs = clips(&dir, 4);
    let out = dir.join("out");
    let o = animate_into(&inputs, &out, &["--shard", "1/2"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let mut written: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    written.sort();
    // (Beside them, the hidden folder of what made each: see the resume test.)
    assert_eq!(written, [".gdp-made", "clip1.npy", "clip3.npy"]);
    assert!(out.join(".gdp-made/clip1.npy.json").is_file());

    let other = dir.join("elsewhere");
    std::fs::create_dir_all(&other).unwrap();
    let twin = other.join("clip0.wav");
    std::fs::copy(&inputs[0], &twin).unwrap();
    let o = animate_into(&[inputs[0].clone(), twin], &dir.join("clash"), &[]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("would both write"), "{}", stderr(&o));
}

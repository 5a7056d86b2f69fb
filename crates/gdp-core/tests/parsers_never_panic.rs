//! Property tests of every parser that takes user input (WAV, FLAC, MP3, M4A, Ogg, OBJ, PLY,
//! safetensors, npy, glTF):
//! valid files with random byte flips, insertions and truncations must load or give an error —
//! never panic, hang or allocate what a corrupt header claims. Headers that claim huge sizes are
//! checked on their own below.

#![allow(clippy::unwrap_used)]

use std::path::{Path, PathBuf};

use gdp_core::export::glb_builder::GlbBuilder;
use gdp_core::export::{write_rig_glb, RetargetPlan};
use gdp_core::features::npy::{read_matrix_npy, write_matrix_npy};
use gdp_core::rig::{Character, MorphTarget};
use gdp_core::testing::Scratch;
use gdp_core::{AudioClip, Rig, Template, Weights};
use proptest::prelude::*;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn small_wav() -> Vec<u8> {
    let scratch = Scratch::new("parsers");
    let path = scratch.join("seed.wav");
    let spec = hound::WavSpec {
        channels: 2,
        sample_rate: 22_050,
        bits_per_sample: 16,
        sample_format: hound::SampleFormat::Int,
    };
    let mut w = hound::WavWriter::create(&path, spec).unwrap();
    for i in 0..2_000i32 {
        w.write_sample(((i * 37) % 2000 - 1000) as i16).unwrap();
    }
    w.finalize().unwrap();
    std::fs::read(path).unwrap()
}

fn small_npy() -> Vec<u8> {
    let scratch = Scratch::new("parsers");
    let path = scratch.join("seed.npy");
    write_matrix_npy(
        &path,
        &ndarray::Array2::from_shape_fn((6, 4), |(i, j)| (i * 4 + j) as f32),
    )
    .unwrap();
    std::fs::read(path).unwrap()
}

/// A two-target rig with an animation, as `gdp animate` writes one.
fn small_glb(name: &str) -> Vec<u8> {
    let scratch = Scratch::new("parsers");
    let path = scratch.join(name);
    let target = |name: &str, dy: f32| MorphTarget {
        name: name.into(),
        deltas: vec![[0.0, dy, 0.0]; 4],
    };
    let rig = Rig {
        name: "quad".into(),
        neutral: vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
        ],
        triangles: vec![[0, 1, 2], [0, 2, 3]],
        targets: vec![target("jawOpen", -0.1), target("eyeBlink_L", 0.05)],
        path: path.clone(),
    };
    write_rig_glb(
        &rig,
        Some((60.0, &ndarray::arr2(&[[0.0, 1.0], [0.5, 0.5], [1.0, 0.0]]))),
        &path,
    )
    .unwrap();
    std::fs::read(path).unwrap()
}

const OBJ: &[u8] =
    b"# a quad\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nf 1/1 2/1 3/1\nf 1 3 4\n";
const PLY: &[u8] = b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";

#[derive(Debug, Clone)]
enum Mutation {
    Flip { at: usize, byte: u8 },
    Insert { at: usize, byte: u8 },
    Truncate { at: usize },
}

fn mutations() -> impl Strategy<Value = Vec<Mutation>> {
    prop::collection::vec(
        prop_oneof![
            (any::<usize>(), any::<u8>()).prop_map(|(at, byte)| Mutation::Flip { at, byte }),
            (any::<usize>(), any::<u8>()).prop_map(|(at, byte)| Mutation::Insert { at, byte }),
            any::<usize>().prop_map(|at| Mutation::Truncate { at }),
        ],
        1..6,
    )
}

/// (extension, file bytes) of each compressed seed.
type Seeds = [(String, Vec<u8>); 3];

/// Half a second of the fox clip as MP3, M4A (AAC) and Ogg Vorbis, made once by ffmpeg; `None`
/// (said once) where ffmpeg is absent and not required.
fn compressed_seeds() -> Option<&'static Seeds> {
    static SEEDS: std::sync::OnceLock<Option<Seeds>> = std::sync::OnceLock::new();
    SEEDS
        .get_or_init(|| {
            let wav = root().join("tests/data/speech/espeak_fox_16k.wav");
            let scratch = Scratch::new("parsers");
            let make = |ext: &str, codec: &str| -> Option<(String, Vec<u8>)> {
                let out = scratch.join(format!("seed.{ext}"));
                let status = std::process::Command::new("ffmpeg")
                    .args(["-loglevel", "error", "-y", "-t", "0.5", "-i"])
                    .arg(&wav)
                    .args(["-c:a", codec])
                    .arg(&out)
                    .status();
                match status {
                    Ok(s) if s.success() => Some((format!("m.{ext}"), std::fs::read(&out).ok()?)),
                    Ok(s) => panic!("ffmpeg -c:a {codec}: {s}"),
                    Err(e) => {
                        gdp_core::testing::client_missing(
                            "MP3/M4A/Ogg parser properties",
                            &format!("no ffmpeg ({e})"),
                        );
                        None
                    }
                }
            };
            Some([
                make("mp3", "libmp3lame")?,
                make("m4a", "aac")?,
                make("ogg", "libvorbis")?,
            ])
        })
        .as_ref()
}

fn mutate(seed: &[u8], ms: &[Mutation]) -> Vec<u8> {
    let mut b = seed.to_vec();
    for m in ms {
        match *m {
            Mutation::Flip { at, byte } if !b.is_empty() => {
                let i = at % b.len();
                b[i] ^= byte | 1;
            }
            Mutation::Insert { at, byte } => {
                let i = at % (b.len() + 1);
                b.insert(i, byte);
            }
            Mutation::Truncate { at } => b.truncate(at % (b.len() + 1)),
            _ => {}
        }
    }
    b
}

/// Writes the mutated bytes and runs `load`; a panic fails the property.
fn loads_or_errs(name: &str, bytes: &[u8], load: impl Fn(&Path) -> bool) {
    let scratch = Scratch::new("parsers");
    let path = scratch.join(name);
    std::fs::write(&path, bytes).unwrap();
    // Loading or refusing are both fine; only a panic (or an abort on a huge allocation) fails.
    std::hint::black_box(load(&path));
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn wav(ms in mutations()) {
        loads_or_errs("m.wav", &mutate(&small_wav(), &ms), |p| AudioClip::load(p).is_ok());
    }

    #[test]
    fn flac(ms in mutations()) {
        let seed = std::fs::read(root().join("tests/data/speech/espeak_fox_16k.flac")).unwrap();
        // Mutate the header and the first frames (where the parser's decisions are), keep it short.
        let head = &seed[..seed.len().min(6_000)];
        loads_or_errs("m.flac", &mutate(head, &ms), |p| AudioClip::load(p).is_ok());
    }

    #[test]
    fn obj(ms in mutations()) {
        loads_or_errs("m.obj", &mutate(OBJ, &ms), |p| Template::load(p).is_ok());
    }

    #[test]
    fn ply(ms in mutations()) {
        loads_or_errs("m.ply", &mutate(PLY, &ms), |p| Template::load(p).is_ok());
    }

    #[test]
    fn safetensors(ms in mutations()) {
        let seed = std::fs::read(root().join("tests/data/gdpnet/voca_io.safetensors")).unwrap();
        let bytes = mutate(&seed[..seed.len().min(20_000)], &ms);
        loads_or_errs("m.safetensors", &bytes, |p| Weights::open(p).is_ok());
    }

    #[test]
    fn glb(ms in mutations()) {
        let names = vec!["jawOpen".to_string()];
        loads_or_errs("m.glb", &mutate(&small_glb("seed.glb"), &ms), |p| {
            Rig::load(p).is_ok() | RetargetPlan::new(p, &names).is_ok() | GlbBuilder::from_file(p).is_ok() | Character::load(p, &names).is_ok()
        });
    }

    #[test]
    fn gltf_json(ms in mutations()) {
        // The JSON of a .gltf (the glb's JSON chunk with its buffer as a data: URI is not needed:
        // a missing or short buffer must be an error too).
        let glb = small_glb("seed-json.glb");
        let json_len = u32::from_le_bytes(glb[12..16].try_into().unwrap()) as usize;
        let names = vec!["jawOpen".to_string()];
        loads_or_errs("m.gltf", &mutate(&glb[20..20 + json_len], &ms), |p| Rig::load(p).is_ok() | Character::load(p, &names).is_ok());
    }

    #[test]
    fn mp3_m4a_ogg(ms in mutations(), kind in 0..3usize) {
        if let Some(seeds) = compressed_seeds() {
            let (name, seed) = &seeds[kind];
            loads_or_errs(name, &mutate(seed, &ms), |p| AudioClip::load(p).is_ok());
        }
    }

    #[test]
    fn npy(ms in mutations()) {
        loads_or_errs("m.npy", &mutate(&small_npy(), &ms), |p| read_matrix_npy(p).is_ok());
    }
}

#[test]
fn headers_claiming_huge_sizes_are_errors_not_allocations() {
    let scratch = Scratch::new("parsers");
    // PLY: four billion vertices in a file of a few bytes.
    let ply = b"ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nproperty float x\nproperty float y\nproperty float z\nend_header\n\0\0\0\0";
    let p = scratch.join("huge.ply");
    std::fs::write(&p, ply).unwrap();
    assert!(Template::load(&p).is_err());
    // npy: a [10^9, 384] header over 24 bytes of data.
    let mut npy = small_npy();
    let text = String::from_utf8_lossy(&npy).into_owned();
    let start = text.find("'shape': (").unwrap() + "'shape': (".len();
    let end = start + text[start..].find(')').unwrap();
    let header = format!("{}{}{}", &text[..start], "1000000000, 384", &text[end..]);
    npy = header.into_bytes();
    let p = scratch.join("huge.npy");
    std::fs::write(&p, &npy).unwrap();
    assert!(read_matrix_npy(&p).is_err());
    // WAV: a data chunk that claims 4 GB.
    let mut wav = small_wav();
    let data = wav.windows(4).position(|w| w == b"data").unwrap();
    wav[data + 4..data + 8].copy_from_slice(&u32::MAX.to_le_bytes());
    let p = scratch.join("huge.wav");
    std::fs::write(&p, &wav).unwrap();
    if let Ok(clip) = AudioClip::load(&p) {
        assert!(
            clip.samples().len() < 10_000_000,
            "read {} samples from a few KB",
            clip.samples().len()
        );
    }
    // glTF: an accessor that claims a billion vertices, and a buffer view past its buffer.
    let glb = small_glb("seed-huge.glb");
    let json_len = u32::from_le_bytes(glb[12..16].try_into().unwrap()) as usize;
    let text = String::from_utf8_lossy(&glb[20..20 + json_len]).into_owned();
    for (from, to) in [
        ("\"count\":4,", "\"count\":1000000000,"),
        ("\"byteLength\":48", "\"byteLength\":4800000"),
    ] {
        assert!(text.contains(from), "{from} in {text}");
        let mut json = text.replacen(from, to, 1).into_bytes();
        while json.len() % 4 != 0 {
            json.push(b' ');
        }
        let bin = &glb[20 + json_len..];
        let mut edited = Vec::new();
        edited.extend_from_slice(b"glTF");
        edited.extend_from_slice(&2u32.to_le_bytes());
        edited.extend_from_slice(&((12 + 8 + json.len() + bin.len()) as u32).to_le_bytes());
        edited.extend_from_slice(&(json.len() as u32).to_le_bytes());
        edited.extend_from_slice(b"JSON");
        edited.extend_from_slice(&json);
        edited.extend_from_slice(bin);
        let p = scratch.join("huge.glb");
        std::fs::write(&p, &edited).unwrap();
        let e = Rig::load(&p).unwrap_err().to_string();
        assert!(e.contains("huge.glb"), "{to}: {e}");
    }
    // glTF: a POSITION accessor index past the accessors (gltf-json's own validation indexes it
    // unchecked; found by the property test above).
    let bad = text.replacen("\"POSITION\":0", "\"POSITION\":999", 1);
    assert_ne!(bad, text);
    let p = scratch.join("bad-index.gltf");
    std::fs::write(&p, &bad).unwrap();
    let e = Rig::load(&p).unwrap_err().to_string();
    assert!(e.contains("bad-index.gltf"), "{e}");
    // safetensors: a header length of 2^63.
    let mut st = std::fs::read(root().join("tests/data/gdpnet/voca_io.safetensors")).unwrap();
    st[..8].copy_from_slice(&(1u64 << 63).to_le_bytes());
    let p = scratch.join("huge.safetensors");
    std::fs::write(&p, &st).unwrap();
    assert!(Weights::open(&p).is_err());
}

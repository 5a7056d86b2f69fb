//! The streaming path (`gdp_core::stream`): the same frames whatever the chunking, as many frames
//! as the offline path, bounded memory, and — for the shipped streaming model, trained on streamed
//! features — the same animation as `gdp animate` with that model.

#![allow(clippy::unwrap_used)]

use std::path::PathBuf;

use gdp_core::features::{FrontEnd, WhisperEncoder};
use gdp_core::rig::{BlendshapeSolver, SolverConfig};
use gdp_core::stream::{StreamConfig, StreamFrame, StreamFrontEnd, Streamer, StreamingWhisper};
use gdp_core::{AudioClip, GdpNet, Rig, Template};

fn checkout() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

const STREAM_MODEL: &str = "assets/models/gdpnet-stream.safetensors";
const DEFAULT_MODEL: &str = "assets/models/gdpnet-default.safetensors";

/// A stream of `model` (relative to the checkout) with the shipped face's rig.
fn streamer_of(model: &str, config: StreamConfig) -> Streamer {
    let net = GdpNet::load(checkout().join(model)).unwrap();
    let whisper =
        WhisperEncoder::load(checkout().join("assets/models/whisper-tiny.en-encoder.safetensors"))
            .unwrap();
    let template = Template::load(checkout().join("assets/face/mediapipe_face.obj")).unwrap();
    let rig = Rig::load(checkout().join("assets/face/mediapipe_face.glb"))
        .unwrap()
        .in_millimetres();
    let solver = BlendshapeSolver::new(&rig, SolverConfig::default()).unwrap();
    let style = net.style("0").unwrap();
    Streamer::new(
        net,
        StreamFrontEnd::Whisper(std::sync::Arc::new(whisper)),
        template,
        style,
        Some(solver),
        config,
    )
    .unwrap()
}

fn streamer(config: StreamConfig) -> Streamer {
    streamer_of(STREAM_MODEL, config)
}

/// The window the shipped streaming model was trained on (its front-end's name says it).
fn stream_model_window() -> StreamConfig {
    let net = GdpNet::load(checkout().join(STREAM_MODEL)).unwrap();
    StreamingWhisper::config_from_name(&net.config().front_end)
        .expect("the streaming model reads streamed features")
}

fn run(samples: &[f32], chunk: usize, config: StreamConfig) -> (Vec<StreamFrame>, usize) {
    run_with(streamer(config), samples, chunk)
}

fn run_with(mut s: Streamer, samples: &[f32], chunk: usize) -> (Vec<StreamFrame>, usize) {
    let mut frames = Vec::new();
    let mut most_buffered = 0;
    for c in samples.chunks(chunk) {
        frames.extend(s.push(c).unwrap());
        most_buffered = most_buffered.max(s.buffered_samples());
    }
    frames.extend(s.finish().unwrap());
    (frames, most_buffered)
}

fn largest_difference(a: &[StreamFrame], b: &[StreamFrame]) -> f32 {
    a.iter()
        .zip(b)
        .flat_map(|(x, y)| {
            assert_eq!(x.index, y.index);
            x.vertices
                .iter()
                .flatten()
                .zip(y.vertices.iter().flatten())
                .map(|(p, q)| (p - q).abs())
                .chain(x.weights.iter().zip(&y.weights).map(|(p, q)| (p - q).abs()))
        })
        .fold(0.0, f32::max)
}

#[test]
fn chunking_does_not_change_the_frames_and_memory_stays_bounded() {
    let clip = AudioClip::load(checkout().join("tests/data/speech/espeak_fox_16k.wav")).unwrap();
    let samples = clip.samples();
    let config = stream_model_window();
    let (reference, _) = run(samples, 48_000, config);
    let offline_frames = ((samples.len() / 160).div_ceil(2) as f64 * 60.0 / 50.0).round() as usize;
    assert_eq!(
        reference.len(),
        offline_frames,
        "as many frames as `gdp animate`"
    );
    assert!(reference
        .iter()
        .enumerate()
        .all(|(i, f)| f.index == i && f.weights.len() == 19));
    let window = (config.context_frames + config.hop_frames + config.right_frames) * 320;
    for chunk in [1usize, 17, 1_000, 7_919] {
        let (frames, most_buffered) = run(samples, chunk, config);
        assert_eq!(frames.len(), reference.len(), "chunks of {chunk}");
        let diff = largest_difference(&frames, &reference);
        assert!(
            diff <= 1e-5,
            "chunks of {chunk} samples: frames differ by up to {diff}"
        );
        assert!(
            most_buffered <= window + chunk,
            "chunks of {chunk}: {most_buffered} samples held, the window is {window}"
        );
        eprintln!("chunks of {chunk} samples: largest difference from 3 s chunks {diff:e}; at most {most_buffered} samples held");
    }
}

#[test]
fn the_streaming_model_streams_what_it_animates_offline() {
    let clip = AudioClip::load(checkout().join("tests/data/speech/espeak_fox_16k.wav")).unwrap();
    let net = GdpNet::load(checkout().join(STREAM_MODEL)).unwrap();
    let config = stream_model_window();
    let whisper =
        WhisperEncoder::load(checkout().join("assets/models/whisper-tiny.en-encoder.safetensors"))
            .unwrap();
    let front_end = StreamingWhisper::new(whisper, config);
    let template = Template::load(checkout().join("assets/face/mediapipe_face.obj")).unwrap();
    let offline = net
        .animate_template(
            &front_end.features(&clip).unwrap(),
            &net.style("0").unwrap(),
            &template,
        )
        .unwrap();
    let (frames, _) = run(clip.samples(), 4_000, config);
    assert_eq!(frames.len(), offline.num_frames());
    let mut largest = 0.0f32;
    for (f, o) in frames.iter().zip(offline.frames.outer_iter()) {
        for (p, q) in f.vertices.iter().zip(o.outer_iter()) {
            largest = (0..3).map(|c| (p[c] - q[c]).abs()).fold(largest, f32::max);
        }
    }
    eprintln!("streaming model, stream vs offline on the fox clip: largest coordinate difference {largest:e} mm");
    assert!(largest < 1e-3, "{largest} mm");
}

#[test]
fn a_streaming_model_streams_only_with_the_window_it_was_trained_on() {
    let model = checkout().join(STREAM_MODEL);
    let load = |config| {
        Streamer::load(
            &model,
            &checkout().join("assets/models/whisper-tiny.en-encoder.safetensors"),
            &checkout().join("assets/face/mediapipe_face.obj"),
            None,
            "0",
            config,
        )
    };
    let trained = stream_model_window();
    assert_eq!(load(None).unwrap().config(), trained);
    assert_eq!(load(Some(trained)).unwrap().config(), trained);
    let other = StreamConfig {
        hop_frames: trained.hop_frames + 1,
        ..trained
    };
    let err = load(Some(other))
        .err()
        .expect("a different window is refused")
        .to_string();
    assert!(
        err.contains("gdpnet-stream.safetensors") && err.contains("cannot stream"),
        "{err}"
    );
}

/// Not a test: the measurement behind `StreamConfig::DEFAULT` (run with `--ignored --nocapture`).
#[test]
#[ignore]
fn measure_stream_windows() {
    let clip = AudioClip::load(
        std::env::var("GDP_STREAM_CLIP")
            .map(PathBuf::from)
            .unwrap_or_else(|_| checkout().join("tests/data/speech/espeak_fox_16k.wav")),
    )
    .unwrap();
    let net = GdpNet::load(checkout().join(DEFAULT_MODEL)).unwrap();
    let whisper =
        WhisperEncoder::load(checkout().join("assets/models/whisper-tiny.en-encoder.safetensors"))
            .unwrap();
    let template = Template::load(checkout().join("assets/face/mediapipe_face.obj")).unwrap();
    let offline = net
        .animate_template(
            &whisper.features(&clip).unwrap(),
            &net.style("0").unwrap(),
            &template,
        )
        .unwrap();
    for (context, hop, right) in [
        (50, 3, 0),
        (75, 3, 0),
        (50, 2, 1),
        (75, 2, 1),
        (50, 5, 5),
        (50, 10, 25),
    ] {
        let config = StreamConfig {
            context_frames: context,
            hop_frames: hop,
            right_frames: right,
        };
        let started = std::time::Instant::now();
        let (frames, _) = run_with(streamer_of(DEFAULT_MODEL, config), clip.samples(), 4_000);
        let secs = started.elapsed().as_secs_f64();
        let (mut sum, mut n) = (0.0f64, 0usize);
        for (f, o) in frames.iter().zip(offline.frames.outer_iter()) {
            for (p, q) in f.vertices.iter().zip(o.outer_iter()) {
                sum += (((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2))
                    as f64)
                    .sqrt();
                n += 1;
            }
        }
        eprintln!(
            "context {context} hop {hop} right {right}: look-ahead {:.0} ms, mean vertex distance from offline {:.4} mm, {:.2} s compute",
            config.lookahead_secs(net.config().future_frames(), 60.0) * 1e3,
            sum / n as f64,
            secs
        );
    }
}

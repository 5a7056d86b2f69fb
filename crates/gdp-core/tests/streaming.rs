//! The streaming path (`gdp_core::stream`): the same frames whatever the chunking, as many frames
//! as the offline path, bounded memory, and the window rules of the shipped streaming encoder and
//! of any encoder fine-tuned to stream. The trainer's twin of the stream is checked against it in
//! `training/tests/test_stream_encoder.py`, and how close the stream comes to `gdp animate` on real
//! speech in `training/tests/test_stream_vs_offline.py`.

#![allow(clippy::unwrap_used)]

use std::path::PathBuf;

use gdp_core::features::{FrontEnd, WhisperEncoder};
use gdp_core::rig::{BlendshapeSolver, SolverConfig};
use gdp_core::stream::{StreamConfig, StreamFrame, StreamFrontEnd, Streamer};
use gdp_core::{AudioClip, GdpNet, Rig, Template};

fn checkout() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

const DEFAULT_MODEL: &str = "assets/models/gdpnet-default.safetensors";
const WHISPER: &str = "assets/models/whisper-tiny.en-encoder.safetensors";

/// A stream of the default model through `whisper` (both relative to the checkout) with the
/// shipped face's rig.
fn streamer_of(whisper: &str, config: StreamConfig) -> Streamer {
    let net = GdpNet::load(checkout().join(DEFAULT_MODEL)).unwrap();
    let whisper = WhisperEncoder::load(checkout().join(whisper)).unwrap();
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

const STREAM_WHISPER: &str = "assets/models/whisper-tiny.en-stream-encoder.safetensors";

fn streamer(config: StreamConfig) -> Streamer {
    streamer_of(STREAM_WHISPER, config)
}

/// A copy of Whisper's weights at `path` whose metadata says they were fine-tuned to stream with
/// `window` (what `gdp_train.stream_encoder.train` writes beside its weights).
fn tuned_copy(path: &std::path::Path, window: StreamConfig) {
    use safetensors::SafeTensors;
    let bytes = std::fs::read(checkout().join(WHISPER)).unwrap();
    let (_, header) = SafeTensors::read_metadata(&bytes).unwrap();
    let mut metadata = header.metadata().clone().unwrap_or_default();
    metadata.insert("stream_window".into(), window.name());
    let tensors = SafeTensors::deserialize(&bytes).unwrap().tensors();
    std::fs::write(
        path,
        safetensors::serialize(tensors, Some(metadata)).unwrap(),
    )
    .unwrap();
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

gdp_core::kernel_path_test! {
    fn chunking_does_not_change_the_frames_and_memory_stays_bounded() {
        let clip = AudioClip::load(checkout().join("tests/data/speech/espeak_fox_16k.wav")).unwrap();
        let samples = clip.samples();
        let config = StreamConfig::DEFAULT;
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
        // One pass's audio and the next hop (the last pass is kept for the stream's end).
        let window = (config.window_frames() + config.hop_frames) * 320;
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
            // Within one kernel path the passes are the same products whatever the chunking: 0
            // measured on every path.
            eprintln!("measured: chunks of {chunk} samples: largest difference from 3 s chunks {diff:e}; at most {most_buffered} samples held");
        }
    }
}

gdp_core::kernel_path_test! {
    fn the_stream_s_threads_do_not_change_its_frames() {
        let clip = AudioClip::load(checkout().join("tests/data/speech/espeak_fox_16k.wav")).unwrap();
        let config = StreamConfig::DEFAULT;
        let one = streamer(config);
        assert_eq!(one.threads(), gdp_core::stream::DEFAULT_THREADS);
        let two = streamer(config).with_threads(2).unwrap();
        assert_eq!(two.threads(), 2);
        let (a, _) = run_with(one, clip.samples(), 1_600);
        let (b, _) = run_with(two, clip.samples(), 1_600);
        assert_eq!(a.len(), b.len());
        let diff = largest_difference(&a, &b);
        // The panels' column splits and the `gemm` crate's row blocks sum each output in the same
        // order on 1 and 2 threads: 0 measured on every path.
        eprintln!("measured: 1 and 2 threads differ by up to {diff:e}");
        assert!(diff <= 1e-5, "1 and 2 threads differ by up to {diff}");
    }
}

#[test]
fn an_encoder_tuned_for_a_window_streams_only_with_it() {
    let scratch = gdp_core::testing::Scratch::new("tuned");
    let tuned_path = scratch.join("tuned.safetensors");
    let tuned = StreamConfig {
        context_frames: 25,
        ..StreamConfig::DEFAULT
    };
    tuned_copy(&tuned_path, tuned);
    let load = |whisper: Option<&std::path::Path>, config| {
        Streamer::load(
            &checkout().join(DEFAULT_MODEL),
            whisper,
            &checkout().join("assets/face/mediapipe_face.obj"),
            None,
            "0",
            config,
        )
    };
    // The shipped streaming encoder (the default) was tuned for the default window.
    let shipped = load(None, None).unwrap();
    assert_eq!(shipped.config(), StreamConfig::DEFAULT);
    assert!(
        shipped.lookahead_ms() <= 200.0,
        "look-ahead {} ms",
        shipped.lookahead_ms()
    );
    assert!(load(None, Some(tuned)).is_err());
    // Whisper's own weights: any window, and with none named, the default one.
    let own = checkout().join(WHISPER);
    assert_eq!(
        load(Some(&own), None).unwrap().config(),
        StreamConfig::DEFAULT
    );
    assert_eq!(load(Some(&own), Some(tuned)).unwrap().config(), tuned);
    // A tuned encoder brings its window, and refuses another.
    assert_eq!(load(Some(&tuned_path), None).unwrap().config(), tuned);
    assert_eq!(
        load(Some(&tuned_path), Some(tuned)).unwrap().config(),
        tuned
    );
    let err = load(Some(&tuned_path), Some(StreamConfig::DEFAULT))
        .err()
        .expect("a different window is refused")
        .to_string();
    assert!(
        err.contains("gdp-tuned-") && err.contains("cannot stream"),
        "{err}"
    );
}

/// Not a test: the measurement behind `StreamConfig::DEFAULT` (run with `--ignored --nocapture`;
/// `GDP_STREAM_CLIP` picks the clip, `GDP_STREAM_WHISPER` the encoder, Whisper's own by default).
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
    let whisper = WhisperEncoder::load(checkout().join(WHISPER)).unwrap();
    let template = Template::load(checkout().join("assets/face/mediapipe_face.obj")).unwrap();
    let offline = net
        .animate_template(
            &whisper.features(&clip).unwrap(),
            &net.style("0").unwrap(),
            &template,
        )
        .unwrap();
    for (context, hop, right) in [
        (25, 2, 1),
        (50, 2, 1),
        (100, 2, 1),
        (50, 3, 0),
        (50, 1, 2),
        (50, 5, 5),
    ] {
        let config = StreamConfig {
            context_frames: context,
            hop_frames: hop,
            right_frames: right,
        };
        let started = std::time::Instant::now();
        let whisper = std::env::var("GDP_STREAM_WHISPER").unwrap_or_else(|_| WHISPER.to_string());
        let (frames, _) = run_with(streamer_of(&whisper, config), clip.samples(), 4_000);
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

/// How far a stream's pass may be from its window encoded whole, relative to the features' largest
/// magnitude. Largest measured on the fox clip, both configs: 1.52e-5 on the avx512 path (1.7e-4
/// absolute; the AMD Zen 5 this failed on at 1e-4 absolute), 0 on gemm, avx2-f32 and avx2-f16
/// (passes and windows both take the same kernel there). Not measured on amx.
const RELATIVE_BOUND: f32 = 5e-5;

gdp_core::kernel_path_test! {
    fn every_pass_is_its_window_encoded_from_scratch() {
        // Passes reuse the mel frames and stem rows of the pass before and compute the last block only
        // from the first row asked for: each must still be that window's mel, normalised to the
        // running peak, encoded whole (the rows from there on). A reused row off by one frame would be
        // far off.
        use gdp_core::features::mel::whisper_normalise;
        use gdp_core::stream::PassStream;
        let clip = AudioClip::load(checkout().join("tests/data/speech/espeak_fox_16k.wav")).unwrap();
        let whisper = std::sync::Arc::new(WhisperEncoder::load(checkout().join(WHISPER)).unwrap());
        for config in [
            StreamConfig::DEFAULT,
            StreamConfig::from_secs(0.5, 0.04, 0.02).unwrap(),
        ] {
            let mut passes = PassStream::new(StreamFrontEnd::Whisper(whisper.clone()), config);
            let mut peak = f32::NEG_INFINITY;
            let mut checked = 0;
            let mut worst = 0.0f32;
            let mut check = |pass: gdp_core::stream::EncoderPass| {
                let segment =
                    &clip.samples()[pass.start * 320..(pass.end * 320).min(clip.samples().len())];
                let mut mel = whisper.log10_mel(segment);
                peak = mel.fold(peak, |a, &b| a.max(b));
                whisper_normalise(&mut mel, peak);
                let want = whisper.encode_mel(mel.view()).unwrap();
                let want = want.slice(ndarray::s![pass.first_row - pass.start.., ..]);
                assert_eq!(
                    pass.rows.dim(),
                    want.dim(),
                    "pass {}..{}",
                    pass.start,
                    pass.end
                );
                // Relative to the features' scale (they reach ±11): a pass and its window encoded
                // whole are the same products only where both take the same kernel; on the AVX-512
                // paths a pass's 32 rows or fewer take the panels and a whole window the `gemm`
                // crate, so they differ by rounding (see RELATIVE_BOUND). A row reused off by one
                // frame is off by the features' own size.
                let scale = want.fold(0.0f32, |a, &b| a.max(b.abs()));
                let err = (&pass.rows - &want)
                    .mapv(f32::abs)
                    .fold(0.0f32, |a, &b| a.max(b))
                    / scale;
                worst = worst.max(err);
                assert!(
                    err < RELATIVE_BOUND,
                    "pass {}..{} from {}: off by {err:e} of the features' largest magnitude",
                    pass.start,
                    pass.end,
                    pass.first_row
                );
                checked += 1;
            };
            for (k, chunk) in clip.samples().chunks(1_234).enumerate() {
                passes.push(chunk).unwrap();
                // Rows from a few frames before the pass's end, as a stream's frames read them.
                while let Some(pass) = passes
                    .next_pass((k * 1_234 / 320).saturating_sub(30))
                    .unwrap()
                {
                    check(pass);
                }
            }
            passes.finish().unwrap();
            check(passes.last_pass(0).unwrap());
            assert!(checked > 50, "{checked} passes");
            eprintln!(
                "measured: {}: {checked} passes, largest difference {worst:e} of the features' scale",
                config.name()
            );
        }
    }
}

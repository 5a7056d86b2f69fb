//! The Rust Whisper front-end against the reference: log-mel as openai-whisper computes it and the
//! encoder as PyPI ctranslate2 runs it (tests/data/whisper, written by `python -m gdp_train.whisper_golden`).

#![allow(clippy::unwrap_used)]

use std::path::PathBuf;

use gdp_core::features::whisper::EncoderWindow;
use gdp_core::features::{FrontEnd, WhisperEncoder};
use gdp_core::nn::KernelPath;
use gdp_core::testing::not_run;
use gdp_core::{AudioClip, Weights};
use ndarray::{s, Array2, ArrayView2};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The encoder with f32 products: what ctranslate2 computes (the bf16 tiles are checked apart).
fn encoder() -> WhisperEncoder {
    encoder_as_loaded().in_f32()
}

/// As `WhisperEncoder::load` gives it: bf16 products on AMX tiles where the CPU has them.
fn encoder_as_loaded() -> WhisperEncoder {
    WhisperEncoder::load(root().join("assets/models/whisper-tiny.en-encoder.safetensors")).unwrap()
}

/// Whisper's own 30 s context, in chunks overlapping by 5 s: the reference encodes the 5.1 s clip whole.
fn encoder_30s() -> WhisperEncoder {
    encoder().with_window(EncoderWindow::from_secs(30.0, 5.0).unwrap())
}

fn golden() -> (Array2<f32>, Array2<f32>) {
    let g = Weights::open(root().join("tests/data/whisper/espeak_fox_golden.safetensors")).unwrap();
    let [bands, frames] = g.shape("mel").unwrap()[..] else {
        panic!()
    };
    let mel = g
        .matrix("mel", bands, frames)
        .unwrap()
        .reversed_axes()
        .as_standard_layout()
        .into_owned();
    let [t, d] = g.shape("features").unwrap()[..] else {
        panic!()
    };
    (mel, g.matrix("features", t, d).unwrap())
}

/// The largest absolute difference between two arrays of the same shape.
fn max_abs_error<D: ndarray::Dimension>(
    a: ndarray::ArrayView<f32, D>,
    b: ndarray::ArrayView<f32, D>,
) -> f32 {
    assert_eq!(a.shape(), b.shape());
    ndarray::Zip::from(&a)
        .and(&b)
        .fold(0.0f32, |m, &x, &y| m.max((x - y).abs()))
}

/// The smallest per-frame cosine similarity between two `[T, D]` matrices.
fn min_cosine(a: ArrayView2<f32>, b: ArrayView2<f32>) -> f32 {
    assert_eq!(a.dim(), b.dim());
    a.outer_iter()
        .zip(b.outer_iter())
        .map(|(x, y)| x.dot(&y) / (x.dot(&x).sqrt() * y.dot(&y).sqrt()))
        .fold(1.0, f32::min)
}

#[test]
fn log_mel_matches_whisper() {
    let clip = AudioClip::load(root().join("tests/data/speech/espeak_fox_16k.wav")).unwrap();
    let (mel_ref, _) = golden();
    let mel = encoder().log_mel(&clip);
    assert_eq!(mel.dim(), mel_ref.dim());
    let err = max_abs_error(mel.view(), mel_ref.view());
    eprintln!("log-mel max abs error {err:.2e}");
    assert!(err < 2e-4, "log-mel max abs error {err}");
}

gdp_core::kernel_path_test! {
    fn encoder_matches_ctranslate2() {
        let (mel_ref, feats_ref) = golden();
        let enc = encoder();
        let feats = enc.encode_mel(mel_ref.view()).unwrap();
        let cos = min_cosine(feats.view(), feats_ref.view());
        let scale = feats_ref.fold(0.0f32, |a, &b| a.max(b.abs()));
        let err = max_abs_error(feats.view(), feats_ref.view()) / scale;
        eprintln!("measured: encoder vs ctranslate2 on the same mel: min per-frame cosine {cos:.6}, max abs error {err:.2e} of the features' largest magnitude {scale}");
        assert!(cos >= 0.9999, "min per-frame cosine {cos}");
        // Relative to the features' largest magnitude (±11): the two sum in different orders.
        // Largest measured: 2.95e-6 on the gemm, avx2-f32, avx2-f16 and avx512 paths (AMD Zen 5;
        // the 30 s window's products are too tall for the panels, so all take `gemm`); 1.2e-5
        // (1.3e-4 absolute) on the AVX2 Zen 3 and the AMX Xeon before the paths were split.
        assert!(
            err < 1e-4,
            "encoder max abs error {err} of the features' scale against ctranslate2"
        );
    }
}

#[test]
fn bf16_tiles_stay_close_to_ctranslate2() {
    if let Some(lacking) = KernelPath::Amx.missing() {
        return not_run("bf16 tiles against ctranslate2", lacking);
    }
    let enc = encoder_as_loaded();
    if !enc.uses_bf16_tiles() {
        let path = gdp_core::nn::kernel_path::selected();
        return not_run(
            "bf16 tiles against ctranslate2",
            &format!("the process's kernel path is {path}, not amx"),
        );
    }
    let (mel_ref, feats_ref) = golden();
    let feats = enc.encode_mel(mel_ref.view()).unwrap();
    let cos = min_cosine(feats.view(), feats_ref.view());
    let mean = (&feats - &feats_ref).mapv(f32::abs).mean().unwrap();
    eprintln!(
        "bf16 tiles vs ctranslate2 (f32): min per-frame cosine {cos:.6}, mean abs error {mean:.2e}"
    );
    // Measured: cosine 0.9992, mean error 4.8e-3 on features whose mean magnitude is 0.8.
    assert!(
        cos >= 0.998 && mean < 0.01,
        "cosine {cos}, mean abs error {mean}"
    );
}

gdp_core::kernel_path_test! {
    fn whole_front_end_from_the_wav_matches_the_reference() {
        let clip = AudioClip::load(root().join("tests/data/speech/espeak_fox_16k.wav")).unwrap();
        let (_, feats_ref) = golden();
        let feats = encoder_30s().features(&clip).unwrap();
        assert_eq!(feats.fps, 50.0);
        let cos = min_cosine(feats.frames.view(), feats_ref.view());
        eprintln!("WAV → features vs reference: min per-frame cosine {cos:.6}");
        assert!(cos >= 0.999, "min per-frame cosine {cos}");
    }
}

/// Checks `feats` (a long clip's features, `starts` / `length` its windows) against the windows'
/// own encodings: inside a window's own span (no overlap) the features are that window's; across
/// the first seam, the linear cross-fade of the two. Returns the largest differences (own spans,
/// fades).
fn check_windows(
    enc: &WhisperEncoder,
    mel: ndarray::ArrayView2<f32>,
    feats: ndarray::ArrayView2<f32>,
    starts: &[usize],
    length: usize,
) -> (f32, f32) {
    let t_mel = mel.nrows();
    let windows: Vec<_> = starts
        .iter()
        .map(|&s| {
            enc.encode_mel(mel.slice(s![s..(s + length).min(t_mel), ..]))
                .unwrap()
        })
        .collect();
    let (mut largest, mut largest_in_fades) = (0.0f32, 0.0f32);
    for (k, &start) in starts.iter().enumerate() {
        // The encoder frames no neighbour reaches: from the previous window's end to the next's start.
        let own_from = if k > 0 {
            (starts[k - 1] + length) / 2
        } else {
            0
        };
        let own_to = starts.get(k + 1).map_or(feats.nrows(), |&n| n / 2);
        assert!(own_from < own_to, "window {k} has no span of its own");
        for j in [own_from, (own_from + own_to) / 2, own_to - 1] {
            let err = max_abs_error(feats.row(j), windows[k].row(j - start / 2));
            largest = largest.max(err);
        }
    }
    let (from, to) = (starts[1] / 2, length / 2);
    let fade = (to - from) as f32;
    for j in [from, (from + to) / 2, to - 1] {
        let w = (j - from) as f32 / fade + 0.5 / fade;
        let want = &windows[0].row(j) * (1.0 - w) + &windows[1].row(j - from) * w;
        largest_in_fades = largest_in_fades.max(max_abs_error(feats.row(j), want.view()));
    }
    (largest, largest_in_fades)
}

gdp_core::kernel_path_test! {
    fn long_clips_are_chunked_and_match_per_chunk_features_away_from_the_seams() {
        let clip = AudioClip::load(root().join("tests/data/speech/espeak_fox_16k.wav")).unwrap();
        // 13 copies of a 5.1 s clip: 66 s, three windows of up to 30 s. (Equal loudness, so the
        // log-mel's clip-wide "max − 8" floor is the same for the whole clip and for one window
        // cut from it.)
        let samples: Vec<f32> = (0..13)
            .flat_map(|_| clip.samples().iter().copied())
            .collect();
        let long = AudioClip::from_samples(samples, 16_000, "long").unwrap();
        let enc = encoder_30s();
        let feats = enc.features(&long).unwrap();
        let mel = enc.log_mel(&long);
        assert_eq!(feats.num_frames(), mel.nrows().div_ceil(2));
        let window = EncoderWindow::from_secs(30.0, 5.0).unwrap();
        let (starts, length) = (window.starts(mel.nrows()), window.length(mel.nrows()));
        assert_eq!(starts.len(), 3, "{starts:?}");
        // The middle window as a clip of its own (its own log-mel, its own reflection padding)
        // matches the long clip's features away from the seams.
        let (first, last) = (starts[1], starts[1] + length);
        let own = enc
            .features(&long.slice_secs(first as f64 / 100.0, last as f64 / 100.0).unwrap())
            .unwrap();
        let (a, b) = ((starts[0] + length) / 2 + 25, starts[2] / 2);
        let cos = min_cosine(
            feats.frames.slice(s![a..b, ..]),
            own.frames.slice(s![a - first / 2..b - first / 2, ..]),
        );
        eprintln!("long clip vs its own middle window away from the seams: min cosine {cos:.6}");
        assert!(cos >= 0.999, "{cos}");
        let (largest, largest_in_fades) =
            check_windows(&enc, mel.view(), feats.frames.view(), &starts, length);
        // Largest measured: 9.5e-7 (long clips), 4.8e-7 (6 s windows), on every path.
        eprintln!("measured: largest difference in the cross-fades {largest_in_fades:e} (bound 1e-4)");
        assert!(largest_in_fades < 1e-4, "cross-fade off by {largest_in_fades}");
        assert!(largest < 1e-5, "{largest} from a window's own encoding");
    }
}

gdp_core::kernel_path_test! {
    fn default_window_cuts_clips_into_even_windows_cross_faded() {
        let clip = AudioClip::load(root().join("tests/data/speech/espeak_fox_16k.wav")).unwrap();
        // 12.0 s: three windows of 4.68 s at 0, 3.66 and 7.32 s (spread evenly, 1 s overlaps).
        let samples: Vec<f32> = (0..3)
            .flat_map(|_| clip.samples().iter().copied())
            .take(12 * 16_000)
            .collect();
        let long = AudioClip::from_samples(samples, 16_000, "long").unwrap();
        let enc = encoder();
        assert_eq!(enc.window(), EncoderWindow::DEFAULT);
        let mel = enc.log_mel(&long);
        let (starts, length) = (
            EncoderWindow::DEFAULT.starts(mel.nrows()),
            EncoderWindow::DEFAULT.length(mel.nrows()),
        );
        assert_eq!((starts.clone(), length), (vec![0, 366, 732], 468), "{} mel frames", mel.nrows());
        let feats = enc.features(&long).unwrap();
        let (largest, largest_in_fades) =
            check_windows(&enc, mel.view(), feats.frames.view(), &starts, length);
        eprintln!("measured: largest difference in the cross-fades {largest_in_fades:e} (bound 1e-4)");
        eprintln!("measured: largest difference {largest:e} (bound 1e-5)");
        assert!(largest_in_fades < 1e-4, "cross-fade off by {largest_in_fades}");
        assert!(largest < 1e-5, "{largest} from a window's own encoding");
    }
}

gdp_core::kernel_path_test! {
    fn a_pass_computed_from_a_row_on_is_that_rows_on_of_the_whole_pass() {
        let mut largest = 0.0f32;
        // A stream's pass (1.06 s of mel) as the stream encodes it: the last block only for the rows
        // its frames read. Every kernel path (f32 panels, bf16 tiles) must give those rows unchanged.
        let clip = AudioClip::load(root().join("tests/data/speech/espeak_fox_16k.wav")).unwrap();
        for enc in [encoder(), encoder_as_loaded()] {
            let mel = enc.log_mel(&clip);
            let pass = mel.slice(s![100..206, ..]);
            let whole = enc.encode_mel(pass).unwrap();
            assert_eq!(whole.nrows(), 53);
            for first in [0usize, 1, 36, 52, 60] {
                let part = enc.encode_mel_from(pass, first).unwrap();
                let kept = first.min(52);
                assert_eq!(part.nrows(), 53 - kept, "from row {first}");
                let err = max_abs_error(part.view(), whole.slice(s![kept.., ..]));
                largest = largest.max(err);
                // Largest measured: 3.2e-6 (gemm, avx512), 1.8e-6 (avx2-f32, avx2-f16).
                assert!(err < 1e-5, "from row {first}: off by {err}");
            }
        }
        eprintln!("measured: largest difference {largest:e} (bound 1e-5)");
    }
}

gdp_core::kernel_path_test! {
    fn stem_rows_from_part_of_the_mel_are_the_whole_stems_rows() {
        let mut largest = 0.0f32;
        let clip = AudioClip::load(root().join("tests/data/speech/espeak_fox_16k.wav")).unwrap();
        let enc = encoder();
        let mel = enc.log_mel(&clip);
        for len in [106usize, 105, 9] {
            let pass = mel.slice(s![40..40 + len, ..]);
            let n = len.div_ceil(2);
            let whole = enc.stem(pass, 0..n).unwrap();
            for (a, b) in [(0, 1), (0, 2), (1, 3), (2, n), (n - 5, n), (n - 1, n)] {
                let part = enc.stem(pass, a..b).unwrap();
                let err = max_abs_error(part.view(), whole.slice(s![a..b, ..]));
                largest = largest.max(err);
                // Largest measured: 5.7e-6 (avx512), 0 on the other paths.
                assert!(err < 1e-5, "{len} mel frames, rows {a}..{b}: off by {err}");
            }
        }
        assert!(
            enc.stem(mel.slice(s![0..10, ..]), 3..6).is_err(),
            "past the stem's 5 rows"
        );
        assert!(enc.stem(mel.slice(s![0..10, ..]), 2..2).is_err(), "no rows");
        eprintln!("measured: largest difference {largest:e} (bound 1e-5)");
    }
}

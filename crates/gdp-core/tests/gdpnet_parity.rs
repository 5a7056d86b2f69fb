//! GdpNet forward against PyTorch golden files (tests/data/gdpnet, written by
//! `python -m gdp_train.golden`), for every ablation variant; and the loader's errors on bad files.

#![allow(clippy::unwrap_used)]

use std::collections::HashMap;
use std::path::PathBuf;

use gdp_core::testing::Scratch;
use gdp_core::{GdpNet, Style, Weights};
use ndarray::{Array2, Array3};

fn data_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/data/gdpnet")
}

gdp_core::kernel_path_test! {
    fn every_variant_matches_pytorch_within_1e_4() {
        let mut largest = 0.0f32;
        for variant in ["voca", "dense", "attention", "gdpnet"] {
            let net = GdpNet::load(data_dir().join(format!("{variant}.safetensors"))).unwrap();
            let io = Weights::open(data_dir().join(format!("{variant}_io.safetensors"))).unwrap();
            let [b, w, d] = io.shape("windows").unwrap()[..] else {
                panic!("windows rank")
            };
            let windows: Array3<f32> = io.tensor3("windows", [b, w, d]).unwrap();
            let s = io.shape("style").unwrap()[0];
            let style = Style::blend(io.vector("style", s).unwrap().to_vec()).unwrap();
            let expected: Array2<f32> = io
                .matrix("expected", b, 3 * net.config().num_vertices)
                .unwrap();
            let got = net.forward_windows(windows.view(), &style).unwrap();
            let err = (&got - &expected)
                .mapv(f32::abs)
                .fold(0.0f32, |a, &v| a.max(v));
            largest = largest.max(err);
            // Largest measured: 9.7e-8 on gemm, avx2-f32, avx2-f16 and avx512 (Zen 5).
            assert!(err <= 1e-4, "{variant}: max abs error {err}");
            assert!(
                expected.iter().any(|v| v.abs() > 1e-2),
                "{variant}: golden output is trivially small"
            );
        }
        eprintln!("measured: largest difference {largest:e} (bound 1e-4)");
    }
}

#[test]
fn variant_switches_change_the_architecture() {
    let voca = GdpNet::load(data_dir().join("voca.safetensors")).unwrap();
    let full = GdpNet::load(data_dir().join("gdpnet.safetensors")).unwrap();
    assert!(!voca.config().dense && !voca.config().attention);
    assert!(full.config().dense && full.config().attention);
}

/// Rewrites a golden model with one tensor replaced (or the metadata dropped), into `out`.
fn rewrite(
    out: PathBuf,
    variant: &str,
    edit: impl Fn(&mut HashMap<String, (Vec<usize>, Vec<f32>)>),
    keep_metadata: bool,
) -> PathBuf {
    let src = Weights::open(data_dir().join(format!("{variant}.safetensors"))).unwrap();
    let mut tensors = HashMap::new();
    for name in src.names() {
        let shape = src.shape(&name).unwrap();
        tensors.insert(
            name.clone(),
            (
                shape.clone(),
                src.tensor(&name, &shape)
                    .unwrap()
                    .into_raw_vec_and_offset()
                    .0,
            ),
        );
    }
    edit(&mut tensors);
    let bytes: HashMap<String, (Vec<usize>, Vec<u8>)> = tensors
        .into_iter()
        .map(|(k, (shape, v))| (k, (shape, v.iter().flat_map(|x| x.to_le_bytes()).collect())))
        .collect();
    let views: Vec<(String, safetensors::tensor::TensorView)> = bytes
        .iter()
        .map(|(k, (shape, b))| {
            (
                k.clone(),
                safetensors::tensor::TensorView::new(safetensors::Dtype::F32, shape.clone(), b)
                    .unwrap(),
            )
        })
        .collect();
    let metadata = keep_metadata.then(|| src.metadata());
    std::fs::write(&out, safetensors::serialize(views, metadata).unwrap()).unwrap();
    out
}

#[test]
fn wrong_shapes_name_the_tensor() {
    let dir = Scratch::new("bad-weights");
    let p = rewrite(
        dir.join("wrong-shape.safetensors"),
        "gdpnet",
        |t| {
            t.insert(
                "decoder.layers.1.gate.squeeze.weight".into(),
                (vec![24, 50], vec![0.0; 24 * 50]),
            );
        },
        true,
    );
    let e = GdpNet::load(&p).unwrap_err().to_string();
    assert!(
        e.contains("decoder.layers.1.gate.squeeze.weight")
            && e.contains("[24, 50]")
            && e.contains("[25, 50]"),
        "{e}"
    );

    let p = rewrite(
        dir.join("missing.safetensors"),
        "voca",
        |t| {
            t.remove("output.bias");
        },
        true,
    );
    assert!(GdpNet::load(&p)
        .unwrap_err()
        .to_string()
        .contains("tensor `output.bias` is missing"));

    let p = rewrite(dir.join("no-metadata.safetensors"), "voca", |_| {}, false);
    assert!(GdpNet::load(&p)
        .unwrap_err()
        .to_string()
        .contains("not a GDPnet model"));
}

#[test]
fn truncated_and_corrupt_files_are_errors_not_panics() {
    let good = std::fs::read(data_dir().join("voca.safetensors")).unwrap();
    let dir = Scratch::new("bad-weights");
    for (name, bytes) in [
        ("truncated", good[..good.len() / 2].to_vec()),
        ("header-only", good[..16].to_vec()),
        ("empty", Vec::new()),
        ("garbage", b"this is not a safetensors file at all".to_vec()),
    ] {
        let p = dir.join(format!("{name}.safetensors"));
        std::fs::write(&p, bytes).unwrap();
        let e = GdpNet::load(&p).unwrap_err().to_string();
        assert!(
            e.contains(&p.display().to_string()) && e.contains("bad weights file"),
            "{name}: {e}"
        );
    }
    let folder = dir.join("folder.safetensors");
    std::fs::create_dir_all(&folder).unwrap();
    let e = GdpNet::load(&folder).unwrap_err().to_string();
    assert!(
        e.contains(&folder.display().to_string()) && e.contains("not a file"),
        "{e}"
    );
    let mut nan = good.clone();
    let n = nan.len();
    nan[n - 4..].copy_from_slice(&f32::NAN.to_le_bytes());
    let p = dir.join("nan.safetensors");
    std::fs::write(&p, nan).unwrap();
    assert!(GdpNet::load(&p)
        .unwrap_err()
        .to_string()
        .contains("non-finite"));
}

#[test]
fn bad_styles_and_feature_dims_are_clear_errors() {
    let net = GdpNet::load(data_dir().join("gdpnet.safetensors")).unwrap();
    let e = net.style("nobody").unwrap_err().to_string();
    assert!(
        e.contains("unknown subject `nobody`; the model knows: F1, M1, F2"),
        "{e}"
    );
    let windows = Array3::<f32>::zeros((2, 16, 24));
    let e = net
        .forward_windows(windows.view(), &Style::one_hot(0, 2).unwrap())
        .unwrap_err()
        .to_string();
    assert!(e.contains("2 weights") && e.contains("3 subjects"), "{e}");
    let feats =
        gdp_core::SpeechFeatures::new(Array2::zeros((50, 29)), 50.0, "deepspeech.npy").unwrap();
    let e = net
        .animate(&feats, &net.style("F1").unwrap())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("deepspeech.npy") && e.contains("29 channels") && e.contains("trained on 24"),
        "{e}"
    );
}

gdp_core::kernel_path_test! {
    fn whole_clip_animation_equals_frame_by_frame_and_is_batch_independent() {
        let mut largest = 0.0f32;
        let net = GdpNet::load(data_dir().join("gdpnet.safetensors")).unwrap();
        let feats = gdp_core::SpeechFeatures::new(
            Array2::from_shape_fn((700, 24), |(t, c)| (t as f32 * 0.05 + c as f32).sin()),
            50.0,
            "sine",
        )
        .unwrap();
        let style = net.style("M1").unwrap();
        let all = net.animate(&feats, &style).unwrap();
        assert_eq!(all.nrows(), 840, "14 s at 60 fps");
        let frames = net.animation_features(&feats).unwrap();
        let mut by_seven = Array2::zeros(all.dim());
        net.animate_blocks(&frames, &style, 7, |first, block| {
            by_seven
                .slice_mut(ndarray::s![first..first + block.nrows(), ..])
                .assign(block);
        })
        .unwrap();
        let err = (&all - &by_seven)
            .mapv(f32::abs)
            .fold(0.0f32, |a, &v| a.max(v));
        largest = largest.max(err);
        // Within one kernel path batches are the same products: 0 measured on every path.
        assert!(err < 1e-5, "batching changed the output by {err}");
        eprintln!("measured: largest difference {largest:e} (bound 1e-5)");
    }
}

gdp_core::kernel_path_test! {
    fn sliding_clip_path_equals_explicit_windows() {
        let mut largest = 0.0f32;
        for variant in ["voca", "gdpnet"] {
            let net = GdpNet::load(data_dir().join(format!("{variant}.safetensors"))).unwrap();
            let frames =
                Array2::from_shape_fn((90, 24), |(t, c)| ((t * 7 + c * 3) % 11) as f32 / 5.0 - 1.0);
            let feats = gdp_core::SpeechFeatures::new(frames.clone(), 60.0, "ramp").unwrap();
            let style = net.style("F2").unwrap();
            let sliding = net.animate(&feats, &style).unwrap();
            let windowed = net
                .forward_windows(
                    gdp_core::model::windows::windows(frames.view(), 0, 90, 16, 8).view(),
                    &style,
                )
                .unwrap();
            let err = (&sliding - &windowed)
                .mapv(f32::abs)
                .fold(0.0f32, |a, &v| a.max(v));
            largest = largest.max(err);
            // 0 measured on every path (the same windows, the same products).
            assert!(err < 1e-5, "{variant}: {err}");
        }
        eprintln!("measured: largest difference {largest:e} (bound 1e-5)");
    }
}

//! The blendshape solve on the shipped face: teacher weights → rig(w) → solve → w comes back.

#![allow(clippy::unwrap_used)]

use std::path::PathBuf;

use gdp_core::rig::arkit::arkit_name;
use gdp_core::rig::{BlendshapeSolver, SolverConfig};
use gdp_core::{Rig, Template};
use ndarray::{Array2, Array3};

fn checkout() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The rig npz's shape order (the teacher's columns), as in `tests/data/rig/teacher_weights.npy`.
const TEACHER_COLUMNS: [&str; 19] = [
    "jawOpen",
    "mouthClose",
    "mouthFunnel",
    "mouthPucker",
    "mouthPress_L",
    "mouthStretch_L",
    "mouthSmile_L",
    "mouthUpperUp_L",
    "mouthLowerDown_L",
    "eyeBlink_L",
    "mouthPress_R",
    "mouthStretch_R",
    "mouthSmile_R",
    "mouthUpperUp_R",
    "mouthLowerDown_R",
    "eyeBlink_R",
    "browInnerUp",
    "mouthRollLower",
    "mouthRollUpper",
];

#[test]
fn the_shipped_glb_is_the_template_with_arkit_names() {
    let rig = Rig::load(checkout().join("assets/face/mediapipe_face.glb"))
        .unwrap()
        .in_millimetres();
    let template = Template::load(checkout().join("assets/face/mediapipe_face.obj")).unwrap();
    assert!(
        rig.fits(&template, 1e-3),
        "the glb's neutral is the OBJ template"
    );
    assert_eq!(rig.targets.len(), 19);
    assert!(
        rig.names().iter().all(|n| arkit_name(n) == Some(*n)),
        "ARKit spellings: {:?}",
        rig.names()
    );
}

#[test]
fn teacher_weights_come_back_through_the_rig() {
    let rig = Rig::load(checkout().join("assets/face/mediapipe_face.glb"))
        .unwrap()
        .in_millimetres();
    let teacher: Array2<f32> =
        ndarray_npy::read_npy(checkout().join("tests/data/rig/teacher_weights.npy")).unwrap();
    // Teacher columns → the rig's target order, by ARKit name.
    let order: Vec<usize> = rig
        .names()
        .iter()
        .map(|n| {
            TEACHER_COLUMNS
                .iter()
                .position(|c| arkit_name(c) == Some(*n))
                .unwrap()
        })
        .collect();
    let expected = Array2::from_shape_fn((teacher.nrows(), order.len()), |(t, k)| {
        teacher[[t, order[k]]]
    });
    let n = rig.num_vertices();
    let mut frames = Array3::zeros((expected.nrows(), n, 3));
    for (t, w) in expected.outer_iter().enumerate() {
        for (v, p) in rig.pose(w.as_slice().unwrap()).iter().enumerate() {
            for c in 0..3 {
                frames[[t, v, c]] = p[c];
            }
        }
    }
    let solver = BlendshapeSolver::new(&rig, SolverConfig::default()).unwrap();
    let started = std::time::Instant::now();
    let solved = solver.solve(frames.view(), 60.0).unwrap();
    let secs = started.elapsed().as_secs_f64();
    let mean_abs = (&solved.weights - &expected).mapv(f32::abs).mean().unwrap();
    let worst = rig
        .names()
        .iter()
        .enumerate()
        .map(|(k, name)| {
            (
                (&solved.weights.column(k) - &expected.column(k))
                    .mapv(f32::abs)
                    .mean()
                    .unwrap(),
                *name,
            )
        })
        .fold((0.0, ""), |a, b| if b.0 > a.0 { b } else { a });
    eprintln!(
        "round trip over {} frames: mean |Δw| {mean_abs:.4} (worst shape {} {:.4}), residual {:.4} mm rms, {:.4} mm max; {:.0} frames/s here (debug build, 1 thread)",
        expected.nrows(),
        worst.1,
        worst.0,
        solved.residual_rms,
        solved.residual_max,
        expected.nrows() as f64 / secs
    );
    assert!(mean_abs <= 0.02, "mean |Δw| {mean_abs}");
    assert!(
        solved.residual_rms < 0.05,
        "the rig reproduces its own poses: {} mm",
        solved.residual_rms
    );
}

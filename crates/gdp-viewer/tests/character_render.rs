//! `--character`: a glTF character (here a small one the test makes: a red square whose lower half
//! drops with `jawOpen`, under a parent node that moves it) is drawn in its base colour and
//! moves with the speech. Skips only when the machine has no graphics adapter at all (a failure under GDP_REQUIRE_CLIENTS=1, as in CI).

#![allow(clippy::unwrap_used)]

use gdp_core::audio::Noise;
use gdp_core::cli::InputArgs;
use gdp_core::export::glb_builder::{GlbBuilder, ARRAY_BUFFER};
use gdp_viewer::character_view::CharacterView;
use gdp_viewer::offscreen::Offscreen;
use gdp_viewer::pipeline::Pipeline;
use gdp_viewer::render::{FaceGeometry, OrbitCamera};
use serde_json::json;

const SIZE: u32 = 128;

#[derive(clap::Parser)]
struct Args {
    #[command(flatten)]
    input: InputArgs,
}

fn square_character(path: &std::path::Path) {
    let n = 11usize;
    let (positions, triangles) = gdp_core::testing::grid_mesh(n, n, [0.01, 0.01], [-0.05, -0.05]);
    let jaw: Vec<[f32; 3]> = positions
        .iter()
        .map(|p| {
            if p[1] < 0.0 {
                [0.0, -0.04, 0.0]
            } else {
                [0.0; 3]
            }
        })
        .collect();
    let mut b = GlbBuilder::new();
    let pos = b.push_vec3(&positions, Some(ARRAY_BUFFER));
    let idx = b.push_indices(&triangles);
    let target = b.push_vec3(&jaw, Some(ARRAY_BUFFER));
    b.push(
        "materials",
        json!({"pbrMetallicRoughness": {"baseColorFactor": [0.8, 0.05, 0.05, 1.0]}}),
    );
    b.push("meshes", json!({"name": "square", "primitives": [{"attributes": {"POSITION": pos}, "indices": idx, "material": 0, "targets": [{"POSITION": target}]}],
        "extras": {"targetNames": ["JawOpen"]}}));
    b.push(
        "nodes",
        json!({"children": [1], "translation": [5.0, 0.0, 0.0]}),
    );
    b.push("nodes", json!({"mesh": 0}));
    b.push("scenes", json!({"nodes": [0]}));
    std::fs::write(path, b.to_bytes().unwrap()).unwrap();
}

#[test]
fn a_character_is_drawn_in_its_colour_and_moves_with_the_speech() {
    let dir = gdp_core::testing::Scratch::new("character");
    let path = dir.join("square.glb");
    square_character(&path);
    let mut view = CharacterView::load(&path).unwrap();
    let (lo, hi) = view.bounds();
    assert!(
        (lo.x - 4950.0).abs() < 1e-2 && (hi.x - 5050.0).abs() < 1e-2,
        "world space (the parent's translation), in mm: {lo} {hi}"
    );

    let clip = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../tests/data/speech/espeak_fox_16k.wav");
    let args =
        <Args as clap::Parser>::parse_from([std::ffi::OsStr::new("gdp-viewer"), clip.as_os_str()]);
    let animation = Pipeline::load(&args.input)
        .unwrap()
        .animate(
            &gdp_core::Style::one_hot(0, 8).unwrap(),
            Noise::None,
            gdp_core::motion::MotionConfig::OFF,
        )
        .unwrap()
        .animation;
    view.retarget(&animation, &[]).unwrap();
    let drop = |t: usize| {
        view.frame(t, &animation)
            .iter()
            .map(|p| p[1])
            .fold(f32::INFINITY, f32::min)
    };
    let widest = (0..animation.num_frames())
        .max_by(|&a, &b| drop(b).total_cmp(&drop(a)))
        .unwrap();
    assert!(
        drop(widest) < -50.0 - 5.0,
        "the jaw opens the square's lower half by millimetres: {}",
        drop(widest)
    );

    let geometry = FaceGeometry::without_caps(&view.triangles, view.num_vertices());
    let mut offscreen = match Offscreen::new(geometry, SIZE, SIZE) {
        Ok(o) => o,
        // Only a machine without any adapter is excused (and said so); any other renderer error
        // is a failure.
        Err(e) if e.to_string().contains("no graphics adapter at all") => {
            return gdp_core::testing::client_missing("the character render", &format!("{e:#}"));
        }
        Err(e) => panic!("{e:#}"),
    };
    let camera = OrbitCamera::framing(lo, hi);
    let rest = offscreen
        .render(
            &view.frame(0, &animation),
            Some(&view.colors),
            &camera,
            false,
        )
        .unwrap();
    let open = offscreen
        .render(
            &view.frame(widest, &animation),
            Some(&view.colors),
            &camera,
            false,
        )
        .unwrap();
    let centre = rest.get_pixel(SIZE / 2, SIZE / 2).0;
    assert!(
        centre[0] > 100 && centre[0] as u32 > 2 * centre[1] as u32 && centre[1] == centre[2],
        "drawn in its red base colour: {centre:?}"
    );
    let changed = rest
        .pixels()
        .zip(open.pixels())
        .filter(|(a, b)| a != b)
        .count();
    assert!(
        changed > 100,
        "an open jaw changes the picture: {changed} pixels"
    );
}

//! Headless rendering of the default face driven by the default model on lavapipe (or any
//! adapter): the face covers the centre, an open mouth is darker than a closed one, and two
//! speaking styles give different pictures. Skips only when the machine has no adapter at all.

#![allow(clippy::unwrap_used)]

use gdp_core::audio::Noise;
use gdp_core::cli::InputArgs;
use gdp_core::motion::MotionConfig;
use gdp_core::Animation;
use gdp_viewer::offscreen::Offscreen;
use gdp_viewer::pipeline::Pipeline;
use gdp_viewer::render::framing::{bounds, frame_points};
use gdp_viewer::render::{FaceGeometry, OrbitCamera};

const SIZE: u32 = 256;
/// MediaPipe landmarks on the inner upper and lower lip at the centre.
const UPPER_LIP: usize = 13;
const LOWER_LIP: usize = 14;

/// The viewer's inputs as its command line gives them: the clip, and the shipped defaults.
#[derive(clap::Parser)]
struct Args {
    #[command(flatten)]
    input: InputArgs,
}

fn pipeline() -> Pipeline {
    let clip = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../tests/data/speech/espeak_fox_16k.wav");
    let args =
        <Args as clap::Parser>::parse_from([std::ffi::OsStr::new("gdp-viewer"), clip.as_os_str()]);
    Pipeline::load(&args.input).unwrap()
}

fn lip_gap(a: &Animation, t: usize) -> f32 {
    a.frames[[t, UPPER_LIP, 1]] - a.frames[[t, LOWER_LIP, 1]]
}

fn luminance(img: &image::RgbaImage, cx: u32, cy: u32, half: u32) -> f32 {
    let mut sum = 0.0;
    let mut n = 0.0;
    for y in cy.saturating_sub(half)..(cy + half).min(SIZE) {
        for x in cx.saturating_sub(half)..(cx + half).min(SIZE) {
            let p = img.get_pixel(x, y).0;
            sum += 0.2126 * p[0] as f32 + 0.7152 * p[1] as f32 + 0.0722 * p[2] as f32;
            n += 1.0;
        }
    }
    sum / n
}

#[test]
fn default_face_renders_open_and_closed_mouths_and_styles_differ() {
    let pipeline = pipeline();
    let names = pipeline.net.config().subject_names.clone();
    let first = pipeline
        .animate(
            &pipeline.net.style(&names[0]).unwrap(),
            Noise::None,
            MotionConfig::OFF,
        )
        .unwrap()
        .animation;
    let geometry = FaceGeometry::new(&first.triangles, first.num_vertices());
    let mut offscreen = match Offscreen::new(geometry, SIZE, SIZE) {
        Ok(o) => o,
        Err(e) if e.to_string().contains("no graphics adapter at all") => {
            return gdp_core::testing::client_missing("the offscreen render", &format!("{e:#}"));
        }
        Err(e) => panic!("{e:#}"),
    };
    eprintln!("rendering on {}", offscreen.adapter);
    let (lo, hi) = bounds(&first);
    let camera = OrbitCamera::framing(lo, hi);
    let frames = 0..first.num_frames();
    let open = frames
        .clone()
        .max_by(|&a, &b| lip_gap(&first, a).total_cmp(&lip_gap(&first, b)))
        .unwrap();
    let closed = frames
        .min_by(|&a, &b| lip_gap(&first, a).total_cmp(&lip_gap(&first, b)))
        .unwrap();
    eprintln!(
        "lip gap: open frame {open} {:.1} mm, closed frame {closed} {:.1} mm",
        lip_gap(&first, open),
        lip_gap(&first, closed)
    );
    assert!(
        lip_gap(&first, open) > lip_gap(&first, closed) + 2.0,
        "the model opens the mouth while speaking"
    );

    let img_open = offscreen
        .render(&frame_points(&first, open), None, &camera, false)
        .unwrap();
    let img_closed = offscreen
        .render(&frame_points(&first, closed), None, &camera, false)
        .unwrap();
    // Kept for a look after the run, in cargo's folder for tests' files (target/tmp).
    let shots = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"));
    img_open.save(shots.join("gdp_open.png")).unwrap();
    img_closed.save(shots.join("gdp_closed.png")).unwrap();

    // The face covers the centre: not the background colour.
    let bg = img_open.get_pixel(1, 1).0;
    let centre = img_open.get_pixel(SIZE / 2, SIZE / 2).0;
    assert!(
        centre
            .iter()
            .zip(bg)
            .map(|(a, b)| (*a as i32 - b as i32).abs())
            .sum::<i32>()
            > 60,
        "centre {centre:?} vs background {bg:?}"
    );

    // The mouth, projected with the same camera, is darker when open.
    let mid = glam::Vec3::from_slice(&[
        first.frames[[closed, UPPER_LIP, 0]],
        0.5 * (first.frames[[closed, UPPER_LIP, 1]] + first.frames[[closed, LOWER_LIP, 1]]) - 1.5,
        first.frames[[closed, UPPER_LIP, 2]],
    ]);
    let clip = camera.view_proj(1.0) * mid.extend(1.0);
    let (px, py) = (
        ((clip.x / clip.w) * 0.5 + 0.5) * SIZE as f32,
        ((-clip.y / clip.w) * 0.5 + 0.5) * SIZE as f32,
    );
    let (l_open, l_closed) = (
        luminance(&img_open, px as u32, py as u32, 4),
        luminance(&img_closed, px as u32, py as u32, 4),
    );
    eprintln!("mouth luminance at ({px:.0}, {py:.0}): open {l_open:.0}, closed {l_closed:.0}");
    assert!(
        l_open + 25.0 < l_closed,
        "open mouth {l_open} should be darker than closed {l_closed}"
    );

    // Another speaking style changes the picture of the same moment.
    let other = pipeline
        .animate(
            &pipeline.net.style(&names[names.len() - 1]).unwrap(),
            Noise::None,
            MotionConfig::OFF,
        )
        .unwrap()
        .animation;
    let img_other = offscreen
        .render(&frame_points(&other, open), None, &camera, false)
        .unwrap();
    let diff: u64 = img_open
        .pixels()
        .zip(img_other.pixels())
        .map(|(a, b)| {
            a.0.iter()
                .zip(b.0)
                .map(|(x, y)| (*x as i32 - y as i32).unsigned_abs() as u64)
                .sum::<u64>()
        })
        .sum();
    let changed = img_open
        .pixels()
        .zip(img_other.pixels())
        .filter(|(a, b)| a != b)
        .count();
    eprintln!(
        "styles {} vs {}: {changed} pixels differ, total abs difference {diff}",
        names[0],
        names[names.len() - 1]
    );
    assert!(changed > 100, "two styles rendered the same picture");
}

//! `gdp animate` writes files other tools open: glTF with morph targets and an animation (checked by
//! the Khronos validator and a Blender import), Live Link Face CSV, ARKit JSON, and a user's own
//! character with the animation added and everything of theirs kept.

#![allow(clippy::unwrap_used)]

mod clients;

use std::path::Path;
use std::process::Command;

use clients::{assert_valid_gltf, blender_import, checkout};
use gdp_core::export::glb_builder::{GlbBuilder, ARRAY_BUFFER};
use gdp_core::testing::Scratch;
use gdp_core::Rig;
use serde_json::{json, Value};

/// The fox clip is 5.1 s: 306 frames at 60 fps.
const FRAMES: usize = 306;

fn temp(name: &str) -> Scratch {
    Scratch::new(&format!("export-{name}"))
}

fn animate(args: &[&str], out: &Path) -> String {
    let clip = checkout().join("tests/data/speech/espeak_fox_16k.wav");
    let output = Command::new(env!("CARGO_BIN_EXE_gdp"))
        .arg("animate")
        .arg(clip)
        .args(args)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr).to_string();
    assert!(
        output.status.success(),
        "gdp animate {args:?} --out {}: {stderr}",
        out.display()
    );
    stderr
}

fn glb_json(path: &Path) -> Value {
    let bytes = std::fs::read(path).unwrap();
    let glb = gltf::binary::Glb::from_slice(&bytes).unwrap();
    serde_json::from_slice(&glb.json).unwrap()
}

#[test]
fn the_default_face_as_glb_csv_and_json() {
    let dir = temp("default");
    let stderr = animate(&[], &dir.join("fox.glb"));
    assert!(
        stderr.contains("blendshape solve: 19 targets, 306 frames"),
        "{stderr}"
    );
    assert_valid_gltf(&dir.join("fox.glb"));
    let doc = glb_json(&dir.join("fox.glb"));
    assert_eq!(
        doc["animations"][0]["channels"][0]["target"]["path"],
        "weights"
    );
    assert_eq!(
        doc["accessors"][doc["animations"][0]["samplers"][0]["input"]
            .as_u64()
            .unwrap() as usize]["count"],
        FRAMES
    );
    if let Some(blender) = blender_import(&dir.join("fox.glb")) {
        let meshes = blender["meshes"].as_array().unwrap();
        let names: Vec<&str> = meshes
            .iter()
            .map(|m| m["object"].as_str().unwrap())
            .collect();
        assert!(
            [
                "face",
                "eye_R",
                "eye_L",
                "teeth_upper",
                "teeth_lower",
                "tongue"
            ]
            .iter()
            .all(|n| names.contains(n)),
            "{names:?}"
        );
        let face = meshes.iter().find(|m| m["object"] == "face").unwrap();
        let tongue = meshes.iter().find(|m| m["object"] == "tongue").unwrap();
        assert_eq!(
            tongue["curves"]["jawOpen"]["keys"], FRAMES,
            "the tongue follows the jaw: {blender}"
        );
        assert_eq!(
            face["shape_keys"].as_array().unwrap().len(),
            19,
            "{blender}"
        );
        assert!(face["shape_keys"]
            .as_array()
            .unwrap()
            .contains(&json!("mouthPressLeft")));
        assert_eq!(face["curves"]["jawOpen"]["keys"], FRAMES, "{blender}");
        assert!(
            face["curves"]["jawOpen"]["max"].as_f64().unwrap() > 0.1,
            "the jaw opens: {blender}"
        );
    }

    animate(&[], &dir.join("fox.csv"));
    let csv = std::fs::read_to_string(dir.join("fox.csv")).unwrap();
    let rows: Vec<Vec<&str>> = csv.lines().map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 1 + FRAMES);
    assert_eq!(rows[0].len(), 2 + 52 + 9);
    assert!(rows.iter().all(|r| r.len() == rows[0].len()));
    let jaw = rows[0].iter().position(|c| *c == "JawOpen").unwrap();
    let cheek = rows[0].iter().position(|c| *c == "CheekPuff").unwrap();
    assert!(rows[1..]
        .iter()
        .any(|r| r[jaw].parse::<f32>().unwrap() > 0.1));
    assert!(
        rows[1..].iter().all(|r| r[cheek] == "0.000000"),
        "the rig has no cheekPuff: 0"
    );

    animate(&["--style", "S03"], &dir.join("fox.json"));
    let doc: Value = serde_json::from_slice(&std::fs::read(dir.join("fox.json")).unwrap()).unwrap();
    assert_eq!(doc["fps"], 60.0);
    assert_eq!(
        doc["curves"]["mouthClose"].as_array().unwrap().len(),
        FRAMES
    );
    assert_eq!(doc["curves"].as_object().unwrap().len(), 52);
}

#[test]
fn a_template_without_a_rig_gets_its_principal_components() {
    let dir = temp("pca");
    let template = checkout().join("assets/face/mediapipe_canonical.obj");
    let stderr = animate(
        &["--template", template.to_str().unwrap()],
        &dir.join("pca.glb"),
    );
    assert!(
        stderr.contains("50 principal components; replay error"),
        "{stderr}"
    );
    assert_valid_gltf(&dir.join("pca.glb"));
    let rig = Rig::load(dir.join("pca.glb")).unwrap();
    assert_eq!(rig.targets.len(), 50);
    let e = Command::new(env!("CARGO_BIN_EXE_gdp"))
        .arg("animate")
        .arg(checkout().join("tests/data/speech/espeak_fox_16k.wav"))
        .args(["--template", template.to_str().unwrap(), "--out"])
        .arg(dir.join("a.csv"))
        .output()
        .unwrap();
    assert!(
        !e.status.success()
            && String::from_utf8_lossy(&e.stderr)
                .contains("has no ARKit rig to solve for; pass --rig")
    );
}

/// A small head with ARKit shapes under real files' spellings, a second mesh (teeth) under a parent
/// node, a textured material, a skin and a non-ARKit shape.
fn synthetic_character(path: &Path) {
    let mut b = GlbBuilder::new();
    let (rows, cols) = (8usize, 10usize);
    let (positions, triangles) =
        gdp_core::testing::grid_mesh(rows, cols, [0.01, 0.012], [-0.045, 0.0]);
    let uv_bytes: Vec<u8> = positions
        .iter()
        .flat_map(|p| [p[0] * 10.0 + 0.5, p[1] * 10.0])
        .flat_map(|x| x.to_le_bytes())
        .collect();
    let uv_view = b.push_view(&uv_bytes, Some(ARRAY_BUFFER));
    let uv = b.push("accessors", json!({"bufferView": uv_view, "componentType": 5126, "count": positions.len(), "type": "VEC2"}));
    let names = [
        "blendShape1.JawOpen",
        "eyeBlink_L",
        "EyeBlinkRight",
        "mouthPressLeft",
        "browInnerUp_R",
        "Key 1",
    ];
    let target = |k: usize| -> Vec<[f32; 3]> {
        (0..positions.len())
            .map(|v| [0.0, -0.001 * ((v + k) % 5) as f32, 0.0005 * k as f32])
            .collect()
    };
    // Skinned to one joint (the Armature node): JOINTS_0 / WEIGHTS_0 and identity inverse binds.
    let joints_view = b.push_view(&vec![0u8; positions.len() * 4], Some(ARRAY_BUFFER));
    let joints = b.push("accessors", json!({"bufferView": joints_view, "componentType": 5121, "count": positions.len(), "type": "VEC4"}));
    let weight_bytes: Vec<u8> = positions
        .iter()
        .flat_map(|_| [1.0f32, 0.0, 0.0, 0.0])
        .flat_map(|x| x.to_le_bytes())
        .collect();
    let weights_view = b.push_view(&weight_bytes, Some(ARRAY_BUFFER));
    let skin_weights = b.push("accessors", json!({"bufferView": weights_view, "componentType": 5126, "count": positions.len(), "type": "VEC4"}));
    let identity: Vec<u8> = [
        1.0f32, 0., 0., 0., 0., 1., 0., 0., 0., 0., 1., 0., 0., 0., 0., 1.,
    ]
    .iter()
    .flat_map(|x| x.to_le_bytes())
    .collect();
    let bind_view = b.push_view(&identity, None);
    let binds = b.push(
        "accessors",
        json!({"bufferView": bind_view, "componentType": 5126, "count": 1, "type": "MAT4"}),
    );
    b.push(
        "skins",
        json!({"name": "rig", "joints": [0], "inverseBindMatrices": binds}),
    );
    let pos = b.push_vec3(&positions, Some(ARRAY_BUFFER));
    let idx = b.push_indices(&triangles);
    let targets: Vec<Value> = (0..names.len())
        .map(|k| json!({"POSITION": b.push_vec3(&target(k), Some(ARRAY_BUFFER))}))
        .collect();
    let teeth_target = b.push_vec3(&target(0), Some(ARRAY_BUFFER));
    let png = std::fs::read(checkout().join("docs/viewer_closed_lips_m.png")).unwrap();
    let image_view = b.push_view(&png, None);
    b.push(
        "images",
        json!({"bufferView": image_view, "mimeType": "image/png", "name": "skin"}),
    );
    b.push("samplers", json!({"magFilter": 9729, "minFilter": 9729}));
    b.push("textures", json!({"sampler": 0, "source": 0}));
    b.push("materials", json!({"name": "skin", "pbrMetallicRoughness": {"baseColorTexture": {"index": 0}, "metallicFactor": 0.0}}));
    b.push("materials", json!({"name": "enamel", "pbrMetallicRoughness": {"baseColorFactor": [0.9, 0.9, 0.85, 1.0]}}));
    b.push("meshes", json!({"name": "head", "primitives": [{"attributes": {"POSITION": pos, "TEXCOORD_0": uv, "JOINTS_0": joints, "WEIGHTS_0": skin_weights}, "indices": idx, "material": 0, "targets": targets}],
        "weights": vec![0.0; names.len()], "extras": {"targetNames": names}}));
    b.push("meshes", json!({"name": "teeth", "primitives": [{"attributes": {"POSITION": pos}, "indices": idx, "material": 1, "targets": [{"POSITION": teeth_target}]}],
        "extras": {"targetNames": ["jawOpen"]}}));
    b.push(
        "nodes",
        json!({"name": "Armature", "children": [1, 2], "translation": [0.0, 1.6, 0.0]}),
    );
    b.push("nodes", json!({"name": "Head", "mesh": 0, "skin": 0}));
    b.push(
        "nodes",
        json!({"name": "Teeth", "mesh": 1, "translation": [0.0, -0.01, -0.005]}),
    );
    b.push("scenes", json!({"name": "avatar", "nodes": [0]}));
    b.json.insert("scene".into(), json!(0));
    std::fs::write(path, b.to_bytes().unwrap()).unwrap();
}

#[test]
fn a_users_character_keeps_everything_and_gains_the_animation() {
    let dir = temp("character");
    let character = dir.join("avatar.glb");
    synthetic_character(&character);
    assert_valid_gltf(&character);
    let out = dir.join("avatar_talking.glb");
    let stderr = animate(&["--character", character.to_str().unwrap()], &out);
    assert!(
        stderr.contains("node 1 (mesh `head`): 5 of 6 morph targets driven"),
        "{stderr}"
    );
    assert!(stderr.contains("node 2 (mesh `teeth`): 1 of 1"), "{stderr}");
    // Its `Head` is a skinned mesh (glTF ignores that node's transform): no head node to turn, said.
    assert!(
        stderr.contains("no node named head or neck: head motion left out"),
        "{stderr}"
    );
    assert!(
        stderr.contains("lacks shapes the model drives")
            && stderr.contains("mouthClose")
            && !stderr.contains(" jawOpen"),
        "{stderr}"
    );
    assert_valid_gltf(&out);

    let (before, after) = (glb_json(&character), glb_json(&out));
    for key in [
        "nodes",
        "meshes",
        "materials",
        "textures",
        "images",
        "samplers",
        "skins",
        "scenes",
        "scene",
    ] {
        assert_eq!(before[key], after[key], "{key} is kept as it was");
    }
    for key in ["accessors", "bufferViews"] {
        let (b, a) = (
            before[key].as_array().unwrap(),
            after[key].as_array().unwrap(),
        );
        assert_eq!(
            &a[..b.len()],
            &b[..],
            "the character's {key} are kept, ours appended"
        );
    }
    let bin_before = gltf::binary::Glb::from_slice(&std::fs::read(&character).unwrap())
        .unwrap()
        .bin
        .unwrap()
        .into_owned();
    let bin_after = gltf::binary::Glb::from_slice(&std::fs::read(&out).unwrap())
        .unwrap()
        .bin
        .unwrap()
        .into_owned();
    assert_eq!(
        &bin_after[..bin_before.len()],
        &bin_before[..],
        "the character's binary data is untouched"
    );

    let animation = &after["animations"][0];
    let nodes: Vec<u64> = animation["channels"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["target"]["node"].as_u64().unwrap())
        .collect();
    assert_eq!(nodes, vec![1, 2]);
    let file = gdp_core::rig::GltfFile::read(&out).unwrap();
    let anim = file.document.animations().next().unwrap();
    let curves: Vec<Vec<f32>> = anim
        .channels()
        .map(|c| {
            match c
                .reader(|b| file.buffers.get(b.index()).map(Vec::as_slice))
                .read_outputs()
                .unwrap()
            {
                gltf::animation::util::ReadOutputs::MorphTargetWeights(w) => w.into_f32().collect(),
                _ => panic!("not a weights channel"),
            }
        })
        .collect();
    let head_column =
        |k: usize| -> Vec<f32> { curves[0].iter().skip(k).step_by(6).copied().collect() };
    assert_eq!(
        head_column(0),
        curves[1],
        "the head's and the teeth's jawOpen are one curve"
    );
    assert!(head_column(0).iter().any(|&w| w > 0.1), "the jaw moves");
    assert!(
        head_column(5).iter().all(|&w| w == 0.0),
        "`Key 1` is not an ARKit shape"
    );

    if let Some(blender) = blender_import(&out) {
        let meshes = blender["meshes"].as_array().unwrap();
        assert_eq!(meshes.len(), 2, "{blender}");
        assert!(meshes.iter().all(|m| m["action"].is_string()), "{blender}");
        let head = meshes
            .iter()
            .find(|m| m["shape_keys"].as_array().unwrap().len() == 6)
            .unwrap();
        assert_eq!(
            head["curves"]["blendShape1.JawOpen"]["keys"], FRAMES,
            "{blender}"
        );
        assert!(
            blender["images"].as_array().unwrap().len() == 1 && head["materials"][0] == "skin",
            "{blender}"
        );
    }
}

#[test]
fn a_gltf_character_with_files_beside_it_becomes_one_glb() {
    let dir = temp("gltf");
    let glb = dir.join("avatar.glb");
    synthetic_character(&glb);
    let mut doc = glb_json(&glb);
    let bin = gltf::binary::Glb::from_slice(&std::fs::read(&glb).unwrap())
        .unwrap()
        .bin
        .unwrap()
        .into_owned();
    std::fs::write(dir.join("avatar data.bin"), &bin).unwrap();
    doc["buffers"][0]["uri"] = json!("avatar%20data.bin");
    std::fs::copy(
        checkout().join("docs/viewer_closed_lips_m.png"),
        dir.join("skin.png"),
    )
    .unwrap();
    doc["images"][0] = json!({"uri": "skin.png", "name": "skin"});
    std::fs::write(
        dir.join("avatar.gltf"),
        serde_json::to_vec_pretty(&doc).unwrap(),
    )
    .unwrap();
    let out = dir.join("talking.glb");
    animate(
        &["--character", dir.join("avatar.gltf").to_str().unwrap()],
        &out,
    );
    assert_valid_gltf(&out);
    let after = glb_json(&out);
    assert_eq!(after["buffers"].as_array().unwrap().len(), 1);
    assert!(
        after["buffers"][0].get("uri").is_none(),
        "one self-contained file"
    );
    assert_eq!(after["images"][0]["mimeType"], "image/png");
    assert!(after["images"][0].get("uri").is_none());
    assert_eq!(
        after["animations"][0]["channels"].as_array().unwrap().len(),
        2
    );
}

#[test]
fn a_character_without_arkit_shapes_is_refused_with_what_is_needed() {
    let dir = temp("plain");
    let mut b = GlbBuilder::new();
    let pos = b.push_vec3(
        &[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
        Some(ARRAY_BUFFER),
    );
    let t = b.push_vec3(&[[0.0, 0.1, 0.0]; 3], Some(ARRAY_BUFFER));
    b.push("meshes", json!({"primitives": [{"attributes": {"POSITION": pos}, "targets": [{"POSITION": t}]}], "extras": {"targetNames": ["Smile"]}}));
    b.push("nodes", json!({"mesh": 0}));
    std::fs::write(dir.join("plain.glb"), b.to_bytes().unwrap()).unwrap();
    let e = Command::new(env!("CARGO_BIN_EXE_gdp"))
        .arg("animate")
        .arg(checkout().join("tests/data/speech/espeak_fox_16k.wav"))
        .arg("--character")
        .arg(dir.join("plain.glb"))
        .arg("--out")
        .arg(dir.join("x.glb"))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&e.stderr);
    assert!(
        !e.status.success()
            && stderr.contains("plain.glb")
            && stderr.contains("no morph target with an ARKit name")
            && stderr.contains("jawOpen"),
        "{stderr}"
    );
}

/// The inner-lip gap (MediaPipe vertices 13 and 14) of each frame of an `[T, N, 3]` .npy, mm.
fn lip_gaps(path: &Path) -> Vec<f32> {
    let a: ndarray::Array3<f32> = ndarray_npy::read_npy(path).unwrap();
    a.outer_iter()
        .map(|f| {
            let d: f32 = (0..3).map(|c| (f[[13, c]] - f[[14, c]]).powi(2)).sum();
            d.sqrt()
        })
        .collect()
}

#[test]
fn the_face_lives_in_every_file_and_the_mouth_is_the_network_s() {
    let dir = temp("motion");
    // Seed 5 blinks twice in the fox clip.
    let seed = ["--motion-seed", "5"];
    animate(&seed, &dir.join("fox.glb"));
    assert_valid_gltf(&dir.join("fox.glb"));
    let doc = glb_json(&dir.join("fox.glb"));
    let rotated: Vec<&str> = doc["animations"][0]["channels"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|c| c["target"]["path"] == "rotation")
        .map(|c| {
            doc["nodes"][c["target"]["node"].as_u64().unwrap() as usize]["name"]
                .as_str()
                .unwrap()
        })
        .collect();
    assert_eq!(
        rotated,
        ["gdp_head", "gdp_eye_R", "gdp_eye_L"],
        "{rotated:?}"
    );
    if let Some(blender) = blender_import(&dir.join("fox.glb")) {
        let head = &blender["turning"]["gdp_head"];
        assert_eq!(head["keys"], FRAMES, "{blender}");
        let deg = head["largest_deg"].as_f64().unwrap();
        assert!(
            (0.5..=8.0).contains(&deg),
            "the head turns {deg}°: {blender}"
        );
        let face = blender["meshes"]
            .as_array()
            .unwrap()
            .iter()
            .find(|m| m["object"] == "face")
            .unwrap();
        assert!(
            face["curves"]["eyeBlinkLeft"]["max"].as_f64().unwrap() > 0.9,
            "a blink: {blender}"
        );
        assert!(
            face["curves"]["browInnerUp"]["max"].as_f64().unwrap() > 0.1,
            "{blender}"
        );
    }

    animate(&seed, &dir.join("fox.csv"));
    let csv = std::fs::read_to_string(dir.join("fox.csv")).unwrap();
    let rows: Vec<Vec<&str>> = csv.lines().map(|l| l.split(',').collect()).collect();
    let col = |name: &str| rows[0].iter().position(|c| *c == name).unwrap();
    let largest = |name: &str| {
        rows[1..]
            .iter()
            .map(|r| r[col(name)].parse::<f32>().unwrap().abs())
            .fold(0.0f32, f32::max)
    };
    assert!(largest("EyeBlinkLeft") > 0.9 && largest("EyeBlinkRight") > 0.8);
    assert!(
        largest("HeadPitch") > 0.01 && largest("HeadPitch") < 0.15,
        "radians"
    );
    assert!(largest("HeadYaw") > 0.0 && largest("LeftEyeYaw") > 0.0);
    assert!(largest("EyeLookOutLeft") > 0.0 && largest("BrowInnerUp") > 0.1);

    animate(&seed, &dir.join("fox.json"));
    let doc: Value = serde_json::from_slice(&std::fs::read(dir.join("fox.json")).unwrap()).unwrap();
    assert_eq!(doc["angles"]["HeadRoll"].as_array().unwrap().len(), FRAMES);

    // Meshes: the head turns and the eyes blink in the vertices, the lips' gap is the same.
    animate(
        &[seed[0], seed[1], "--mesh-motion"],
        &dir.join("moving.npy"),
    );
    // Without --mesh-motion a mesh is the network's face.
    animate(&seed, &dir.join("plain.npy"));
    assert_eq!(std::fs::read(dir.join("plain.npy")).unwrap(), {
        animate(&["--no-motion"], &dir.join("off.npy"));
        std::fs::read(dir.join("off.npy")).unwrap()
    });
    animate(&["--no-motion"], &dir.join("still.npy"));
    let (moving, still) = (
        lip_gaps(&dir.join("moving.npy")),
        lip_gaps(&dir.join("still.npy")),
    );
    let worst = moving
        .iter()
        .zip(&still)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0f32, f32::max);
    eprintln!("measured: lip gap with and without the motion layer differs by up to {worst:e} mm");
    assert!(
        worst < 1e-3,
        "the motion layer moved the lips apart by {worst} mm"
    );
    let a: ndarray::Array3<f32> = ndarray_npy::read_npy(dir.join("moving.npy")).unwrap();
    let b: ndarray::Array3<f32> = ndarray_npy::read_npy(dir.join("still.npy")).unwrap();
    assert!(
        (&a - &b).mapv(f32::abs).fold(0.0f32, |m, &v| m.max(v)) > 1.0,
        "the head moved"
    );

    // Off: no rotation channel and no head angle.
    animate(&["--no-motion"], &dir.join("still.glb"));
    let doc = glb_json(&dir.join("still.glb"));
    assert!(doc["animations"][0]["channels"]
        .as_array()
        .unwrap()
        .iter()
        .all(|c| c["target"]["path"] == "weights"));
}

#[test]
fn a_character_s_head_node_turns_by_name_on_top_of_its_rest_pose() {
    // A face mesh under a `mixamorig:Head` joint-like node with a rest rotation.
    let dir = temp("head-node");
    let path = dir.join("headed.glb");
    let mut b = GlbBuilder::new();
    let positions: Vec<[f32; 3]> = (0..30)
        .map(|i| [(i % 6) as f32 * 0.02 - 0.05, (i / 6) as f32 * 0.02, 0.0])
        .collect();
    let triangles: Vec<[u32; 3]> = (0..4u32)
        .flat_map(|r| {
            (0..5u32).flat_map(move |c| {
                let i = r * 6 + c;
                [[i, i + 1, i + 6], [i + 1, i + 7, i + 6]]
            })
        })
        .collect();
    let pos = b.push_vec3(&positions, Some(ARRAY_BUFFER));
    let idx = b.push_indices(&triangles);
    let jaw: Vec<[f32; 3]> = positions
        .iter()
        .map(|p| [0.0, -0.01 * (0.1 - p[1]).max(0.0), 0.0])
        .collect();
    let target = b.push_vec3(&jaw, Some(ARRAY_BUFFER));
    b.push("meshes", json!({"name": "face", "primitives": [{"attributes": {"POSITION": pos}, "indices": idx, "targets": [{"POSITION": target}]}],
        "weights": [0.0], "extras": {"targetNames": ["jawOpen"]}}));
    b.push("nodes", json!({"name": "Armature", "children": [1]}));
    b.push("nodes", json!({"name": "mixamorig:Head", "rotation": [0.0, 0.0, 0.0998, 0.995], "translation": [0.0, 1.5, 0.0], "children": [2]}));
    b.push("nodes", json!({"name": "Face", "mesh": 0}));
    b.push("scenes", json!({"nodes": [0]}));
    b.json.insert("scene".into(), json!(0));
    std::fs::write(&path, b.to_bytes().unwrap()).unwrap();
    let out = dir.join("talking.glb");
    let stderr = animate(&["--character", path.to_str().unwrap()], &out);
    assert!(
        stderr.contains("head motion on node mixamorig:Head"),
        "{stderr}"
    );
    assert_valid_gltf(&out);
    let file = gdp_core::rig::GltfFile::read(&out).unwrap();
    let anim = file.document.animations().next().unwrap();
    let head = anim
        .channels()
        .find(|c| c.target().node().index() == 1)
        .expect("a channel on the head node");
    assert_eq!(
        head.target().property(),
        gltf::animation::Property::Rotation
    );
    let reader = head.reader(|b| file.buffers.get(b.index()).map(|v| v.as_slice()));
    let Some(gltf::animation::util::ReadOutputs::Rotations(r)) = reader.read_outputs() else {
        panic!("rotations")
    };
    let keys: Vec<[f32; 4]> = r.into_f32().collect();
    assert_eq!(keys.len(), FRAMES);
    // The first key is the rest pose (the layer starts still); later ones turn off it by degrees.
    let rest = [0.0f32, 0.0, 0.0998, 0.995];
    let dot = |q: &[f32; 4]| (0..4).map(|i| q[i] * rest[i]).sum::<f32>().abs() / 0.99999;
    assert!(dot(&keys[0]) > 0.9999, "{:?}", keys[0]);
    let turned = keys
        .iter()
        .map(|q| 2.0 * dot(q).min(1.0).acos().to_degrees())
        .fold(0.0f32, f32::max);
    assert!(
        (0.5..=8.0).contains(&turned),
        "turns up to {turned}° off the rest pose"
    );
}

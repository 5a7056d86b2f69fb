//! The motion layer's head and eye rotations as node rotation channels of a glTF animation.
//!
//! The head: a node named for it (`head`, `Head`, `mixamorig:Head`, `J_Bip_C_Head`, else `neck`;
//! not a skinned mesh's node, whose transform glTF ignores) turns by the layer's rotation on top of
//! its rest rotation. A file without one whose scene is
//! only meshes (the shipped face: face, eyes, teeth, tongue) gets a pivot node at the top of the neck
//! holding the whole scene, and that turns; any other file without one is left still, and said so.
//! The eyes: nodes named `eye_L`/`LeftEye`/`eyeLeft` (and right) turn by the gaze, about their own
//! origin when they have one (a rigged eyeball), else about their mesh's centre (an eye mesh
//! modelled in place).

use glam::{EulerRot, Quat, Vec3};
use serde_json::{json, Value};

use super::glb_builder::GlbBuilder;
use crate::error::{GdpError, Result};
use crate::motion::apply::{head_rotation, neck_pivot};
use crate::motion::MotionFrame;
use crate::rig::GltfFile;

/// Lower-case letters and digits of the part of `name` after any `prefix:` or `prefix|`.
fn key(name: &str) -> String {
    let base = name.rsplit([':', '|']).next().unwrap_or(name);
    base.chars()
        .filter(|c| c.is_ascii_alphanumeric())
        .map(|c| c.to_ascii_lowercase())
        .collect()
}

fn is_head(name: &str) -> bool {
    let k = key(name);
    k == "head" || k == "jbipchead" || (k.ends_with("head") && !k.contains("fore") && k.len() <= 12)
}

fn is_neck(name: &str) -> bool {
    let k = key(name);
    k == "neck" || k == "jbipcneck" || k.ends_with("neck")
}

/// `Some(true)` for a left eye's name, `Some(false)` for a right one's.
fn eye_side(name: &str) -> Option<bool> {
    match key(name).as_str() {
        "eyel" | "lefteye" | "eyeleft" | "jadjlfaceeye" => Some(true),
        "eyer" | "righteye" | "eyeright" | "jadjrfaceeye" => Some(false),
        _ => None,
    }
}

fn node_name(builder: &GlbBuilder, node: usize) -> String {
    builder
        .json
        .get("nodes")
        .and_then(|n| n[node]["name"].as_str())
        .unwrap_or_default()
        .to_string()
}

/// A node's rest rotation; `None` where it is given as a matrix (not animatable by TRS channels).
fn rest_rotation(node: &Value) -> Option<Quat> {
    if node.get("matrix").is_some() {
        return None;
    }
    Some(match node["rotation"].as_array() {
        Some(q) if q.len() == 4 => {
            let c = |i: usize| q[i].as_f64().unwrap_or(0.0) as f32;
            Quat::from_xyzw(c(0), c(1), c(2), c(3))
        }
        _ => Quat::IDENTITY,
    })
}

fn has_translation(node: &Value) -> bool {
    node["translation"]
        .as_array()
        .is_some_and(|t| t.iter().any(|v| v.as_f64().unwrap_or(0.0) != 0.0))
}

/// Puts `node` under a new pivot at `pivot` (in its parent's space): pivot → turning node →
/// offset back → `node`. Returns the turning node.
fn wrap_in_pivot(builder: &mut GlbBuilder, node: usize, pivot: Vec3, name: &str) -> usize {
    let offset = builder.push(
        "nodes",
        json!({"name": format!("{name}_offset"), "translation": (-pivot).to_array(), "children": [node]}),
    );
    let turning = builder.push("nodes", json!({"name": name, "children": [offset]}));
    let outer = builder.push(
        "nodes",
        json!({"name": format!("{name}_pivot"), "translation": pivot.to_array(), "children": [turning]}),
    );
    // Whoever held `node` now holds the pivot.
    for n in builder.array_mut("nodes").iter_mut().take(offset) {
        if let Some(children) = n.get_mut("children").and_then(Value::as_array_mut) {
            for c in children
                .iter_mut()
                .filter(|c| c.as_u64() == Some(node as u64))
            {
                *c = json!(outer);
            }
        }
    }
    for scene in builder.array_mut("scenes") {
        if let Some(roots) = scene.get_mut("nodes").and_then(Value::as_array_mut) {
            for r in roots.iter_mut().filter(|r| r.as_u64() == Some(node as u64)) {
                *r = json!(outer);
            }
        }
    }
    turning
}

/// Adds a rotation channel per `(node, rotations)` to animation `animation` (keys at `fps`).
fn add_rotation_channels(
    builder: &mut GlbBuilder,
    animation: usize,
    fps: f32,
    channels: &[(usize, Vec<Quat>)],
) {
    let Some((_, first)) = channels.first() else {
        return;
    };
    let times: Vec<f32> = (0..first.len()).map(|i| i as f32 / fps).collect();
    let input = builder.push_scalars(&times);
    for (node, rotations) in channels {
        let bytes: Vec<u8> = rotations
            .iter()
            .flat_map(|q| q.to_array())
            .flat_map(f32::to_le_bytes)
            .collect();
        let view = builder.push_view(&bytes, None);
        let output = builder.push(
            "accessors",
            json!({"bufferView": view, "componentType": 5126, "count": rotations.len(), "type": "VEC4"}),
        );
        let anim = &mut builder.array_mut("animations")[animation];
        let samplers = anim["samplers"].as_array_mut().map_or(0, |s| {
            s.push(json!({"input": input, "output": output, "interpolation": "LINEAR"}));
            s.len() - 1
        });
        if let Some(c) = anim["channels"].as_array_mut() {
            c.push(json!({"sampler": samplers, "target": {"node": node, "path": "rotation"}}));
        }
    }
}

/// Adds the head and eye rotations of `motion` to animation `animation` of `builder` (made from
/// `file`, whose meshes give the pivots). Returns what was driven and what was not, in words.
pub fn add_head_and_eyes(
    builder: &mut GlbBuilder,
    file: &GltfFile,
    animation: usize,
    fps: f32,
    motion: &[MotionFrame],
) -> Result<Vec<String>> {
    let mut notes = Vec::new();
    let nodes = builder
        .json
        .get("nodes")
        .and_then(Value::as_array)
        .cloned()
        .unwrap_or_default();
    // (A skinned mesh's own node transform is ignored by glTF: never the head.)
    let named = |test: fn(&str) -> bool| {
        (0..nodes.len()).find(|&i| {
            nodes[i].get("skin").is_none() && nodes[i]["name"].as_str().is_some_and(test)
        })
    };
    let mut channels = Vec::new();
    let head_turn = |delta: &dyn Fn(&MotionFrame) -> Quat, rest: Quat| -> Vec<Quat> {
        motion.iter().map(|m| rest * delta(m)).collect()
    };
    let head_delta = |m: &MotionFrame| Quat::from_mat3(&head_rotation(m));
    match named(is_head).or_else(|| named(is_neck)) {
        Some(head) => match rest_rotation(&nodes[head]) {
            Some(rest) => {
                channels.push((head, head_turn(&head_delta, rest)));
                notes.push(format!("head motion on node {}", node_name(builder, head)));
            }
            None => notes.push(format!(
                "head node {} has a matrix transform: head motion left out",
                node_name(builder, head)
            )),
        },
        None if file.document.skins().len() == 0
            && file
                .document
                .nodes()
                .all(|n| n.mesh().is_some() && n.children().len() == 0) =>
        {
            let positions: Vec<[f32; 3]> = file
                .document
                .meshes()
                .filter(|m| {
                    m.primitives()
                        .next()
                        .is_some_and(|p| p.morph_targets().len() > 0)
                })
                .take(1)
                .map(|m| file.mesh_geometry(&m).map(|g| g.positions))
                .collect::<Result<Vec<_>>>()?
                .concat();
            if positions.is_empty() {
                return Err(GdpError::Export(
                    "no morphed mesh to place the neck by".into(),
                ));
            }
            // The first scene's roots (a file without a scene: every node, all being roots here).
            let scenes = builder.array_mut("scenes");
            if scenes.is_empty() {
                scenes.push(json!({"nodes": (0..nodes.len()).collect::<Vec<_>>()}));
            }
            let roots: Vec<usize> = scenes[0]["nodes"]
                .as_array()
                .map(|r| {
                    r.iter()
                        .filter_map(|v| v.as_u64().map(|v| v as usize))
                        .collect()
                })
                .unwrap_or_default();
            let holder = builder.push("nodes", json!({"name": "gdp_scene", "children": roots}));
            builder.array_mut("scenes")[0]["nodes"] = json!([holder]);
            let turning = wrap_in_pivot(
                builder,
                holder,
                neck_pivot(positions.into_iter()),
                "gdp_head",
            );
            channels.push((turning, head_turn(&head_delta, Quat::IDENTITY)));
            notes.push("head motion on a pivot at the top of the neck (no head node)".into());
        }
        None => notes.push(format!(
            "{}: no node named head or neck: head motion left out",
            file.path.display()
        )),
    }
    let eye_delta = |m: &MotionFrame| Quat::from_euler(EulerRot::YXZ, m.gaze[0], m.gaze[1], 0.0);
    for (i, node) in nodes.iter().enumerate() {
        let Some(name) = node["name"].as_str() else {
            continue;
        };
        if eye_side(name).is_none() {
            continue;
        }
        let Some(rest) = rest_rotation(node) else {
            continue;
        };
        let turning = match (has_translation(node), node["mesh"].as_u64()) {
            (false, Some(mesh)) => {
                let Some(mesh) = file.document.meshes().nth(mesh as usize) else {
                    continue;
                };
                let p = file.mesh_geometry(&mesh)?.positions;
                let centre =
                    p.iter().fold(Vec3::ZERO, |a, &v| a + Vec3::from(v)) / p.len().max(1) as f32;
                wrap_in_pivot(builder, i, centre, &format!("gdp_{name}"))
            }
            _ => i,
        };
        let base = if turning == i { rest } else { Quat::IDENTITY };
        channels.push((turning, head_turn(&eye_delta, base)));
        notes.push(format!("gaze on node {name}"));
    }
    add_rotation_channels(builder, animation, fps, &channels);
    Ok(notes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn head_neck_and_eye_names_in_the_usual_spellings() {
        for n in [
            "head",
            "Head",
            "mixamorig:Head",
            "J_Bip_C_Head",
            "Armature|head",
        ] {
            assert!(is_head(n), "{n}");
        }
        for n in ["forehead", "HeadTop_End_extra_long", "eye_L"] {
            assert!(!is_head(n), "{n}");
        }
        assert!(is_neck("mixamorig:Neck") && is_neck("J_Bip_C_Neck"));
        assert_eq!(eye_side("eye_L"), Some(true));
        assert_eq!(eye_side("RightEye"), Some(false));
        assert_eq!(eye_side("eyelash_L"), None);
    }
}

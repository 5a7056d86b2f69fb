//! A rig written as a `.glb`: the neutral mesh, its morph targets (names in `mesh.extras.targetNames`),
//! and optionally an animation whose `weights` channel has a key per frame.

use std::path::Path;

use ndarray::Array2;
use serde_json::json;

use super::glb_builder::{GlbBuilder, ARRAY_BUFFER};
use crate::atomic::write_atomically;
use crate::error::{GdpError, Result};
use crate::mesh::vertex_normals;
use crate::rig::Rig;

/// A light skin tone (linear RGB) for meshes we make.
const SKIN: [f32; 4] = [0.80, 0.58, 0.48, 1.0];

/// Adds an animation named `name` with one linear `weights` channel per `(node, [T, K] weights)`.
pub fn add_weights_animation(
    builder: &mut GlbBuilder,
    name: &str,
    fps: f32,
    channels: &[(usize, Array2<f32>)],
) -> Result<usize> {
    let frames = channels.first().map_or(0, |(_, w)| w.nrows());
    if frames == 0 {
        return Err(GdpError::Export(
            "an animation needs at least one frame".into(),
        ));
    }
    let times: Vec<f32> = (0..frames).map(|i| i as f32 / fps).collect();
    let input = builder.push_scalars(&times);
    let (mut samplers, mut targets) = (Vec::new(), Vec::new());
    for (i, (node, weights)) in channels.iter().enumerate() {
        let values: Vec<f32> = weights.iter().copied().collect();
        let bytes: Vec<u8> = values.iter().flat_map(|x| x.to_le_bytes()).collect();
        let view = builder.push_view(&bytes, None);
        let output = builder.push("accessors", json!({"bufferView": view, "componentType": 5126, "count": values.len(), "type": "SCALAR"}));
        samplers.push(json!({"input": input, "output": output, "interpolation": "LINEAR"}));
        targets.push(json!({"sampler": i, "target": {"node": node, "path": "weights"}}));
    }
    Ok(builder.push(
        "animations",
        json!({"name": name, "samplers": samplers, "channels": targets}),
    ))
}

/// Writes `rig` (positions in metres, as glTF wants them) to `path`; with `animation` = `(fps,
/// [T, K] weights)`, adds it as the animation "speech".
pub fn write_rig_glb(rig: &Rig, animation: Option<(f32, &Array2<f32>)>, path: &Path) -> Result<()> {
    let mut b = GlbBuilder::new();
    let position = b.push_vec3(&rig.neutral, Some(ARRAY_BUFFER));
    let normal = b.push_vec3(
        &vertex_normals(&rig.neutral, &rig.triangles),
        Some(ARRAY_BUFFER),
    );
    let indices = b.push_indices(&rig.triangles);
    let targets: Vec<_> = rig
        .targets
        .iter()
        .map(|t| json!({"POSITION": b.push_vec3(&t.deltas, Some(ARRAY_BUFFER))}))
        .collect();
    b.push("materials", json!({"name": "skin", "pbrMetallicRoughness": {"baseColorFactor": SKIN, "metallicFactor": 0.0, "roughnessFactor": 0.6}}));
    let mut mesh = json!({
        "name": rig.name,
        "primitives": [{"attributes": {"POSITION": position, "NORMAL": normal}, "indices": indices, "material": 0}],
    });
    if !targets.is_empty() {
        mesh["primitives"][0]["targets"] = json!(targets);
        mesh["weights"] = json!(vec![0.0; targets.len()]);
        mesh["extras"] = json!({"targetNames": rig.names()});
    }
    let mesh = b.push("meshes", mesh);
    let node = b.push("nodes", json!({"name": rig.name, "mesh": mesh}));
    b.push("scenes", json!({"nodes": [node]}));
    b.json.insert("scene".into(), json!(0));
    if let Some((fps, weights)) = animation {
        if weights.ncols() != rig.targets.len() {
            return Err(GdpError::Export(format!(
                "{} weight columns for a rig of {} targets",
                weights.ncols(),
                rig.targets.len()
            )));
        }
        add_weights_animation(&mut b, "speech", fps, &[(node, weights.clone())])?;
    }
    let bytes = b.to_bytes()?;
    write_atomically(path, |w| std::io::Write::write_all(w, &bytes))
}

//! A glTF 2.0 file (`.glb`, or `.gltf` with its buffers embedded or beside it) read into memory, and
//! the geometry of its meshes: positions, triangles and named morph targets.

use std::path::{Path, PathBuf};

use base64::Engine;

use crate::error::{GdpError, Result};

/// The parsed document and the bytes of each of its buffers.
pub struct GltfFile {
    pub document: gltf::Document,
    pub buffers: Vec<Vec<u8>>,
    pub path: PathBuf,
}

/// One morph target of a mesh: its name and a displacement per vertex.
#[derive(Debug, Clone, PartialEq)]
pub struct MorphTarget {
    pub name: String,
    /// `[N]` displacements, in the file's units.
    pub deltas: Vec<[f32; 3]>,
}

/// A mesh's triangle primitives joined into one vertex list.
#[derive(Debug, Clone, PartialEq)]
pub struct MeshGeometry {
    pub name: String,
    pub positions: Vec<[f32; 3]>,
    pub triangles: Vec<[u32; 3]>,
    pub targets: Vec<MorphTarget>,
    /// The base colour of the first primitive's material (linear RGBA), if it has one.
    pub base_color: Option<[f32; 4]>,
    /// The image index of that material's base colour texture, if it has one.
    pub base_color_texture: Option<usize>,
    /// `[N]` TEXCOORD_0 (zeros for primitives without), when any primitive has them.
    pub uvs: Option<Vec<[f32; 2]>>,
    /// `[N]` COLOR_0 as linear RGB (white for primitives without), when any primitive has them.
    pub colors: Option<Vec<[f32; 3]>>,
}

/// `gltf::Gltf::from_slice`, whose validation indexes without checking in places (gltf-json 1.4.1
/// panics on a POSITION accessor index past the accessors): such a panic becomes an error about the file.
pub(crate) fn parse_gltf(path: &Path, bytes: &[u8]) -> Result<gltf::Gltf> {
    match std::panic::catch_unwind(|| gltf::Gltf::from_slice(bytes)) {
        Ok(parsed) => parsed.map_err(|e| gltf_error(path, e)),
        Err(_) => Err(gltf_error(
            path,
            "malformed glTF: an index points past the array it indexes",
        )),
    }
}

pub(crate) fn gltf_error(path: &Path, msg: impl std::fmt::Display) -> GdpError {
    GdpError::Gltf {
        path: path.to_path_buf(),
        msg: msg.to_string(),
    }
}

impl GltfFile {
    pub fn read(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let bytes = std::fs::read(path).map_err(|e| GdpError::io(path, e))?;
        let gltf = parse_gltf(path, &bytes)?;
        let mut buffers = Vec::new();
        for buffer in gltf.document.buffers() {
            let data = match buffer.source() {
                gltf::buffer::Source::Bin => gltf.blob.clone().ok_or_else(|| {
                    gltf_error(
                        path,
                        "buffer 0 refers to a BIN chunk the file does not have",
                    )
                })?,
                gltf::buffer::Source::Uri(uri) => read_uri(path, uri)?,
            };
            if data.len() < buffer.length() {
                return Err(gltf_error(
                    path,
                    format!(
                        "buffer {} holds {} bytes, its byteLength says {}",
                        buffer.index(),
                        data.len(),
                        buffer.length()
                    ),
                ));
            }
            buffers.push(data);
        }
        Ok(Self {
            document: gltf.document,
            buffers,
            path: path.to_path_buf(),
        })
    }

    /// The encoded bytes (PNG or JPEG) of image `index`.
    pub fn image_bytes(&self, index: usize) -> Result<Vec<u8>> {
        let image = self
            .document
            .images()
            .nth(index)
            .ok_or_else(|| gltf_error(&self.path, format!("no image {index}")))?;
        match image.source() {
            gltf::image::Source::View { view, .. } => {
                let buffer = self
                    .buffers
                    .get(view.buffer().index())
                    .ok_or_else(|| gltf_error(&self.path, "an image in a missing buffer"))?;
                buffer
                    .get(view.offset()..view.offset() + view.length())
                    .map(<[u8]>::to_vec)
                    .ok_or_else(|| {
                        gltf_error(&self.path, format!("image {index} runs past its buffer"))
                    })
            }
            gltf::image::Source::Uri { uri, .. } => read_uri(&self.path, uri),
        }
    }

    /// The geometry of mesh `mesh`: every triangle primitive, vertices concatenated in order.
    pub fn mesh_geometry(&self, mesh: &gltf::Mesh) -> Result<MeshGeometry> {
        let path = &self.path;
        let names = target_names(mesh);
        let mut geometry = MeshGeometry {
            name: mesh.name().unwrap_or("mesh").to_string(),
            positions: Vec::new(),
            triangles: Vec::new(),
            targets: Vec::new(),
            base_color: None,
            base_color_texture: None,
            uvs: None,
            colors: None,
        };
        for primitive in mesh.primitives() {
            if primitive.mode() != gltf::mesh::Mode::Triangles {
                continue;
            }
            let reader = primitive.reader(|b| self.buffers.get(b.index()).map(Vec::as_slice));
            let positions: Vec<[f32; 3]> = reader
                .read_positions()
                .ok_or_else(|| {
                    gltf_error(
                        path,
                        format!("mesh `{}` has a primitive without POSITION", geometry.name),
                    )
                })?
                .collect();
            let offset = geometry.positions.len() as u32;
            let indices: Vec<u32> = match reader.read_indices() {
                Some(i) => i.into_u32().collect(),
                None => (0..positions.len() as u32).collect(),
            };
            if let Some(bad) = indices.iter().find(|&&i| i as usize >= positions.len()) {
                return Err(gltf_error(
                    path,
                    format!(
                        "mesh `{}`: index {bad} past its {} vertices",
                        geometry.name,
                        positions.len()
                    ),
                ));
            }
            geometry.triangles.extend(
                indices
                    .chunks_exact(3)
                    .map(|t| [t[0] + offset, t[1] + offset, t[2] + offset]),
            );
            let targets: Vec<Vec<[f32; 3]>> = reader
                .read_morph_targets()
                .map(|(p, _, _)| {
                    p.map(|p| p.collect())
                        .unwrap_or_else(|| vec![[0.0; 3]; positions.len()])
                })
                .collect();
            if let Some(uvs) = reader.read_tex_coords(0) {
                let all = geometry
                    .uvs
                    .get_or_insert_with(|| vec![[0.0; 2]; geometry.positions.len()]);
                all.extend(uvs.into_f32());
            } else if let Some(all) = &mut geometry.uvs {
                all.extend(std::iter::repeat_n([0.0; 2], positions.len()));
            }
            if let Some(colors) = reader.read_colors(0) {
                let all = geometry
                    .colors
                    .get_or_insert_with(|| vec![[1.0; 3]; geometry.positions.len()]);
                all.extend(colors.into_rgb_f32());
            } else if let Some(all) = &mut geometry.colors {
                all.extend(std::iter::repeat_n([1.0; 3], positions.len()));
            }
            if geometry.positions.is_empty() {
                let pbr = primitive.material().pbr_metallic_roughness();
                geometry.base_color_texture = pbr
                    .base_color_texture()
                    .map(|t| t.texture().source().index());
                geometry.targets = targets
                    .into_iter()
                    .enumerate()
                    .map(|(i, deltas)| MorphTarget {
                        name: names
                            .get(i)
                            .cloned()
                            .unwrap_or_else(|| format!("target{i}")),
                        deltas,
                    })
                    .collect();
                geometry.base_color = primitive.material().index().map(|_| {
                    primitive
                        .material()
                        .pbr_metallic_roughness()
                        .base_color_factor()
                });
            } else if targets.len() != geometry.targets.len() {
                return Err(gltf_error(
                    path,
                    format!(
                        "mesh `{}`: its primitives have different numbers of morph targets",
                        geometry.name
                    ),
                ));
            } else {
                for (target, deltas) in geometry.targets.iter_mut().zip(targets) {
                    target.deltas.extend(deltas);
                }
            }
            geometry.positions.extend(positions);
        }
        if geometry.positions.is_empty() {
            return Err(gltf_error(
                path,
                format!("mesh `{}` has no triangles", geometry.name),
            ));
        }
        Ok(geometry)
    }
}

/// `mesh.extras.targetNames`, the convention Blender, three.js and Babylon read and write.
pub fn target_names(mesh: &gltf::Mesh) -> Vec<String> {
    mesh.extras()
        .as_ref()
        .and_then(|raw| serde_json::from_str::<serde_json::Value>(raw.get()).ok())
        .and_then(|v| v.get("targetNames").and_then(|n| n.as_array()).cloned())
        .map(|names| {
            names
                .iter()
                .map(|n| n.as_str().unwrap_or_default().to_string())
                .collect()
        })
        .unwrap_or_default()
}

/// The bytes a buffer or image URI names: a base64 `data:` URI, or a file beside the glTF.
pub(crate) fn read_uri(path: &Path, uri: &str) -> Result<Vec<u8>> {
    if let Some(rest) = uri.strip_prefix("data:") {
        let (_, data) = rest
            .split_once(";base64,")
            .ok_or_else(|| gltf_error(path, "a data: URI that is not base64"))?;
        return base64::engine::general_purpose::STANDARD
            .decode(data)
            .map_err(|e| gltf_error(path, format!("bad base64 in a data: URI: {e}")));
    }
    let file = path
        .parent()
        .unwrap_or(Path::new("."))
        .join(uri.replace("%20", " "));
    std::fs::read(&file).map_err(|e| GdpError::io(&file, e))
}

//! Writing glTF 2.0 binaries: a JSON document and one BIN buffer that accessors are appended to.
//! Starts empty, or from an existing `.glb`/`.gltf` whose every other part it keeps as it was.

use std::path::Path;

use serde_json::{json, Map, Value};

use crate::error::{GdpError, Result};
use crate::rig::gltf_file::{gltf_error, parse_gltf, read_uri};

const GLB_MAGIC: &[u8; 4] = b"glTF";
/// `bufferView.target` of vertex attributes and of indices.
pub const ARRAY_BUFFER: u32 = 34962;
pub const ELEMENT_ARRAY_BUFFER: u32 = 34963;
const FLOAT: u32 = 5126;
const UNSIGNED_INT: u32 = 5125;

/// A glTF document being built, its binary data in buffer 0.
#[derive(Debug, Clone, PartialEq)]
pub struct GlbBuilder {
    pub json: Map<String, Value>,
    bin: Vec<u8>,
}

impl GlbBuilder {
    pub fn new() -> Self {
        let mut json = Map::new();
        json.insert(
            "asset".into(),
            json!({"version": "2.0", "generator": concat!("gdp ", env!("CARGO_PKG_VERSION"))}),
        );
        Self {
            json,
            bin: Vec::new(),
        }
    }

    /// An existing file, to add to. Buffers a `.gltf` keeps in other files or `data:` URIs, and
    /// images it keeps beside it, are moved into the one BIN buffer so that the result is one file.
    pub fn from_file(path: &Path) -> Result<Self> {
        let bytes = std::fs::read(path).map_err(|e| GdpError::io(path, e))?;
        let (json_bytes, blob) = if bytes.starts_with(GLB_MAGIC) {
            let glb = gltf::binary::Glb::from_slice(&bytes).map_err(|e| gltf_error(path, e))?;
            (glb.json.into_owned(), glb.bin.map(|b| b.into_owned()))
        } else {
            (bytes, None)
        };
        // Validate with the gltf crate first: everything below may then index without checks failing.
        parse_gltf(path, &json_bytes)?;
        let json: Map<String, Value> =
            serde_json::from_slice(&json_bytes).map_err(|e| gltf_error(path, e))?;
        let mut builder = Self {
            json,
            bin: Vec::new(),
        };
        builder.merge_buffers(path, blob)?;
        builder.embed_images(path)?;
        Ok(builder)
    }

    /// Joins every buffer into buffer 0, rebasing the buffer views.
    fn merge_buffers(&mut self, path: &Path, blob: Option<Vec<u8>>) -> Result<()> {
        let buffers = self
            .json
            .get("buffers")
            .and_then(Value::as_array)
            .cloned()
            .unwrap_or_default();
        let mut offsets = Vec::new();
        for buffer in &buffers {
            let data = match buffer.get("uri").and_then(Value::as_str) {
                Some(uri) => read_uri(path, uri)?,
                None => blob
                    .clone()
                    .ok_or_else(|| gltf_error(path, "a buffer without uri and no BIN chunk"))?,
            };
            self.align();
            offsets.push(self.bin.len());
            let length = buffer
                .get("byteLength")
                .and_then(Value::as_u64)
                .unwrap_or(data.len() as u64) as usize;
            self.bin.extend_from_slice(&data[..length.min(data.len())]);
        }
        for view in self.array_mut("bufferViews") {
            let index = view.get("buffer").and_then(Value::as_u64).unwrap_or(0) as usize;
            let offset = view.get("byteOffset").and_then(Value::as_u64).unwrap_or(0) as usize
                + offsets.get(index).copied().unwrap_or(0);
            view["buffer"] = json!(0);
            view["byteOffset"] = json!(offset);
        }
        Ok(())
    }

    fn embed_images(&mut self, path: &Path) -> Result<()> {
        let images = self
            .json
            .get("images")
            .and_then(Value::as_array)
            .cloned()
            .unwrap_or_default();
        for (i, image) in images.iter().enumerate() {
            let Some(uri) = image.get("uri").and_then(Value::as_str) else {
                continue;
            };
            let mime = if uri.to_ascii_lowercase().ends_with(".png")
                || uri.starts_with("data:image/png")
            {
                "image/png"
            } else {
                "image/jpeg"
            };
            let data = read_uri(path, uri)?;
            let view = self.push_view(&data, None);
            let image = &mut self.array_mut("images")[i];
            let object = image
                .as_object_mut()
                .ok_or_else(|| gltf_error(path, "an image that is not an object"))?;
            object.remove("uri");
            object.insert("bufferView".into(), json!(view));
            object.insert("mimeType".into(), json!(mime));
        }
        Ok(())
    }

    /// The array `name` of the root object (created when missing).
    pub fn array_mut(&mut self, name: &str) -> &mut Vec<Value> {
        let entry = self.json.entry(name).or_insert_with(|| json!([]));
        if !entry.is_array() {
            *entry = json!([]);
        }
        entry.as_array_mut().expect("made an array above")
    }

    /// Appends `value` to the root array `name`; returns its index.
    pub fn push(&mut self, name: &str, value: Value) -> usize {
        let array = self.array_mut(name);
        array.push(value);
        array.len() - 1
    }

    fn align(&mut self) {
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
    }

    /// A buffer view over `bytes`; returns its index.
    pub fn push_view(&mut self, bytes: &[u8], target: Option<u32>) -> usize {
        self.align();
        let mut view =
            json!({"buffer": 0, "byteOffset": self.bin.len(), "byteLength": bytes.len()});
        if let Some(t) = target {
            view["target"] = json!(t);
        }
        self.bin.extend_from_slice(bytes);
        self.push("bufferViews", view)
    }

    /// A FLOAT accessor of `VEC3` (with its min and max, which glTF requires for positions).
    pub fn push_vec3(&mut self, data: &[[f32; 3]], target: Option<u32>) -> usize {
        let (mut lo, mut hi) = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);
        for v in data {
            for c in 0..3 {
                lo[c] = lo[c].min(v[c]);
                hi[c] = hi[c].max(v[c]);
            }
        }
        let bytes: Vec<u8> = data
            .iter()
            .flatten()
            .flat_map(|x| x.to_le_bytes())
            .collect();
        let view = self.push_view(&bytes, target);
        self.push("accessors", json!({"bufferView": view, "componentType": FLOAT, "count": data.len(), "type": "VEC3", "min": lo, "max": hi}))
    }

    /// A FLOAT `SCALAR` accessor with min and max (animation inputs need them).
    pub fn push_scalars(&mut self, data: &[f32]) -> usize {
        let lo = data.iter().copied().fold(f32::INFINITY, f32::min);
        let hi = data.iter().copied().fold(f32::NEG_INFINITY, f32::max);
        let bytes: Vec<u8> = data.iter().flat_map(|x| x.to_le_bytes()).collect();
        let view = self.push_view(&bytes, None);
        self.push("accessors", json!({"bufferView": view, "componentType": FLOAT, "count": data.len(), "type": "SCALAR", "min": [lo], "max": [hi]}))
    }

    /// An UNSIGNED_INT index accessor.
    pub fn push_indices(&mut self, triangles: &[[u32; 3]]) -> usize {
        let bytes: Vec<u8> = triangles
            .iter()
            .flatten()
            .flat_map(|x| x.to_le_bytes())
            .collect();
        let view = self.push_view(&bytes, Some(ELEMENT_ARRAY_BUFFER));
        self.push("accessors", json!({"bufferView": view, "componentType": UNSIGNED_INT, "count": triangles.len() * 3, "type": "SCALAR"}))
    }

    /// The `.glb` bytes: header, JSON chunk (space-padded), BIN chunk (zero-padded), as the gltf
    /// crate writes them.
    pub fn to_bytes(mut self) -> Result<Vec<u8>> {
        self.align();
        if self.bin.is_empty() {
            self.json.remove("buffers");
        } else {
            self.json
                .insert("buffers".into(), json!([{"byteLength": self.bin.len()}]));
        }
        let text = serde_json::to_vec(&self.json)
            .map_err(|e| GdpError::Export(format!("glTF JSON: {e}")))?;
        // The container's length fields are 32-bit; the gltf crate would wrap past 4 GiB.
        let chunk = |len: usize| 8 + len.next_multiple_of(4);
        let total = 12
            + chunk(text.len())
            + if self.bin.is_empty() {
                0
            } else {
                chunk(self.bin.len())
            };
        let length = u32::try_from(total)
            .map_err(|_| GdpError::Export("the glb would pass 4 GiB".into()))?;
        let glb = gltf::binary::Glb {
            header: gltf::binary::Header {
                magic: *GLB_MAGIC,
                version: 2,
                length,
            },
            json: text.into(),
            bin: (!self.bin.is_empty()).then_some(self.bin.into()),
        };
        glb.to_vec()
            .map_err(|e| GdpError::Export(format!("writing the glb: {e}")))
    }
}

impl Default for GlbBuilder {
    fn default() -> Self {
        Self::new()
    }
}

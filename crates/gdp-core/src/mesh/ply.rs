//! PLY reading: ASCII and binary little-endian, vertex positions and (triangulated) faces; any
//! other element or property is read past.

use std::path::Path;

use crate::error::{GdpError, Result};

#[derive(Debug, Clone, Copy)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn parse(name: &str) -> Option<Self> {
        Some(match name {
            "char" | "int8" => Self::I8,
            "uchar" | "uint8" => Self::U8,
            "short" | "int16" => Self::I16,
            "ushort" | "uint16" => Self::U16,
            "int" | "int32" => Self::I32,
            "uint" | "uint32" => Self::U32,
            "float" | "float32" => Self::F32,
            "double" | "float64" => Self::F64,
            _ => return None,
        })
    }

    fn size(self) -> usize {
        match self {
            Self::I8 | Self::U8 => 1,
            Self::I16 | Self::U16 => 2,
            Self::I32 | Self::U32 | Self::F32 => 4,
            Self::F64 => 8,
        }
    }
}

#[derive(Debug)]
enum Property {
    Scalar {
        name: String,
        ty: Scalar,
    },
    List {
        name: String,
        count: Scalar,
        item: Scalar,
    },
}

#[derive(Debug)]
struct Element {
    name: String,
    count: usize,
    properties: Vec<Property>,
}

/// Reads scalars from the body, ASCII tokens or little-endian bytes.
enum Body<'a> {
    Ascii(std::str::SplitAsciiWhitespace<'a>),
    Binary { bytes: &'a [u8], pos: usize },
}

impl Body<'_> {
    fn read(&mut self, ty: Scalar) -> std::result::Result<f64, String> {
        match self {
            Body::Ascii(tokens) => {
                let tok = tokens.next().ok_or("the file ends early")?;
                tok.parse::<f64>()
                    .map_err(|_| format!("`{tok}` is not a number"))
            }
            Body::Binary { bytes, pos } => {
                let n = ty.size();
                let b = bytes.get(*pos..*pos + n).ok_or("the file ends early")?;
                *pos += n;
                Ok(match ty {
                    Scalar::I8 => b[0] as i8 as f64,
                    Scalar::U8 => b[0] as f64,
                    Scalar::I16 => i16::from_le_bytes([b[0], b[1]]) as f64,
                    Scalar::U16 => u16::from_le_bytes([b[0], b[1]]) as f64,
                    Scalar::I32 => i32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
                    Scalar::U32 => u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
                    Scalar::F32 => f32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
                    Scalar::F64 => {
                        f64::from_le_bytes([b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7]])
                    }
                })
            }
        }
    }
}

const END_HEADER: &[u8] = b"end_header";

pub(super) fn parse(path: &Path, bytes: &[u8]) -> Result<super::MeshData> {
    let fail = |msg: String| GdpError::Mesh {
        path: path.to_path_buf(),
        msg,
    };
    if !bytes.starts_with(b"ply") {
        return Err(fail("not a PLY file (no `ply` magic)".into()));
    }
    let header_end = bytes
        .windows(END_HEADER.len())
        .position(|w| w == END_HEADER)
        .ok_or_else(|| fail("no `end_header` line".into()))?;
    let mut body_start = header_end + END_HEADER.len();
    while body_start < bytes.len() && bytes[body_start] != b'\n' {
        body_start += 1;
    }
    body_start += 1;
    let header =
        std::str::from_utf8(&bytes[..header_end]).map_err(|_| fail("header is not text".into()))?;

    let mut format = None;
    let mut elements: Vec<Element> = Vec::new();
    for line in header.lines().skip(1) {
        let t: Vec<&str> = line.split_whitespace().collect();
        match t.as_slice() {
            ["format", f, _] => format = Some(f.to_string()),
            ["element", name, count] => elements.push(Element {
                name: name.to_string(),
                count: count
                    .parse()
                    .map_err(|_| fail(format!("bad element count in `{line}`")))?,
                properties: Vec::new(),
            }),
            ["property", "list", count, item, name] => {
                let el = elements
                    .last_mut()
                    .ok_or_else(|| fail(format!("`{line}` before any element")))?;
                let (count, item) = Scalar::parse(count)
                    .zip(Scalar::parse(item))
                    .ok_or_else(|| fail(format!("unknown type in `{line}`")))?;
                el.properties.push(Property::List {
                    name: name.to_string(),
                    count,
                    item,
                });
            }
            ["property", ty, name] => {
                let el = elements
                    .last_mut()
                    .ok_or_else(|| fail(format!("`{line}` before any element")))?;
                let ty =
                    Scalar::parse(ty).ok_or_else(|| fail(format!("unknown type in `{line}`")))?;
                el.properties.push(Property::Scalar {
                    name: name.to_string(),
                    ty,
                });
            }
            ["comment", ..] | ["obj_info", ..] | [] => {}
            _ => return Err(fail(format!("unexpected header line `{line}`"))),
        }
    }
    let body_bytes = bytes.get(body_start..).unwrap_or_default();
    let mut body = match format.as_deref() {
        Some("ascii") => Body::Ascii(
            std::str::from_utf8(body_bytes)
                .map_err(|_| fail("ASCII body is not text".into()))?
                .split_ascii_whitespace(),
        ),
        Some("binary_little_endian") => Body::Binary {
            bytes: body_bytes,
            pos: 0,
        },
        Some(other) => {
            return Err(fail(format!(
                "format `{other}` is not supported (use ascii or binary_little_endian)"
            )))
        }
        None => return Err(fail("no `format` line".into())),
    };

    let mut vertices = Vec::new();
    let mut triangles = Vec::new();
    for el in &elements {
        let xyz_slots: Vec<Option<usize>> = el
            .properties
            .iter()
            .map(|p| match p {
                Property::Scalar { name, .. } => ["x", "y", "z"].iter().position(|c| c == name),
                Property::List { .. } => None,
            })
            .collect();
        if el.name == "vertex" && (0..3).any(|c| !xyz_slots.contains(&Some(c))) {
            return Err(fail("vertex element lacks x, y or z".into()));
        }
        for item in 0..el.count {
            let ctx = |msg: String| fail(format!("{} {item}: {msg}", el.name));
            let mut xyz = [0.0f32; 3];
            for (p, slot) in el.properties.iter().zip(&xyz_slots) {
                match p {
                    Property::Scalar { ty, .. } => {
                        let v = body.read(*ty).map_err(ctx)?;
                        if let Some(c) = slot {
                            xyz[*c] = v as f32;
                        }
                    }
                    Property::List {
                        name,
                        count,
                        item: ty,
                    } => {
                        let n = body.read(*count).map_err(ctx)? as usize;
                        let mut corners = Vec::with_capacity(n);
                        for _ in 0..n {
                            corners.push(body.read(*ty).map_err(ctx)?);
                        }
                        let is_face = el.name == "face"
                            && (name == "vertex_indices" || name == "vertex_index");
                        if is_face {
                            if n < 3 {
                                return Err(ctx(format!("face with {n} corners")));
                            }
                            if let Some(c) = corners.iter().find(|&&c| c < 0.0 || c.fract() != 0.0)
                            {
                                return Err(ctx(format!("bad vertex index {c}")));
                            }
                            let corners: Vec<u32> = corners.iter().map(|&c| c as u32).collect();
                            for k in 1..n - 1 {
                                triangles.push([corners[0], corners[k], corners[k + 1]]);
                            }
                        }
                    }
                }
            }
            if el.name == "vertex" {
                if xyz.iter().any(|c| !c.is_finite()) {
                    return Err(ctx(format!("non-finite position {xyz:?}")));
                }
                vertices.push(xyz);
            }
        }
    }
    if let Some(bad) = triangles
        .iter()
        .flatten()
        .find(|&&i| i as usize >= vertices.len())
    {
        return Err(fail(format!(
            "face refers to vertex {bad} but there are {} vertices",
            vertices.len()
        )));
    }
    Ok((vertices, triangles))
}

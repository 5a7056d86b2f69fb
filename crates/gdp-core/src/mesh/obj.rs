//! Wavefront OBJ reading (positions and faces).
//!
//! Not `tobj`: it renumbers vertices in the order faces first use them, which would break the
//! vertex correspondence between a template and the model's output layer.

use std::path::Path;

use crate::error::{GdpError, Result};

pub(super) fn parse(path: &Path, text: &str) -> Result<super::MeshData> {
    let fail = |line: usize, msg: String| GdpError::Mesh {
        path: path.to_path_buf(),
        msg: format!("line {line}: {msg}"),
    };
    let mut vertices = Vec::new();
    let mut triangles = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let lineno = i + 1;
        let mut tokens = line.split_whitespace();
        match tokens.next() {
            Some("v") => {
                let mut xyz = [0.0f32; 3];
                for c in &mut xyz {
                    let tok = tokens
                        .next()
                        .ok_or_else(|| fail(lineno, "vertex needs x y z".into()))?;
                    *c = tok
                        .parse()
                        .map_err(|_| fail(lineno, format!("`{tok}` is not a number")))?;
                    if !c.is_finite() {
                        return Err(fail(lineno, format!("non-finite coordinate `{tok}`")));
                    }
                }
                vertices.push(xyz);
            }
            Some("f") => {
                let mut corners = Vec::with_capacity(4);
                for tok in tokens {
                    let index_tok = tok.split('/').next().unwrap_or_default();
                    let idx: i64 = index_tok
                        .parse()
                        .map_err(|_| fail(lineno, format!("bad face index `{tok}`")))?;
                    // 1-based; negative counts back from the vertices read so far.
                    let resolved = if idx < 0 {
                        vertices.len() as i64 + idx
                    } else {
                        idx - 1
                    };
                    if resolved < 0 || resolved >= vertices.len() as i64 {
                        return Err(fail(
                            lineno,
                            format!(
                                "face index {idx} refers to no vertex ({} so far)",
                                vertices.len()
                            ),
                        ));
                    }
                    corners.push(resolved as u32);
                }
                if corners.len() < 3 {
                    return Err(fail(lineno, format!("face with {} corners", corners.len())));
                }
                for k in 1..corners.len() - 1 {
                    triangles.push([corners[0], corners[k], corners[k + 1]]);
                }
            }
            _ => {}
        }
    }
    Ok((vertices, triangles))
}

//! Morph targets for a template without a rig: the animation's principal components.

use ndarray::{Array2, ArrayView3, Axis};

use crate::error::{GdpError, Result};
use crate::mesh::Template;
use crate::rig::{MorphTarget, Rig, SolvedWeights};

/// At most this many components (glTF viewers slow down past a few dozen morph targets).
pub const MAX_COMPONENTS: usize = 50;

/// A rig of `template` whose targets are the leading principal directions of `frames − template`
/// (`[T, N, 3]`), each scaled so that its weight stays within ±1, and the weights that replay
/// `frames` on it. The residual fields state the error of the replay, in the frames' units.
pub fn principal_component_rig(
    template: &Template,
    frames: ArrayView3<f32>,
    fps: f32,
    max_components: usize,
) -> Result<(Rig, SolvedWeights)> {
    let (t, n, _) = frames.dim();
    if n != template.num_vertices() || t == 0 {
        return Err(GdpError::Export(format!(
            "{t} frames of {n} vertices for a template of {}",
            template.num_vertices()
        )));
    }
    let base = Array2::from_shape_fn((n, 3), |(v, c)| template.vertices[v][c]);
    let mut d = Array2::<f64>::zeros((t, 3 * n));
    for (mut row, frame) in d.outer_iter_mut().zip(frames.outer_iter()) {
        let displacement = (&frame - &base).mapv(f64::from);
        row.assign(
            &displacement
                .into_shape_with_order(3 * n)
                .expect("[N, 3] is contiguous"),
        );
    }
    let c = max_components.min(t).min(3 * n).max(1);
    // Randomised range finding with power iterations, in f64 and orthonormalised after every product
    // (multiplying by DᵀD at once would square the spectrum's range and lose the small components).
    let mut state = 0x9E37_79B9_7F4A_7C15u64;
    let mut q = Array2::from_shape_fn((3 * n, c), |_| {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((state >> 11) as f64 / (1u64 << 53) as f64) - 0.5
    });
    orthonormalise(&mut q);
    for _ in 0..6 {
        let mut y = d.dot(&q);
        orthonormalise(&mut y);
        q = d.t().dot(&y);
        orthonormalise(&mut q);
    }
    let q = q.mapv(|x| x as f32);
    let d = d.mapv(|x| x as f32);
    let mut weights = d.dot(&q); // [T, C]
    let mut targets = Vec::with_capacity(c);
    for (k, mut column) in weights.axis_iter_mut(Axis(1)).enumerate() {
        let scale = column
            .iter()
            .fold(0.0f32, |m, w| m.max(w.abs()))
            .max(f32::MIN_POSITIVE);
        column /= scale;
        let deltas = (0..n)
            .map(|v| {
                [
                    q[[3 * v, k]] * scale,
                    q[[3 * v + 1, k]] * scale,
                    q[[3 * v + 2, k]] * scale,
                ]
            })
            .collect();
        targets.push(MorphTarget {
            name: format!("pc{k:02}"),
            deltas,
        });
    }
    let rig = Rig {
        name: "animation".into(),
        neutral: template.vertices.clone(),
        triangles: template.triangles.clone(),
        targets,
        path: template.path.clone(),
    };
    let (mut squared, mut largest) = (0.0f64, 0.0f32);
    for (f, frame) in frames.outer_iter().enumerate() {
        let posed = rig.pose(weights.row(f).as_slice().expect("row-major"));
        for (p, v) in posed.iter().zip(frame.outer_iter()) {
            let e = ((p[0] - v[0]).powi(2) + (p[1] - v[1]).powi(2) + (p[2] - v[2]).powi(2)).sqrt();
            squared += (e * e) as f64;
            largest = largest.max(e);
        }
    }
    let residual_rms = (squared / (t * n) as f64).sqrt() as f32;
    let names = rig.targets.iter().map(|t| t.name.clone()).collect();
    Ok((
        rig,
        SolvedWeights {
            names,
            weights: std::mem::take(&mut weights),
            fps,
            residual_rms,
            residual_max: largest,
        },
    ))
}

/// Modified Gram–Schmidt on the columns, twice over for stability; a column that vanishes stays zero.
fn orthonormalise(q: &mut Array2<f64>) {
    for k in 0..q.ncols() {
        for _ in 0..2 {
            for j in 0..k {
                let r = q.column(j).dot(&q.column(k));
                let qj = q.column(j).to_owned();
                q.column_mut(k).scaled_add(-r, &qj);
            }
        }
        let norm = q.column(k).dot(&q.column(k)).sqrt();
        if norm > 1e-12 {
            q.column_mut(k).mapv_inplace(|x| x / norm);
        } else {
            q.column_mut(k).fill(0.0);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_animation_of_two_directions_is_replayed_exactly_by_two_components() {
        let template = Template::new(
            vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            vec![[0, 1, 2]],
            "t",
        )
        .unwrap();
        let frames = ndarray::Array3::from_shape_fn((30, 4, 3), |(f, v, c)| {
            let (a, b) = ((f as f32 * 0.3).sin(), (f as f32 * 0.11).cos());
            template.vertices[v][c] + a * (v as f32 - c as f32) + b * ((v * c) as f32 * 0.5)
        });
        let (rig, solved) = principal_component_rig(&template, frames.view(), 60.0, 2).unwrap();
        assert_eq!(rig.targets.len(), 2);
        assert!(solved.residual_max < 1e-4, "{}", solved.residual_max);
        assert!(solved.weights.iter().all(|w| w.abs() <= 1.0 + 1e-6));
        let (_, one) = principal_component_rig(&template, frames.view(), 60.0, 1).unwrap();
        assert!(
            one.residual_rms > 0.05,
            "one component cannot replay two directions: {}",
            one.residual_rms
        );
    }
}

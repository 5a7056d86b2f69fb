//! Blendshape solve: per-vertex frames → rig weights, as Audio2Face's "blendshape solve" does.
//!
//! For each frame, with `d` the frame's displacement from the rig's neutral over the face region (the
//! vertices some target moves) and `B` the targets' deltas there (`[3M, K]`):
//!
//! ```text
//! minimise ‖B·w − d‖² + λ‖w‖² + μ‖w − w_prev‖²   subject to 0 ≤ w ≤ 1
//! ```
//!
//! λ (the L2 prior) and μ (temporal smoothness) are given relative to the mean of `diag(BᵀB)`, so they
//! do not depend on the rig's units or size. The box-constrained problem is K-dimensional: it is
//! solved on the normal equations (`BᵀB` is computed once) by projected Gauss–Seidel, warm-started
//! from the previous frame's weights.

use ndarray::{Array2, ArrayView2, ArrayView3};

use super::Rig;
use crate::error::{GdpError, Result};

/// The solver's weights (see the module doc).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolverConfig {
    /// λ / mean(diag BᵀB): pulls unused shapes to 0, and splits the work between similar shapes.
    pub prior: f32,
    /// μ / mean(diag BᵀB): how strongly a frame's weights stay near the previous frame's.
    pub smoothness: f32,
    /// Gauss–Seidel stops when no weight moves more than this in a sweep …
    pub tolerance: f32,
    /// … or after this many sweeps.
    pub max_sweeps: usize,
}

impl Default for SolverConfig {
    fn default() -> Self {
        Self {
            prior: 1e-3,
            smoothness: 1e-2,
            tolerance: 1e-5,
            max_sweeps: 200,
        }
    }
}

/// Weights per frame and how far the rig is from the frames they came from.
#[derive(Debug, Clone, PartialEq)]
pub struct SolvedWeights {
    /// The rig's target names, one per column.
    pub names: Vec<String>,
    /// `[T, K]` weights in `[0, 1]`.
    pub weights: Array2<f32>,
    pub fps: f32,
    /// Root mean square over frames and face-region vertices of `‖rig(w) − frame‖`, in the frames' units.
    pub residual_rms: f32,
    /// The largest such vertex distance.
    pub residual_max: f32,
}

/// A rig's solve, set up once (`BᵀB`, the region) and run on any number of frames.
pub struct BlendshapeSolver {
    names: Vec<String>,
    /// Face-region vertex indices.
    region: Vec<usize>,
    /// Region neutral, flattened `[3M]`.
    neutral: Vec<f32>,
    /// `[K][3M]`: each target's deltas over the region (rows of `Bᵀ`).
    basis: Vec<Vec<f32>>,
    /// `BᵀB + (λ + μ)·I`, row-major `[K·K]`, and the same without μ for a first frame.
    hessian: Vec<f32>,
    hessian_first: Vec<f32>,
    smoothness: f32,
    config: SolverConfig,
    num_vertices: usize,
}

impl BlendshapeSolver {
    pub fn new(rig: &Rig, config: SolverConfig) -> Result<Self> {
        let k = rig.targets.len();
        if k == 0 {
            return Err(GdpError::Gltf {
                path: rig.path.clone(),
                msg: "the rig has no morph targets to solve for".into(),
            });
        }
        let largest = rig
            .targets
            .iter()
            .flat_map(|t| &t.deltas)
            .flat_map(|d| d.iter().map(|c| c.abs()))
            .fold(0.0f32, f32::max);
        let moved = |v: usize| {
            rig.targets
                .iter()
                .any(|t| t.deltas[v].iter().any(|c| c.abs() > 1e-6 * largest))
        };
        let region: Vec<usize> = (0..rig.num_vertices()).filter(|&v| moved(v)).collect();
        if region.is_empty() {
            return Err(GdpError::Gltf {
                path: rig.path.clone(),
                msg: "every morph target is all zeros".into(),
            });
        }
        let flat =
            |points: &[[f32; 3]]| region.iter().flat_map(|&v| points[v]).collect::<Vec<f32>>();
        let basis: Vec<Vec<f32>> = rig.targets.iter().map(|t| flat(&t.deltas)).collect();
        let mut gram = vec![0.0f32; k * k];
        for i in 0..k {
            for j in 0..k {
                gram[i * k + j] = dot(&basis[i], &basis[j]);
            }
        }
        let scale = (0..k).map(|i| gram[i * k + i]).sum::<f32>() / k as f32;
        let with_diagonal = |extra: f32| {
            let mut h = gram.clone();
            (0..k).for_each(|i| h[i * k + i] += extra);
            h
        };
        let smoothness = config.smoothness * scale;
        Ok(Self {
            names: rig.targets.iter().map(|t| t.name.clone()).collect(),
            neutral: flat(&rig.neutral),
            hessian: with_diagonal((config.prior + config.smoothness) * scale),
            hessian_first: with_diagonal(config.prior * scale),
            basis,
            region,
            smoothness,
            config,
            num_vertices: rig.num_vertices(),
        })
    }

    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// Weights `[K]` for one frame `[N, 3]`, given the previous frame's (`None` for a first frame).
    pub fn solve_frame(
        &self,
        frame: ArrayView2<f32>,
        previous: Option<&[f32]>,
    ) -> Result<Vec<f32>> {
        if frame.dim() != (self.num_vertices, 3) {
            return Err(GdpError::Export(format!(
                "a frame of {:?} vertices for a rig of {} vertices",
                frame.dim(),
                self.num_vertices
            )));
        }
        let d = self.displacement(frame);
        let k = self.names.len();
        let (hessian, mut w) = match previous {
            Some(p) => (&self.hessian, p.to_vec()),
            None => (&self.hessian_first, vec![0.0; k]),
        };
        let g: Vec<f32> = (0..k)
            .map(|i| dot(&self.basis[i], &d) + previous.map_or(0.0, |p| self.smoothness * p[i]))
            .collect();
        for _ in 0..self.config.max_sweeps {
            let mut largest_step = 0.0f32;
            for i in 0..k {
                let row = &hessian[i * k..(i + 1) * k];
                let off_diagonal = dot(row, &w) - row[i] * w[i];
                let new = ((g[i] - off_diagonal) / row[i]).clamp(0.0, 1.0);
                largest_step = largest_step.max((new - w[i]).abs());
                w[i] = new;
            }
            if largest_step < self.config.tolerance {
                break;
            }
        }
        Ok(w)
    }

    /// Weights for every frame of `[T, N, 3]`, each warm-started from the one before.
    pub fn solve(&self, frames: ArrayView3<f32>, fps: f32) -> Result<SolvedWeights> {
        let (t, k) = (frames.dim().0, self.names.len());
        let mut weights = Array2::zeros((t, k));
        let (mut squared, mut largest, mut count) = (0.0f64, 0.0f32, 0usize);
        let mut previous: Option<Vec<f32>> = None;
        for (i, frame) in frames.outer_iter().enumerate() {
            let w = self.solve_frame(frame, previous.as_deref())?;
            let d = self.displacement(frame);
            let mut fitted = vec![0.0f32; d.len()];
            for (row, &wk) in self.basis.iter().zip(&w) {
                fitted.iter_mut().zip(row).for_each(|(f, b)| *f += wk * b);
            }
            for (a, b) in fitted.chunks_exact(3).zip(d.chunks_exact(3)) {
                let e2 = (0..3).map(|c| (a[c] - b[c]).powi(2)).sum::<f32>();
                squared += e2 as f64;
                largest = largest.max(e2.sqrt());
                count += 1;
            }
            weights.row_mut(i).assign(&ndarray::ArrayView1::from(&w));
            previous = Some(w);
        }
        let residual_rms = if count == 0 {
            0.0
        } else {
            (squared / count as f64).sqrt() as f32
        };
        Ok(SolvedWeights {
            names: self.names.clone(),
            weights,
            fps,
            residual_rms,
            residual_max: largest,
        })
    }

    fn displacement(&self, frame: ArrayView2<f32>) -> Vec<f32> {
        let mut d = Vec::with_capacity(self.neutral.len());
        for (&v, base) in self.region.iter().zip(self.neutral.chunks_exact(3)) {
            d.extend((0..3).map(|c| frame[[v, c]] - base[c]));
        }
        d
    }
}

fn dot(a: &[f32], b: &[f32]) -> f32 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rig::MorphTarget;

    fn two_shape_rig() -> Rig {
        let neutral = vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [5.0, 5.0, 5.0],
        ];
        let a = MorphTarget {
            name: "jawOpen".into(),
            deltas: vec![
                [0.0, -1.0, 0.0],
                [0.0, -1.0, 0.0],
                [0.0, 0.0, 0.0],
                [0.0; 3],
            ],
        };
        let b = MorphTarget {
            name: "mouthSmileLeft".into(),
            deltas: vec![[0.0; 3], [1.0, 0.5, 0.0], [0.0, 0.0, 1.0], [0.0; 3]],
        };
        Rig {
            name: "t".into(),
            neutral,
            triangles: vec![[0, 1, 2]],
            targets: vec![a, b],
            path: "t.glb".into(),
        }
    }

    #[test]
    fn weights_inside_the_box_come_back_and_outside_are_clamped() {
        let rig = two_shape_rig();
        let solver = BlendshapeSolver::new(
            &rig,
            SolverConfig {
                prior: 0.0,
                smoothness: 0.0,
                ..Default::default()
            },
        )
        .unwrap();
        assert_eq!(
            solver.region,
            vec![0, 1, 2],
            "vertex 3 is outside every target"
        );
        let frames = ndarray::stack![
            ndarray::Axis(0),
            ndarray::arr2(&rig.pose(&[0.3, 0.7])),
            ndarray::arr2(&rig.pose(&[1.6, -0.4]))
        ];
        let solved = solver.solve(frames.view(), 60.0).unwrap();
        assert!(
            (solved.weights[[0, 0]] - 0.3).abs() < 1e-4
                && (solved.weights[[0, 1]] - 0.7).abs() < 1e-4,
            "{:?}",
            solved.weights
        );
        assert_eq!((solved.weights[[1, 0]], solved.weights[[1, 1]]), (1.0, 0.0));
        assert!(
            solved.residual_max > 0.3,
            "the clamped frame cannot be reached"
        );
    }

    #[test]
    fn a_frame_of_another_mesh_is_an_error() {
        let solver = BlendshapeSolver::new(&two_shape_rig(), SolverConfig::default()).unwrap();
        let e = solver
            .solve_frame(Array2::zeros((3, 3)).view(), None)
            .unwrap_err()
            .to_string();
        assert!(e.contains("rig of 4 vertices"), "{e}");
    }
}

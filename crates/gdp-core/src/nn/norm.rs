//! Normalisations: batch-norm folded into a per-channel affine, and LayerNorm.

use ndarray::{Array1, ArrayViewMut2, Axis, Zip};

/// `y = x · scale + shift` per channel: an inference-time batch-norm
/// (`scale = γ / √(var + ε)`, `shift = β − mean · scale`).
#[derive(Debug, Clone)]
pub struct ChannelAffine {
    /// `[C]`
    pub scale: Array1<f32>,
    /// `[C]`
    pub shift: Array1<f32>,
}

impl ChannelAffine {
    pub fn from_batch_norm(
        gamma: &Array1<f32>,
        beta: &Array1<f32>,
        mean: &Array1<f32>,
        var: &Array1<f32>,
        eps: f32,
    ) -> Self {
        let scale = Zip::from(gamma)
            .and(var)
            .map_collect(|&g, &v| g / (v + eps).sqrt());
        let shift = Zip::from(beta)
            .and(mean)
            .and(&scale)
            .map_collect(|&b, &m, &s| b - m * s);
        Self { scale, shift }
    }
}

/// LayerNorm over the last axis, `y = (x − μ) / √(σ² + ε) · γ + β`.
#[derive(Debug, Clone)]
pub struct LayerNorm {
    /// `[C]`
    pub gamma: Array1<f32>,
    /// `[C]`
    pub beta: Array1<f32>,
    pub eps: f32,
}

impl LayerNorm {
    /// In place on `[rows, C]`.
    pub fn apply(&self, mut x: ArrayViewMut2<f32>) {
        let c = x.ncols() as f32;
        x.axis_iter_mut(Axis(0)).for_each(|mut row| {
            let mean = row.sum() / c;
            let var = row.iter().map(|v| (v - mean) * (v - mean)).sum::<f32>() / c;
            let inv = 1.0 / (var + self.eps).sqrt();
            Zip::from(&mut row)
                .and(&self.gamma)
                .and(&self.beta)
                .for_each(|v, &g, &b| *v = (*v - mean) * inv * g + b);
        });
    }
}

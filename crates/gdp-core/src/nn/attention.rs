//! Multi-head scaled dot-product self-attention, heads in parallel.

use ndarray::{linalg::general_mat_mul, s, Array2, ArrayView2, Axis};
use rayon::prelude::*;

/// `qkv` `[T, 3C]` (queries, keys, values side by side, as a fused projection emits them) →
/// `[T, C]`, each of `heads` heads attending over all T positions (no mask).
pub fn self_attention(qkv: ArrayView2<f32>, heads: usize) -> Array2<f32> {
    let (t, c3) = qkv.dim();
    let c = c3 / 3;
    let dh = c / heads;
    let scale = 1.0 / (dh as f32).sqrt();
    let per_head: Vec<Array2<f32>> = (0..heads)
        .into_par_iter()
        .map(|h| {
            let q = qkv.slice(s![.., h * dh..(h + 1) * dh]);
            let k = qkv.slice(s![.., c + h * dh..c + (h + 1) * dh]);
            let v = qkv.slice(s![.., 2 * c + h * dh..2 * c + (h + 1) * dh]);
            let mut scores = Array2::<f32>::zeros((t, t));
            general_mat_mul(scale, &q, &k.t(), 0.0, &mut scores);
            for mut row in scores.axis_iter_mut(Axis(0)) {
                let max = row.fold(f32::NEG_INFINITY, |a, &b| a.max(b));
                row.mapv_inplace(|x| (x - max).exp());
                let sum = row.sum();
                row /= sum;
            }
            let mut out = Array2::<f32>::zeros((t, dh));
            general_mat_mul(1.0, &scores, &v, 0.0, &mut out);
            out
        })
        .collect();
    let mut out = Array2::zeros((t, c));
    for (h, o) in per_head.into_iter().enumerate() {
        out.slice_mut(s![.., h * dh..(h + 1) * dh]).assign(&o);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uniform_keys_average_the_values() {
        // Identical keys: every position attends equally, so each output is the mean value.
        let t = 4;
        let qkv = Array2::from_shape_fn((t, 6), |(i, j)| if j < 4 { 1.0 } else { i as f32 });
        let out = self_attention(qkv.view(), 2);
        for i in 0..t {
            assert!((out[[i, 0]] - 1.5).abs() < 1e-6 && (out[[i, 1]] - 1.5).abs() < 1e-6);
        }
    }
}

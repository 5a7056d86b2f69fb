//! Multi-head scaled dot-product self-attention, heads in parallel.

use ndarray::{s, Array2, ArrayView2, Axis};
use rayon::prelude::*;

use super::activation::{fast_exp, Activation};
use super::matmul::matmul_into;
use super::simd::map_view_in_place;

/// Queries `q` `[Tq, C]` attending over keys and values `kv` `[T, 2C]` (side by side) →
/// `[Tq, C]`, `heads` heads, no mask. The queries of a few positions alone give those positions'
/// rows of the whole self-attention, the same values.
pub fn attention(q: ArrayView2<f32>, kv: ArrayView2<f32>, heads: usize) -> Array2<f32> {
    let (tq, c) = q.dim();
    let t = kv.nrows();
    debug_assert_eq!(kv.ncols(), 2 * c);
    let dh = c / heads;
    let scale = 1.0 / (dh as f32).sqrt();
    let mut out = Array2::zeros((tq, c));
    let mut head_outs: Vec<_> = out.axis_chunks_iter_mut(Axis(1), dh).collect();
    head_outs
        .par_iter_mut()
        .enumerate()
        .for_each(|(h, head_out)| {
            let q = q.slice(s![.., h * dh..(h + 1) * dh]);
            let k = kv.slice(s![.., h * dh..(h + 1) * dh]);
            let v = kv.slice(s![.., c + h * dh..c + (h + 1) * dh]);
            let mut scores = Array2::<f32>::zeros((tq, t));
            matmul_into(q, k.t(), None, Activation::Identity, scores.view_mut());
            scores
                .axis_iter_mut(Axis(0))
                .into_par_iter()
                .for_each(|mut row| {
                    let max = row.fold(f32::NEG_INFINITY, |a, &b| a.max(b));
                    map_view_in_place(row.view_mut(), |x| fast_exp((x - max) * scale));
                    let inv = 1.0 / row.sum();
                    row *= inv;
                });
            matmul_into(
                scores.view(),
                v,
                None,
                Activation::Identity,
                head_out.view_mut(),
            );
        });
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `qkv` `[T, 3C]` (queries, keys, values side by side) → `[T, C]`: every position's query.
    fn self_attention(qkv: ArrayView2<f32>, heads: usize) -> Array2<f32> {
        let c = qkv.ncols() / 3;
        attention(qkv.slice(s![.., ..c]), qkv.slice(s![.., c..]), heads)
    }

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

    #[test]
    fn the_last_queries_alone_are_the_whole_products_last_rows() {
        let (t, c) = (11, 8);
        let qkv = Array2::from_shape_fn((t, 3 * c), |(i, j)| {
            ((i * 7 + j * 5) % 13) as f32 / 6.0 - 1.0
        });
        let whole = self_attention(qkv.view(), 2);
        for first in [0, 1, 6, 10, 11] {
            let part = attention(qkv.slice(s![first.., ..c]), qkv.slice(s![.., c..]), 2);
            assert_eq!(part.nrows(), t - first);
            let err = (&part - &whole.slice(s![first.., ..]))
                .mapv(f32::abs)
                .fold(0.0f32, |a, &b| a.max(b));
            assert!(err < 1e-6, "from {first}: {err}");
        }
    }
}

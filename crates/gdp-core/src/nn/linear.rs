//! Fully connected layers and the rayon-parallel matrix product everything else is built on.

use ndarray::{linalg::general_mat_mul, s, Array1, Array2, ArrayView2, ArrayViewMut2, Axis};
use rayon::prelude::*;

use super::activation::Activation;

/// Rows handed to one rayon task; small enough to balance, big enough to amortise packing.
const ROWS_PER_TASK: usize = 32;
/// Below this many rows the product is split over output columns instead (batch-1 inference).
const COLUMNS_PER_TASK: usize = 2048;

/// `out = act(x · w + bias)`, split across the rayon pool.
///
/// Shapes: `x` `[B, I]`, `w` `[I, O]`, `bias` `[O]`, `out` `[B, O]`. Large batches are split into row
/// blocks; small batches with wide outputs (the 50 → 3N output layer at batch 1) into column blocks.
pub fn matmul_into(
    x: ArrayView2<f32>,
    w: ArrayView2<f32>,
    bias: Option<&Array1<f32>>,
    act: Activation,
    mut out: ArrayViewMut2<f32>,
) {
    debug_assert_eq!(x.ncols(), w.nrows());
    debug_assert_eq!(out.dim(), (x.nrows(), w.ncols()));
    let rows = x.nrows();
    let cols = w.ncols();
    let threads = rayon::current_num_threads();
    let finish = |mut block: ArrayViewMut2<f32>, col0: usize| {
        if let Some(b) = bias {
            let b = b.slice(s![col0..col0 + block.ncols()]);
            block.rows_mut().into_iter().for_each(|mut r| r += &b);
        }
        act.apply_rows(block);
    };
    if threads > 1 && rows >= 2 * ROWS_PER_TASK {
        let chunk = rows.div_ceil(threads * 4).max(ROWS_PER_TASK);
        out.axis_chunks_iter_mut(Axis(0), chunk)
            .into_par_iter()
            .zip(x.axis_chunks_iter(Axis(0), chunk).into_par_iter())
            .for_each(|(mut o, xb)| {
                general_mat_mul(1.0, &xb, &w, 0.0, &mut o);
                finish(o, 0);
            });
    } else if threads > 1 && cols >= 2 * COLUMNS_PER_TASK {
        let chunk = cols.div_ceil(threads).max(COLUMNS_PER_TASK);
        out.axis_chunks_iter_mut(Axis(1), chunk)
            .into_par_iter()
            .zip(w.axis_chunks_iter(Axis(1), chunk).into_par_iter())
            .enumerate()
            .for_each(|(i, (mut o, wb))| {
                general_mat_mul(1.0, &x, &wb, 0.0, &mut o);
                finish(o, i * chunk);
            });
    } else {
        general_mat_mul(1.0, &x, &w, 0.0, &mut out);
        finish(out, 0);
    }
}

/// A dense layer `y = x · Wᵀ + b`, weight stored transposed (`[in, out]`) for row-major products.
#[derive(Debug, Clone)]
pub struct Linear {
    /// `[in, out]` (PyTorch's `Linear.weight` is `[out, in]`; transposed on load).
    pub weight_t: Array2<f32>,
    /// `[out]`, absent for bias-free layers.
    pub bias: Option<Array1<f32>>,
}

impl Linear {
    /// From PyTorch's layout: `weight` `[out, in]`, `bias` `[out]`.
    pub fn from_torch(weight: Array2<f32>, bias: Option<Array1<f32>>) -> Self {
        Self { weight_t: weight.reversed_axes().as_standard_layout().into_owned(), bias }
    }

    pub fn in_dim(&self) -> usize {
        self.weight_t.nrows()
    }

    pub fn out_dim(&self) -> usize {
        self.weight_t.ncols()
    }

    /// `[B, in]` → `[B, out]`, with the activation fused into the same pass.
    pub fn forward(&self, x: ArrayView2<f32>, act: Activation) -> Array2<f32> {
        let mut out = Array2::zeros((x.nrows(), self.out_dim()));
        matmul_into(x, self.weight_t.view(), self.bias.as_ref(), act, out.view_mut());
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ndarray::Array;

    fn naive(x: &Array2<f32>, l: &Linear) -> Array2<f32> {
        let mut y = Array2::zeros((x.nrows(), l.out_dim()));
        for b in 0..x.nrows() {
            for o in 0..l.out_dim() {
                let mut acc = l.bias.as_ref().map_or(0.0, |b| b[o]);
                for i in 0..l.in_dim() {
                    acc += x[[b, i]] * l.weight_t[[i, o]];
                }
                y[[b, o]] = acc.tanh();
            }
        }
        y
    }

    #[test]
    fn parallel_row_and_column_splits_match_naive_product() {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().expect("pool");
        for (rows, cols) in [(1, 5000), (3, 7), (200, 33)] {
            let w = Array::from_shape_fn((cols, 11), |(o, i)| ((o * 7 + i * 3) % 13) as f32 / 13.0 - 0.5);
            let b = Array::from_shape_fn(cols, |o| (o % 5) as f32 * 0.1);
            let l = Linear::from_torch(w, Some(b));
            let x = Array::from_shape_fn((rows, 11), |(r, i)| ((r + i) % 7) as f32 / 7.0 - 0.3);
            let got = pool.install(|| l.forward(x.view(), Activation::Tanh));
            let want = naive(&x, &l);
            let err = (&got - &want).mapv(f32::abs).fold(0.0f32, |a, &v| a.max(v));
            assert!(err < 1e-5, "rows {rows} cols {cols}: max error {err}");
        }
    }
}

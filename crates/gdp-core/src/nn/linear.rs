//! Fully connected layers: `y = x · Wᵀ + b` over a [`Weight`], activation fused.

use ndarray::{Array1, Array2, ArrayView2, ArrayViewMut2};

use super::activation::Activation;
use super::weight::Weight;
use crate::weights::F16Values;

/// A dense layer `y = x · Wᵀ + b`, its weight seen as `[in, out]`: PyTorch's `[out, in]` memory
/// with its axes swapped, not copied (the products take any strides; copying Whisper base's
/// weights into row-major order was a fifth of a 5 s clip's process on one thread).
#[derive(Debug, Clone)]
pub struct Linear {
    /// `[in, out]`, column-major (PyTorch's `Linear.weight` `[out, in]` as it was loaded).
    pub weight: Weight,
    /// `[out]`, absent for bias-free layers.
    pub bias: Option<Array1<f32>>,
}

impl Linear {
    /// From PyTorch's layout: `weight` `[out, in]`, `bias` `[out]`.
    pub fn from_torch(weight: Array2<f32>, bias: Option<Array1<f32>>) -> Self {
        Self {
            weight: Weight::new(weight.reversed_axes()),
            bias,
        }
    }

    /// From PyTorch's layout with the weight's `[out, in]` rows as f16 where the weight file holds
    /// them (read in place: see [`Weight::from_f16_rows`]).
    pub fn from_torch_f16(
        weight: F16Values,
        out: usize,
        inp: usize,
        bias: Option<Array1<f32>>,
    ) -> Self {
        Self {
            weight: Weight::from_f16_rows(weight, out, inp),
            bias,
        }
    }

    /// The same layer computing its products in bf16 on AMX tiles where the CPU has them (see
    /// [`Weight::with_bf16_tiles`]).
    pub fn with_bf16_tiles(mut self) -> Self {
        self.weight = self.weight.with_bf16_tiles();
        self
    }

    /// Back to f32 products.
    pub fn drop_bf16_tiles(&mut self) {
        self.weight.drop_bf16_tiles();
    }

    pub fn has_bf16_tiles(&self) -> bool {
        self.weight.has_bf16_tiles()
    }

    pub fn out_dim(&self) -> usize {
        self.weight.dims().1
    }

    /// `[B, in]` → `[B, out]`, with the activation fused into the same pass.
    pub fn forward(&self, x: ArrayView2<f32>, act: Activation) -> Array2<f32> {
        let mut out = Array2::zeros((x.nrows(), self.out_dim()));
        self.forward_into(x, act, out.view_mut());
        out
    }

    /// [`Linear::forward`] into `out` `[B, out]`.
    pub fn forward_into(&self, x: ArrayView2<f32>, act: Activation, out: ArrayViewMut2<f32>) {
        self.weight.matmul_into(x, self.bias.as_ref(), act, out);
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
                for i in 0..l.weight.matrix().nrows() {
                    acc += x[[b, i]] * l.weight.matrix()[[i, o]];
                }
                y[[b, o]] = acc.tanh();
            }
        }
        y
    }

    #[test]
    fn parallel_row_and_column_splits_match_naive_product() {
        let pool = crate::testing::pool(2);
        for (rows, cols) in [(1, 5000), (3, 7), (200, 33)] {
            let w = Array::from_shape_fn((cols, 11), |(o, i)| {
                ((o * 7 + i * 3) % 13) as f32 / 13.0 - 0.5
            });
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

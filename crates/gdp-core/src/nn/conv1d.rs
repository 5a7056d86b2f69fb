//! 1-D convolution over time as im2col + one parallel matrix product.

use ndarray::{s, Array1, Array2, Array3, ArrayView3};

use super::{activation::Activation, weight::Weight};
use crate::weights::F16Values;

/// A 1-D convolution on time-major, channel-last maps (`[B, L, C]`), zero padding on both sides.
#[derive(Debug, Clone)]
pub struct Conv1d {
    /// `[C_in · K, C_out]`, row `c · K + k` holds tap `k` of input channel `c`: PyTorch's
    /// `[C_out, C_in, K]` memory as it lies, seen as `[C_out, C_in · K]` with its axes swapped.
    pub weight_cols: Weight,
    /// `[C_out]`
    pub bias: Array1<f32>,
    pub kernel: usize,
    pub stride: usize,
    pub padding: usize,
}

impl Conv1d {
    /// From PyTorch's `Conv1d.weight` `[C_out, C_in, K]` and `bias` `[C_out]`.
    pub fn from_torch(
        weight: ArrayView3<f32>,
        bias: Array1<f32>,
        stride: usize,
        padding: usize,
    ) -> Self {
        let (c_out, c_in, kernel) = weight.dim();
        let rows = weight
            .as_standard_layout()
            .into_owned()
            .into_shape_with_order((c_out, c_in * kernel))
            .expect("a standard-layout array reshapes");
        Self::new(
            Weight::new(rows.reversed_axes()),
            bias,
            kernel,
            stride,
            padding,
        )
    }

    /// From PyTorch's `Conv1d.weight` `[C_out, C_in, K]` as f16 where the weight file holds it
    /// (read in place: see [`Weight::from_f16_rows`]), and `bias` `[C_out]`.
    pub fn from_torch_f16(
        weight: F16Values,
        [c_out, c_in, kernel]: [usize; 3],
        bias: Array1<f32>,
        stride: usize,
        padding: usize,
    ) -> Self {
        let rows = Weight::from_f16_rows(weight, c_out, c_in * kernel);
        Self::new(rows, bias, kernel, stride, padding)
    }

    fn new(
        weight_cols: Weight,
        bias: Array1<f32>,
        kernel: usize,
        stride: usize,
        padding: usize,
    ) -> Self {
        Self {
            weight_cols,
            bias,
            kernel,
            stride,
            padding,
        }
    }

    /// The same convolution with its product in bf16 on AMX tiles where the CPU has them and the
    /// sizes are whole tiles (see [`Weight::with_bf16_tiles`]); elsewhere unchanged, in f32.
    pub fn with_bf16_tiles(mut self) -> Self {
        self.weight_cols = self.weight_cols.with_bf16_tiles();
        self
    }

    /// Back to an f32 product.
    pub fn drop_bf16_tiles(&mut self) {
        self.weight_cols.drop_bf16_tiles();
    }

    pub fn out_channels(&self) -> usize {
        self.weight_cols.dims().1
    }

    pub fn out_len(&self, len: usize) -> usize {
        (len + 2 * self.padding).saturating_sub(self.kernel) / self.stride + 1
    }

    /// `[B, L, C_in]` → `[B, L_out, C_out]` with the activation fused.
    pub fn forward(&self, x: ArrayView3<f32>, act: Activation) -> Array3<f32> {
        let (batch, len, c_in) = x.dim();
        let len_out = self.out_len(len);
        let mut cols = Array2::<f32>::zeros((batch * len_out, self.kernel * c_in));
        for b in 0..batch {
            for t in 0..len_out {
                let mut row = cols.row_mut(b * len_out + t);
                for k in 0..self.kernel {
                    let pos = (t * self.stride + k) as isize - self.padding as isize;
                    if pos >= 0 && (pos as usize) < len {
                        // Columns c · K + k for every channel c.
                        row.slice_mut(s![k..; self.kernel]).assign(&x.slice(s![
                            b,
                            pos as usize,
                            ..
                        ]));
                    }
                }
            }
        }
        let mut out = Array2::zeros((batch * len_out, self.out_channels()));
        self.weight_cols
            .matmul_into(cols.view(), Some(&self.bias), act, out.view_mut());
        out.into_shape_with_order((batch, len_out, self.out_channels()))
            .expect("row-major reshape of a fresh array")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ndarray::Array;

    #[test]
    fn strided_padded_conv_matches_direct_sum() {
        // C_out 4, C_in 5, K 3: every axis its own length, so a swapped one shows.
        let w = Array::from_shape_fn((4, 5, 3), |(o, c, k)| {
            (o as f32 - 1.5) * 0.1 + c as f32 * 0.2 - k as f32 * 0.05
        });
        let b = Array::from_shape_fn(4, |o| o as f32 * 0.01);
        let conv = Conv1d::from_torch(w.view(), b.clone(), 2, 1);
        let x = Array::from_shape_fn((2, 8, 5), |(bb, t, c)| (bb * 5 + t * 3 + c) as f32 * 0.1);
        let y = conv.forward(x.view(), Activation::Identity);
        assert_eq!(y.dim(), (2, 4, 4));
        for bb in 0..2 {
            for t in 0..4 {
                for o in 0..4 {
                    let mut acc = b[o];
                    for k in 0..3 {
                        let pos = (t * 2 + k) as isize - 1;
                        if (0..8).contains(&pos) {
                            for c in 0..5 {
                                acc += w[[o, c, k]] * x[[bb, pos as usize, c]];
                            }
                        }
                    }
                    assert!((y[[bb, t, o]] - acc).abs() < 1e-5);
                }
            }
        }
    }

    #[test]
    fn f16_weights_read_in_place_convolve_as_their_f32_values() {
        let w = Array::from_shape_fn((6, 5, 3), |(o, c, k)| {
            half::f16::from_f32((o * 7 + c * 3 + k) as f32 / 32.0 - 0.5)
        });
        let values = crate::weights::f16_values_for_test(w.as_slice().unwrap(), &[6, 5, 3]);
        let b = Array::from_shape_fn(6, |o| o as f32 * 0.01);
        let from_f16 = Conv1d::from_torch_f16(values, [6, 5, 3], b.clone(), 1, 1);
        let from_f32 = Conv1d::from_torch(w.mapv(half::f16::to_f32).view(), b, 1, 1);
        // 1 row takes the panels, 300 the f16 row kernel on the `avx2-f16` and `avx512` paths.
        for len in [1, 300] {
            let x = Array::from_shape_fn((1, len, 5), |(_, t, c)| ((t * 3 + c) % 7) as f32 * 0.1);
            let (a, b) = (
                from_f16.forward(x.view(), Activation::Gelu),
                from_f32.forward(x.view(), Activation::Gelu),
            );
            let err = (&a - &b).mapv(f32::abs).fold(0.0f32, |m, &v| m.max(v));
            assert!(err < 1e-5, "{len} steps: max difference {err}");
        }
    }
}

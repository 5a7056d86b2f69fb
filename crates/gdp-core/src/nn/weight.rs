//! A layer's weight matrix with the packed layouts its products use, each made once.

use std::sync::OnceLock;

use half::f16;
use ndarray::{Array1, Array2, ArrayView2, ArrayViewMut2};

use super::activation::Activation;
use super::amx::PackedBf16;
use super::matmul::{add_bias_and_activate, matmul_into};
use super::panels::{self, Panels};
use crate::weights::F16Values;

/// `[in, out]` in any memory order (a [`super::linear::Linear`]'s is column-major), multiplied
/// from the left by `[B, in]` rows.
///
/// Which kernel a product takes ([`super::kernel_path`] says which exist for the process): bf16 AMX
/// tiles if the layer opted in ([`Weight::with_bf16_tiles`]) and the path is `amx`; else, up to the
/// panel kernel's row limit (32 rows with AVX-512, 128 with AVX2), the panels of [`panels`] (packed on the first such product, so layers that only
/// ever see many rows never pay for them; in f16 where every weight is exactly an f16 and the
/// kernel reads f16); else, for a weight read in place as f16 from its file on the `avx2-f16` and
/// `avx512` paths, [`super::f16_rows`]; else the `gemm` crate.
#[derive(Debug, Clone)]
pub struct Weight {
    values: Values,
    panels: OnceLock<Option<Panels>>,
    tiles: Option<PackedBf16>,
}

/// Where a weight's values are.
#[derive(Debug, Clone)]
enum Values {
    /// `[in, out]`, any memory order.
    F32(Array2<f32>),
    /// PyTorch's `[out, in]` rows in f16 where the weight file holds them, and the f32 `[in, out]`
    /// matrix made from them only if a product needs it (`gemm`, AMX tiles).
    F16Rows {
        rows: F16Values,
        dims: (usize, usize),
        matrix: OnceLock<Array2<f32>>,
    },
}

impl Weight {
    pub fn new(matrix: Array2<f32>) -> Self {
        Self::from_values(Values::F32(matrix))
    }

    /// From PyTorch's `[out, in]` rows in f16, read where they lie (`rows.len() == out · in`).
    pub fn from_f16_rows(rows: F16Values, out: usize, inp: usize) -> Self {
        assert_eq!(rows.len(), out * inp, "[{out}, {inp}] f16 rows");
        let weight = Self::from_values(Values::F16Rows {
            rows,
            dims: (inp, out),
            matrix: OnceLock::new(),
        });
        // On the paths whose long products need the f32 matrix it is made here, where a loader
        // converts its layers in parallel, rather than on one thread at the first product.
        if super::kernel_path::selected().f16_row_lanes().is_none() {
            weight.matrix();
        }
        weight
    }

    fn from_values(values: Values) -> Self {
        Self {
            values,
            panels: OnceLock::new(),
            tiles: None,
        }
    }

    /// `(in, out)`.
    pub fn dims(&self) -> (usize, usize) {
        match &self.values {
            Values::F32(m) => m.dim(),
            Values::F16Rows { dims, .. } => *dims,
        }
    }

    /// `[in, out]` in f32 (for f16 rows, made on the first call).
    pub fn matrix(&self) -> &Array2<f32> {
        match &self.values {
            Values::F32(m) => m,
            Values::F16Rows { rows, dims, matrix } => matrix.get_or_init(|| {
                let (inp, out) = *dims;
                let mut values = vec![0.0f32; rows.len()];
                half::slice::HalfFloatSliceExt::convert_to_f32_slice(rows.as_slice(), &mut values);
                Array2::from_shape_vec((out, inp), values)
                    .expect("checked length")
                    .reversed_axes()
            }),
        }
    }

    /// `[in, out]` as f16, for f16 rows.
    fn f16_matrix(&self) -> Option<ArrayView2<'_, f16>> {
        match &self.values {
            Values::F32(_) => None,
            Values::F16Rows { rows, dims, .. } => Some(
                ArrayView2::from_shape((dims.1, dims.0), rows.as_slice())
                    .expect("checked length")
                    .reversed_axes(),
            ),
        }
    }

    /// The same weight with its products in bf16 on AMX tiles on the `amx` kernel path where the
    /// sizes are whole tiles (see [`super::amx`]); elsewhere unchanged, in f32.
    pub fn with_bf16_tiles(mut self) -> Self {
        // Layers that opt in take the tiles when the `amx` kernel path is the process's.
        if super::kernel_path::selected() == super::kernel_path::KernelPath::Amx {
            self.tiles = PackedBf16::pack(self.matrix().view());
        }
        self
    }

    /// Back to f32 products.
    pub fn drop_bf16_tiles(&mut self) {
        self.tiles = None;
    }

    pub fn has_bf16_tiles(&self) -> bool {
        self.tiles.is_some()
    }

    /// `out = act(x · self + bias)`: `x` `[B, in]`, `bias` `[out]`, `out` `[B, out]`.
    pub fn matmul_into(
        &self,
        x: ArrayView2<f32>,
        bias: Option<&Array1<f32>>,
        act: Activation,
        mut out: ArrayViewMut2<f32>,
    ) {
        if let Some(tiles) = &self.tiles {
            super::amx::matmul(x, tiles, out.view_mut());
            return add_bias_and_activate(out, bias, act);
        }
        let fits = x.nrows() <= panels::max_rows();
        if fits {
            let panels = self.panels.get_or_init(|| match self.f16_matrix() {
                Some(w) => Panels::pack_f16(w),
                None => Panels::pack(self.matrix().view()),
            });
            if let Some(panels) = panels {
                if panels::matmul(x, panels, out.view_mut()) {
                    return add_bias_and_activate(out, bias, act);
                }
            }
        }
        if let Values::F16Rows { rows, .. } = &self.values {
            if let Some(lanes) = super::kernel_path::selected().f16_row_lanes() {
                if out.strides()[1] == 1 {
                    super::f16_rows::matmul(lanes, x, rows.as_slice(), out.view_mut());
                    return add_bias_and_activate(out, bias, act);
                }
            }
        }
        matmul_into(x, self.matrix().view(), bias, act, out);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ndarray::Array;

    crate::kernel_path_test! {
        fn every_kernel_gives_the_same_layer_from_every_layout() {
            // Exactly f16 values, so that the f16 rows hold the same weight.
            let w = Array::from_shape_fn((70, 90), |(i, o)| {
                ((i * 7 + o * 3) % 17) as f32 / 16.0 - 0.5
            });
            let bias = Array::from_shape_fn(90, |o| (o % 5) as f32 * 0.1);
            let column_major = w.t().as_standard_layout().into_owned().reversed_axes();
            let torch_rows = w.t().mapv(f16::from_f32);
            let torch_rows = crate::weights::f16_values_for_test(
                torch_rows.as_standard_layout().as_slice().unwrap(),
                &[90, 70],
            );
            let layouts = [
                ("row-major", Weight::new(w.clone())),
                ("column-major", Weight::new(column_major)),
                ("f16 rows in place", Weight::from_f16_rows(torch_rows, 90, 70)),
            ];
            // Few rows take the panels, many `gemm` (or, for the f16 rows on `avx2-f16` and
            // `avx512`, the f16 row kernel).
            for (layout, weight) in layouts {
                assert_eq!(weight.dims(), (70, 90), "{layout}");
                for rows in [1, 4, 32, 33, 100, 128, 129, 300] {
                    let x = Array::from_shape_fn((rows, 70), |(r, i)| ((r + 2 * i) % 9) as f32 / 9.0 - 0.4);
                    let mut got = Array2::zeros((rows, 90));
                    weight.matmul_into(x.view(), Some(&bias), Activation::Tanh, got.view_mut());
                    let want = (x.dot(&w) + &bias).mapv(f32::tanh);
                    let err = (&got - &want).mapv(f32::abs).fold(0.0f32, |a, &v| a.max(v));
                    assert!(err < 1e-5, "{layout}, {rows} rows: max error {err}");
                }
                assert_eq!(weight.matrix(), &w, "{layout}");
            }
        }
    }
}

//! The rayon-parallel matrix product everything else is built on (the `gemm` crate's kernel), its
//! fused bias and activation, and a cache-friendly transpose.

use ndarray::{Array1, Array2, ArrayView2, ArrayViewMut2, Axis};
use rayon::prelude::*;

use super::activation::Activation;

/// Below this many multiply-adds a product runs on the calling thread.
const PARALLEL_MIN_MACS: usize = 1 << 17;
/// Rows per rayon task when applying the bias and activation.
const ROWS_PER_TASK: usize = 64;

/// `out = x · w` with the `gemm` crate's kernel.
fn gemm_serial(
    x: ArrayView2<f32>,
    w: ArrayView2<f32>,
    mut out: ArrayViewMut2<f32>,
    parallelism: gemm::Parallelism,
) {
    let (m, k) = x.dim();
    let n = w.ncols();
    if k == 0 {
        out.fill(0.0);
        return;
    }
    let (xs, ws) = (x.strides(), w.strides());
    let os = [out.strides()[0], out.strides()[1]];
    // SAFETY: the three views are valid for their shapes and strides, `out` is borrowed
    // mutably and cannot alias `x` or `w`, and the dimensions passed match those views
    // (checked by the caller). With `read_dst = false`, `out`'s previous contents are not read.
    unsafe {
        gemm::gemm(
            m,
            n,
            k,
            out.as_mut_ptr(),
            os[1],
            os[0],
            false,
            x.as_ptr(),
            xs[1],
            xs[0],
            w.as_ptr(),
            ws[1],
            ws[0],
            0.0,
            1.0,
            false,
            false,
            false,
            parallelism,
        );
    }
}

/// `out = act(x · w + bias)`.
///
/// Shapes: `x` `[B, I]`, `w` `[I, O]`, `bias` `[O]`, `out` `[B, O]`; any strides. The product is
/// the `gemm` crate's blocked kernel (AVX-512/AVX2/NEON chosen at run time) spread over the rayon
/// pool; the bias and activation follow in one parallel pass over row blocks. A layer's constant
/// weights go through [`super::weight::Weight`], which picks packed kernels where they pay.
pub fn matmul_into(
    x: ArrayView2<f32>,
    w: ArrayView2<f32>,
    bias: Option<&Array1<f32>>,
    act: Activation,
    mut out: ArrayViewMut2<f32>,
) {
    let (m, k) = x.dim();
    let n = w.ncols();
    assert!(
        w.nrows() == k && out.dim() == (m, n),
        "matmul_into: [{m}, {k}] · {:?} into {:?}",
        w.dim(),
        out.dim()
    );
    if m == 0 || n == 0 {
        return;
    }
    let threads = rayon::current_num_threads();
    if threads > 1 && m * n * k >= PARALLEL_MIN_MACS && m >= 2 * ROWS_PER_TASK {
        // Row blocks, one per thread: each block packs the weights once, no nested parallelism.
        let rows = m.div_ceil(threads).max(ROWS_PER_TASK);
        out.axis_chunks_iter_mut(Axis(0), rows)
            .into_par_iter()
            .zip(x.axis_chunks_iter(Axis(0), rows).into_par_iter())
            .for_each(|(o, xb)| gemm_serial(xb, w, o, gemm::Parallelism::None));
    } else {
        let parallelism = if threads > 1 && m * n * k >= PARALLEL_MIN_MACS {
            gemm::Parallelism::Rayon(threads)
        } else {
            gemm::Parallelism::None
        };
        gemm_serial(x, w, out.view_mut(), parallelism);
    }
    add_bias_and_activate(out, bias, act);
}

/// `out = act(out + bias)` in one parallel pass over row blocks.
pub(super) fn add_bias_and_activate(
    mut out: ArrayViewMut2<f32>,
    bias: Option<&Array1<f32>>,
    act: Activation,
) {
    if bias.is_none() && act == Activation::Identity {
        return;
    }
    out.axis_chunks_iter_mut(Axis(0), ROWS_PER_TASK)
        .into_par_iter()
        .for_each(|mut block| {
            if let Some(b) = bias {
                block.rows_mut().into_iter().for_each(|mut r| r += b);
            }
            act.apply_rows(block);
        });
}

/// `a` transposed into a fresh row-major array, tile by tile so that both the reads and the writes
/// stay in cache (an element-by-element transposed copy of Whisper's 7.6 M weights was a tenth of a
/// 5 s clip's whole `gdp animate`).
pub fn transposed(a: ArrayView2<f32>) -> Array2<f32> {
    const TILE: usize = 32;
    let (rows, cols) = a.dim();
    let a = a.as_standard_layout();
    let src = a.as_slice().expect("standard layout");
    let mut dst = vec![0.0f32; rows * cols];
    for r0 in (0..rows).step_by(TILE) {
        for c0 in (0..cols).step_by(TILE) {
            for r in r0..(r0 + TILE).min(rows) {
                for c in c0..(c0 + TILE).min(cols) {
                    dst[c * rows + r] = src[r * cols + c];
                }
            }
        }
    }
    Array2::from_shape_vec((cols, rows), dst).expect("rows × cols elements")
}

#[cfg(test)]
mod tests {
    use super::*;
    use ndarray::Array;

    #[test]
    fn tiled_transpose_is_the_transpose() {
        for (r, c) in [(33, 70), (1, 5), (0, 3), (64, 64), (97, 31)] {
            let a = Array::from_shape_fn((r, c), |(i, j)| (i * 1000 + j) as f32);
            assert_eq!(transposed(a.view()), a.t(), "{r}×{c}");
            assert_eq!(transposed(a.t()), a, "{c}×{r} from a transposed view");
        }
    }
}

//! The rayon-parallel matrix product everything else is built on (the `gemm` crate's kernel), its
//! fused bias and activation.

use ndarray::{Array1, ArrayView2, ArrayViewMut2, Axis};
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

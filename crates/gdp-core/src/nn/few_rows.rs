//! The AVX-512 panel kernel: products of a few rows with a weight matrix packed once in panels of
//! 64 columns ([`super::panels`]).
//!
//! GdpNet at batch 1 multiplies 16 rows by the 384×576 frame-product matrix and one row by the
//! 50×15069 output layer per animation frame; `perf` put ~70 % of that time in the `gemm` crate's
//! packing. Here each group of up to 4 rows walks a panel front to back with 16 AVX-512
//! accumulators. Beyond [`MAX_ROWS`] rows the `gemm` crate's AVX-512 kernel is faster.

#[cfg(target_arch = "x86_64")]
use super::panel_kernel::{by_row_count, PanelBlock, PanelKernel};

/// Products with at most this many rows take this path (where the CPU has AVX-512).
pub const MAX_ROWS: usize = 32;

/// Four 16-lane vectors per weight row, four rows per call.
pub(super) static KERNEL: PanelKernel = PanelKernel {
    cols: 64,
    row_group: 4,
    max_rows: MAX_ROWS,
    product: product_any_rows,
    // (Not measured with f16 panels or prefetching on an AVX-512 CPU: this kernel reads f32 and
    // leaves `PanelBlock::prefetch` alone.)
    product_f16: None,
};

/// Whether this kernel exists on this CPU (AVX-512F; std caches the detection).
pub fn available() -> bool {
    #[cfg(target_arch = "x86_64")]
    return std::arch::is_x86_feature_detected!("avx512f");
    #[cfg(not(target_arch = "x86_64"))]
    false
}

/// SAFETY: as [`PanelKernel::product`], with AVX-512F.
unsafe fn product_any_rows(block: &PanelBlock) {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: passed on from the caller.
    unsafe {
        by_row_count!(block, avx512::panel_product, [4, 3, 2], 1)
    }
    #[cfg(not(target_arch = "x86_64"))]
    unreachable!("no AVX-512 kernel off x86-64 ({} rows)", block.rows);
}

#[cfg(target_arch = "x86_64")]
mod avx512 {
    use std::arch::x86_64::*;

    use super::super::panel_kernel::PanelBlock;

    const COLS: usize = 64;

    #[target_feature(enable = "avx512f")]
    pub(super) unsafe fn panel_product<const R: usize>(b: &PanelBlock) {
        let PanelBlock {
            k_len,
            x,
            x_rs,
            panel,
            width,
            out,
            o_rs,
            accumulate,
            ..
        } = *b;
        b.debug_check(R, COLS);
        let masks: [__mmask16; 4] = std::array::from_fn(|v| {
            let lanes = width.saturating_sub(16 * v).min(16);
            ((1u32 << lanes) - 1) as __mmask16
        });
        // SAFETY: the caller guarantees AVX-512F, that `x` holds R rows of `k_len` at stride
        // `x_rs` and `panel` `k_len` rows of 64 (checked above in debug builds), and that `out`
        // has R rows of `width` columns from here; lanes past `width` are masked off, so
        // nothing past the view's columns is read or written.
        unsafe {
            let mut acc = [[_mm512_setzero_ps(); 4]; R];
            if accumulate {
                for (r, acc_r) in acc.iter_mut().enumerate() {
                    let o_row = out.offset(r as isize * o_rs);
                    for v in 0..4 {
                        acc_r[v] = _mm512_maskz_loadu_ps(masks[v], o_row.wrapping_add(16 * v));
                    }
                }
            }
            for kk in 0..k_len {
                let w_row = panel.as_ptr().add(kk * COLS);
                let wv: [__m512; 4] = std::array::from_fn(|v| _mm512_loadu_ps(w_row.add(16 * v)));
                for (r, acc_r) in acc.iter_mut().enumerate() {
                    let xv = _mm512_set1_ps(*x.get_unchecked(r * x_rs + kk));
                    for v in 0..4 {
                        acc_r[v] = _mm512_fmadd_ps(xv, wv[v], acc_r[v]);
                    }
                }
            }
            for (r, acc_r) in acc.iter().enumerate() {
                let o_row = out.offset(r as isize * o_rs);
                for v in 0..4 {
                    _mm512_mask_storeu_ps(o_row.wrapping_add(16 * v), masks[v], acc_r[v]);
                }
            }
        }
    }
}

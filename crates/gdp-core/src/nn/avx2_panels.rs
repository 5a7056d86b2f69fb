//! The AVX2 panel kernel: rows times a weight matrix packed once in panels of 16 columns
//! ([`super::panels`]), for CPUs without AVX-512.
//!
//! On such a CPU (an AMD EPYC with AVX2 and FMA) `perf` put 16 % of a live stream's time in the
//! `gemm` crate packing Whisper's weights for every 53-row pass, and GdpNet's batch-1 products had
//! no packed path at all. Each call takes up to 6 rows times two 8-lane vectors: 12 accumulators,
//! two weight vectors and one broadcast, of the 16 registers. The sums are the same k-ordered
//! chains of fused multiply-adds as the AVX-512 kernel's, so both give the same bits. Panels of
//! f16 are widened on load (F16C), and each call on a block's first rows prefetches the next block
//! into L2 as it walks its own, one prefetch per weight row (a 64-byte line in f32, half of one in
//! f16).

#[cfg(target_arch = "x86_64")]
use super::panel_kernel::{by_row_count, PanelBlock, PanelKernel};

/// Two 8-lane vectors per weight row, six rows per call. Up to [`KERNEL`]'s `max_rows` (a live
/// stream's Whisper pass is 53 rows after the convolutions, 106 in them), beyond which the `gemm`
/// crate's cache blocking wins.
pub(super) static KERNEL: PanelKernel = PanelKernel {
    cols: 16,
    row_group: 6,
    max_rows: 128,
    product: product_any_rows,
    product_f16: Some(product_any_rows_f16),
};

/// Whether this kernel exists on this CPU (AVX2, FMA and F16C, which every AVX2 CPU has; std
/// caches the detection).
pub fn available() -> bool {
    #[cfg(target_arch = "x86_64")]
    return std::arch::is_x86_feature_detected!("avx2")
        && std::arch::is_x86_feature_detected!("fma")
        && std::arch::is_x86_feature_detected!("f16c");
    #[cfg(not(target_arch = "x86_64"))]
    false
}

/// SAFETY: as [`PanelKernel::product`], with AVX2, FMA and F16C.
unsafe fn product_any_rows(block: &PanelBlock) {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: passed on from the caller.
    unsafe {
        by_row_count!(block, avx2::panel_product<f32>, [6, 5, 4, 3, 2], 1)
    }
    #[cfg(not(target_arch = "x86_64"))]
    unreachable!("no AVX2 kernel off x86-64 ({} rows)", block.rows);
}

/// SAFETY: as [`PanelKernel::product`], with AVX2, FMA and F16C.
unsafe fn product_any_rows_f16(block: &PanelBlock<half::f16>) {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: passed on from the caller.
    unsafe {
        by_row_count!(block, avx2::panel_product<half::f16>, [6, 5, 4, 3, 2], 1)
    }
    #[cfg(not(target_arch = "x86_64"))]
    unreachable!("no AVX2 kernel off x86-64 ({} rows)", block.rows);
}

#[cfg(target_arch = "x86_64")]
mod avx2 {
    use std::arch::x86_64::*;

    use super::super::panel_kernel::PanelBlock;

    const COLS: usize = 16;

    /// A weight as the kernel loads it: eight at a time into f32 lanes.
    pub(super) trait Widen: Copy {
        /// SAFETY: eight values from `p` are readable; the CPU has AVX and F16C.
        unsafe fn load8(p: *const Self) -> __m256;
    }

    impl Widen for f32 {
        #[inline(always)]
        unsafe fn load8(p: *const f32) -> __m256 {
            // SAFETY: passed on from the caller.
            unsafe { _mm256_loadu_ps(p) }
        }
    }

    impl Widen for half::f16 {
        /// Exact: every f16 is an f32.
        #[inline(always)]
        unsafe fn load8(p: *const half::f16) -> __m256 {
            // SAFETY: passed on from the caller (`f16` is 16 bits, as the lanes read).
            unsafe { _mm256_cvtph_ps(_mm_loadu_si128(p.cast())) }
        }
    }

    /// Lane masks for the first `width` of 16 columns, per 8-lane vector.
    #[target_feature(enable = "avx2")]
    unsafe fn masks(width: usize) -> [__m256i; 2] {
        std::array::from_fn(|v| {
            let lanes = width.saturating_sub(8 * v).min(8) as i32;
            _mm256_cmpgt_epi32(
                _mm256_set1_epi32(lanes),
                _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7),
            )
        })
    }

    #[target_feature(enable = "avx2,fma,f16c")]
    pub(super) unsafe fn panel_product<const R: usize, W: Widen>(b: &PanelBlock<W>) {
        let PanelBlock {
            k_len,
            x,
            x_rs,
            panel,
            prefetch,
            width,
            out,
            o_rs,
            accumulate,
            ..
        } = *b;
        b.debug_check(R, COLS);
        let prefetch_rows = prefetch.len() / COLS;
        // SAFETY: the caller guarantees AVX2, FMA and F16C, that `x` holds R rows of `k_len` at
        // stride `x_rs` and `panel` `k_len` rows of 16 (checked above in debug builds), and that
        // `out` has R rows of `width` columns from here; lanes past `width` are masked off, so
        // nothing past the view's columns is read or written. Prefetches stay inside `prefetch`.
        unsafe {
            let masks = masks(width);
            let mut acc = [[_mm256_setzero_ps(); 2]; R];
            if accumulate {
                for (r, acc_r) in acc.iter_mut().enumerate() {
                    let o_row = out.offset(r as isize * o_rs);
                    for v in 0..2 {
                        acc_r[v] = _mm256_maskload_ps(o_row.wrapping_add(8 * v), masks[v]);
                    }
                }
            }
            for kk in 0..k_len {
                let w_row = panel.as_ptr().add(kk * COLS);
                let w0 = W::load8(w_row);
                let w1 = W::load8(w_row.add(8));
                if kk < prefetch_rows {
                    _mm_prefetch::<_MM_HINT_T1>(prefetch.as_ptr().add(kk * COLS).cast());
                }
                for (r, acc_r) in acc.iter_mut().enumerate() {
                    let xv = _mm256_broadcast_ss(x.get_unchecked(r * x_rs + kk));
                    acc_r[0] = _mm256_fmadd_ps(xv, w0, acc_r[0]);
                    acc_r[1] = _mm256_fmadd_ps(xv, w1, acc_r[1]);
                }
            }
            for (r, acc_r) in acc.iter().enumerate() {
                let o_row = out.offset(r as isize * o_rs);
                for v in 0..2 {
                    _mm256_maskstore_ps(o_row.wrapping_add(8 * v), masks[v], acc_r[v]);
                }
            }
        }
    }
}

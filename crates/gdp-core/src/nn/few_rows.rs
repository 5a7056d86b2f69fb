//! Products of a few rows with a weight matrix packed once, in panels of 64 columns.
//!
//! The `gemm` crate packs the right-hand matrix into its own layout on every call, which a large
//! product amortises. GdpNet at batch 1 multiplies 16 rows by the 384×576 frame-product matrix and
//! one row by the 50×15069 output layer per animation frame; `perf` put ~70 % of that time in the
//! packing. Here the weights are packed once (the first time a few-row product needs them) into
//! panels of 64 columns, each `[K, 64]` contiguous, and each group of up to 4 rows walks a panel
//! front to back with 16 AVX-512 accumulators. Each output is the same k-ordered chain of fused
//! multiply-adds whatever the row count or the column split, so results do not depend on either.

use ndarray::{ArrayView2, ArrayViewMut2, Axis};
use rayon::prelude::*;

/// Products with at most this many rows take this path (where the CPU has AVX-512).
pub const MAX_ROWS: usize = 32;
/// Columns per panel: four 16-lane vectors.
const PANEL_COLS: usize = 64;
/// Weight rows per pass over the row groups: 96 × 64 × 4 B = 24 KiB.
const K_BLOCK: usize = 96;
/// A product is split over the pool's threads when its weights are at least this big (they do not
/// stay in one core's L2 beside the rest of the network, so the product waits on memory and two
/// cores' caches and bandwidth halve it) ...
const PARALLEL_MIN_WEIGHT_BYTES: usize = 1 << 20;
/// ... or it is at least this much work. Splitting costs a few µs when the other worker is awake
/// (as [`super::hot_workers`] keeps it through a batch-1 loop) and tens of µs when it must be woken.
/// GdpNet at batch 1, N = 5023, 2 threads, hot workers: 6.4–7.0k frames/s splitting only the 3 MB
/// output layer, 7.5–8.9k also splitting the 16 × 384 × 576 frame products (3.5M MACs), no gain
/// from splitting the sub-million-MAC products below those.
const PARALLEL_MIN_MACS: usize = 1 << 21;

/// Whether this path exists on this CPU (AVX-512F; std caches the detection).
pub fn available() -> bool {
    #[cfg(target_arch = "x86_64")]
    return std::arch::is_x86_feature_detected!("avx512f");
    #[cfg(not(target_arch = "x86_64"))]
    false
}

/// A `[K, N]` matrix as `ceil(N / 64)` panels of `[K, 64]`, the last one zero-padded.
#[derive(Debug, Clone)]
pub struct Panels {
    k: usize,
    n: usize,
    data: Vec<f32>,
}

impl Panels {
    /// `None` where the CPU lacks the kernel.
    pub fn pack(w: ArrayView2<f32>) -> Option<Self> {
        if !available() {
            return None;
        }
        let (k, n) = w.dim();
        let panels = n.div_ceil(PANEL_COLS);
        let mut data = vec![0.0f32; panels * k * PANEL_COLS];
        // (With K = 0 there is nothing to pack.)
        for (p, panel) in data
            .chunks_exact_mut((k * PANEL_COLS).max(1))
            .enumerate()
            .take(panels)
        {
            let c0 = p * PANEL_COLS;
            let width = (n - c0).min(PANEL_COLS);
            for (row, dst) in panel.chunks_exact_mut(PANEL_COLS).enumerate() {
                for (c, d) in dst[..width].iter_mut().enumerate() {
                    *d = w[[row, c0 + c]];
                }
            }
        }
        Some(Self { k, n, data })
    }

    pub fn dims(&self) -> (usize, usize) {
        (self.k, self.n)
    }
}

/// `out = x · w` for `x` `[M, K]` with M ≤ [`MAX_ROWS`] and `out` `[M, N]` with unit column
/// stride; returns `false`, touching nothing, for other shapes. Panels are split over the rayon
/// pool when the product is large enough.
pub fn matmul(x: ArrayView2<f32>, w: &Panels, mut out: ArrayViewMut2<f32>) -> bool {
    let (m, k) = x.dim();
    if m > MAX_ROWS || (k, out.ncols()) != w.dims() || out.nrows() != m || out.strides()[1] != 1 {
        return false;
    }
    let x = x.as_standard_layout();
    let threads = rayon::current_num_threads();
    let n = w.n;
    let large = w.data.len() * 4 >= PARALLEL_MIN_WEIGHT_BYTES || m * n * k >= PARALLEL_MIN_MACS;
    if threads > 1 && large && n >= 2 * PANEL_COLS {
        let cols = n.div_ceil(threads).next_multiple_of(PANEL_COLS);
        out.axis_chunks_iter_mut(Axis(1), cols)
            .into_par_iter()
            .enumerate()
            .for_each(|(i, o)| matmul_serial(x.view(), w, i * cols / PANEL_COLS, o));
    } else {
        matmul_serial(x.view(), w, 0, out);
    }
    true
}

/// `out` = `x` (standard layout) times the panels from `first_panel` on, as many as `out` has
/// columns for.
fn matmul_serial(x: ArrayView2<f32>, w: &Panels, first_panel: usize, mut out: ArrayViewMut2<f32>) {
    let (m, k) = x.dim();
    let n = out.ncols();
    let o_rs = out.strides()[0];
    let panel_len = k * PANEL_COLS;
    let x = x.as_slice().expect("standard layout");
    // Panel by panel, K_BLOCK weight rows at a time (24 KiB, held in L1 while every row group
    // reads them); later blocks continue the sums the first one stored.
    for (p, c0) in (0..n).step_by(PANEL_COLS).enumerate() {
        let panel = &w.data[(first_panel + p) * panel_len..][..panel_len];
        let width = (n - c0).min(PANEL_COLS);
        // K = 0 still makes one pass, which stores the zero sums.
        for k0 in (0..k.max(1)).step_by(K_BLOCK) {
            let k_len = k.saturating_sub(k0).min(K_BLOCK);
            let block = &panel[k0 * PANEL_COLS..(k0 + k_len) * PANEL_COLS];
            for r0 in (0..m).step_by(4) {
                let r_count = m.min(r0 + 4) - r0;
                let rows = &x[r0 * k + k0..];
                #[cfg(target_arch = "x86_64")]
                // SAFETY: `matmul` is only reached with AVX-512F (`Panels::pack` checked it).
                // `rows` starts at (r0, k0) of the contiguous `x` and holds `r_count` rows of
                // stride K from there, `block` holds `k_len` rows of 64, and the kernel touches
                // `width` columns of `r_count` rows of `out` from (r0, c0), all inside the view.
                unsafe {
                    let block = avx512::PanelBlock {
                        k_len,
                        x: rows,
                        x_rs: k,
                        panel: block,
                        width,
                        out: out.as_mut_ptr().offset(r0 as isize * o_rs).add(c0),
                        o_rs,
                        accumulate: k0 > 0,
                    };
                    match r_count {
                        4 => avx512::panel_product::<4>(block),
                        3 => avx512::panel_product::<3>(block),
                        2 => avx512::panel_product::<2>(block),
                        _ => avx512::panel_product::<1>(block),
                    }
                }
                #[cfg(not(target_arch = "x86_64"))]
                unreachable!(
                    "Panels are only packed on x86-64: {r_count}×{width} {}",
                    rows.len() + block.len()
                );
            }
        }
    }
}

#[cfg(target_arch = "x86_64")]
mod avx512 {
    use std::arch::x86_64::*;

    use super::PANEL_COLS;

    /// One call's operands: R rows of `x` (`k_len` values each, row stride `x_rs`) times a
    /// `[k_len, 64]` panel block, into the first `width` columns of R rows of `out` (row stride
    /// `o_rs`): stored, or added to what is there when `accumulate` (the same chain of fused
    /// multiply-adds as one longer block).
    pub(super) struct PanelBlock<'a> {
        pub k_len: usize,
        pub x: &'a [f32],
        pub x_rs: usize,
        pub panel: &'a [f32],
        pub width: usize,
        pub out: *mut f32,
        pub o_rs: isize,
        pub accumulate: bool,
    }

    #[target_feature(enable = "avx512f")]
    pub(super) unsafe fn panel_product<const R: usize>(
        PanelBlock {
            k_len,
            x,
            x_rs,
            panel,
            width,
            out,
            o_rs,
            accumulate,
        }: PanelBlock,
    ) {
        debug_assert!(
            (R == 0 || k_len == 0 || x.len() >= (R - 1) * x_rs + k_len)
                && panel.len() >= k_len * PANEL_COLS
                && width <= PANEL_COLS
        );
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
                let w_row = panel.as_ptr().add(kk * PANEL_COLS);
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

#[cfg(test)]
mod tests {
    use super::*;
    use ndarray::{s, Array, Array2};

    fn naive(x: &Array2<f32>, w: ArrayView2<f32>) -> Array2<f32> {
        Array2::from_shape_fn((x.nrows(), w.ncols()), |(r, c)| {
            (0..x.ncols())
                .map(|i| x[[r, i]] as f64 * w[[i, c]] as f64)
                .sum::<f64>() as f32
        })
    }

    #[test]
    fn matches_the_product_for_every_row_count_and_column_tail() {
        if !available() {
            eprintln!("skipped: this CPU has no AVX-512F");
            return;
        }
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .expect("pool");
        for (m, k, n) in [
            (1, 50, 15069),
            (16, 384, 576),
            (3, 7, 5),
            (5, 1, 130),
            (32, 33, 64),
            (2, 0, 9),
        ] {
            let x =
                Array::from_shape_fn((m, k), |(r, i)| ((r * 5 + i * 3) % 11) as f32 / 11.0 - 0.4);
            let w =
                Array::from_shape_fn((k, n + 3), |(i, c)| ((i * 7 + c) % 13) as f32 / 13.0 - 0.5);
            // Packed from a column slice (row stride n + 3).
            let w = w.slice(s![.., ..n]);
            let want = naive(&x, w);
            let panels = Panels::pack(w).expect("AVX-512F");
            for threads in [1, 2] {
                let mut got = Array2::from_elem((m, n), f32::NAN);
                let ran = if threads == 1 {
                    matmul(x.view(), &panels, got.view_mut())
                } else {
                    pool.install(|| matmul(x.view(), &panels, got.view_mut()))
                };
                assert!(ran, "{m}×{k}·{k}×{n} took the path");
                let err = (&got - &want).mapv(f32::abs).fold(0.0f32, |a, &v| a.max(v));
                assert!(
                    err < 1e-4,
                    "{m}×{k}·{k}×{n}, {threads} threads: max error {err}"
                );
            }
        }
    }

    #[test]
    fn splits_do_not_change_a_single_bit() {
        if !available() {
            eprintln!("skipped: this CPU has no AVX-512F");
            return;
        }
        let (m, k, n) = (9, 384, 1000);
        let x = Array::from_shape_fn((m, k), |(r, i)| {
            ((r * 31 + i * 17) % 101) as f32 / 37.0 - 1.3
        });
        let w = Array::from_shape_fn((k, n), |(i, c)| ((i * 13 + c * 7) % 89) as f32 / 41.0 - 1.1);
        let panels = Panels::pack(w.view()).expect("AVX-512F");
        let mut whole = Array2::zeros((m, n));
        assert!(matmul(x.view(), &panels, whole.view_mut()));
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .expect("pool");
        let mut split = Array2::zeros((m, n));
        assert!(pool.install(|| matmul(x.view(), &panels, split.view_mut())));
        assert_eq!(whole, split, "column split");
        for r in 0..m {
            let mut one = Array2::zeros((1, n));
            assert!(matmul(x.slice(s![r..r + 1, ..]), &panels, one.view_mut()));
            assert_eq!(one.row(0), whole.row(r), "row {r} alone");
        }
    }

    #[test]
    fn declines_what_it_cannot_take() {
        let Some(panels) = Panels::pack(Array2::<f32>::zeros((4, 8)).view()) else {
            eprintln!("skipped: this CPU has no AVX-512F");
            return;
        };
        for (m, k, n) in [(MAX_ROWS + 1, 4, 8), (2, 5, 8), (2, 4, 9)] {
            let x = Array2::<f32>::zeros((m, k));
            let mut out = Array2::<f32>::from_elem((m, n), 7.0);
            assert!(
                !matmul(x.view(), &panels, out.view_mut()),
                "{m}×{k}·[4, 8] into {n} columns"
            );
            assert!(out.iter().all(|&v| v == 7.0), "untouched");
        }
        // An output with a column stride (a transposed view) goes to the general path too.
        let x = Array2::<f32>::zeros((2, 4));
        let mut out_t = Array2::<f32>::from_elem((8, 2), 7.0);
        assert!(!matmul(x.view(), &panels, out_t.view_mut().reversed_axes()));
    }
}

//! The interface between the packed-panel products ([`super::panels`]) and their kernels
//! ([`super::few_rows`] for AVX-512, [`super::avx2_panels`] for AVX2): one call's operands, a
//! kernel's shape, and the dispatch on row count. Kernels import this, never the panels.

use half::f16;

/// One kernel call's operands: `rows` rows of `x` (`k_len` values each, row stride `x_rs`) times
/// a `[k_len, cols]` panel block of `W` (f32 or f16), into the first `width` columns of `rows`
/// rows of `out` (row stride `o_rs`): stored, or added to what is there when `accumulate` (the
/// same chain of fused multiply-adds as one longer block). `prefetch` is the block the next calls
/// read (empty for all but a block's first row group), for the kernel to fetch into L2 as it goes.
pub(super) struct PanelBlock<'a, W = f32> {
    pub rows: usize,
    pub k_len: usize,
    pub x: &'a [f32],
    pub x_rs: usize,
    pub panel: &'a [W],
    pub prefetch: &'a [W],
    pub width: usize,
    pub out: *mut f32,
    pub o_rs: isize,
    pub accumulate: bool,
}

/// `$kernel::<R>($block)` with R = `$block.rows`, one of the row counts listed (the last one
/// listed for any other): each kernel is compiled for every row count it takes, so that its
/// accumulators stay in registers.
macro_rules! by_row_count {
    ($block:expr, $module:ident::$kernel:ident, [$($rows:literal),*], $otherwise:literal) => {
        match $block.rows {
            $($rows => $module::$kernel::<$rows>($block),)*
            _ => $module::$kernel::<$otherwise>($block),
        }
    };
    // A kernel generic over the panels' element type too.
    ($block:expr, $module:ident::$kernel:ident<$elem:ty>, [$($rows:literal),*], $otherwise:literal) => {
        match $block.rows {
            $($rows => $module::$kernel::<$rows, $elem>($block),)*
            _ => $module::$kernel::<$otherwise, $elem>($block),
        }
    };
}
pub(super) use by_row_count;

impl<W> PanelBlock<'_, W> {
    /// In debug builds, that `x` holds `rows` rows of `k_len` and `panel` `k_len` rows of `cols`.
    pub(super) fn debug_check(&self, rows: usize, cols: usize) {
        debug_assert!(
            (rows == 0 || self.k_len == 0 || self.x.len() >= (rows - 1) * self.x_rs + self.k_len)
                && self.panel.len() >= self.k_len * cols
                && self.width <= cols
        );
    }
}

/// A panel width, the rows one call takes, and the call.
#[derive(Debug, Clone, Copy)]
pub struct PanelKernel {
    /// Columns per panel.
    pub(super) cols: usize,
    /// Rows per call (fewer at the end).
    pub(super) row_group: usize,
    /// Products with more rows than this go to the `gemm` crate, whose cache blocking wins there.
    pub max_rows: usize,
    /// SAFETY (for callers): the CPU has the kernel's features, `x` holds `rows` rows of `k_len`
    /// at stride `x_rs` from its start, `panel` `k_len` rows of `cols`, `width ≤ cols`, and `out`
    /// has `rows` rows of `width` columns from where it points.
    pub(super) product: unsafe fn(&PanelBlock),
    /// The same for panels of f16, where the kernel reads them.
    pub(super) product_f16: Option<unsafe fn(&PanelBlock<f16>)>,
}

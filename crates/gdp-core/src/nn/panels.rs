//! A constant weight matrix packed once into column panels, and the product of rows with it.
//!
//! The `gemm` crate packs the right-hand matrix into its own layout on every call, which a large
//! product amortises and a small one does not: GdpNet at batch 1 (16 rows) and a live stream's
//! Whisper pass (53 rows) spend a large share of their time packing. Here the weights are packed
//! once into panels `[K, cols]`, each contiguous, and each group of rows walks a panel front to
//! back, one broadcast of `x` and one fused multiply-add per weight vector. The kernel is the kernel
//! path's ([`super::kernel_path`]): 64-column panels with AVX-512 ([`super::few_rows`]), 16-column
//! panels with AVX2 and FMA ([`super::avx2_panels`]). Each output is the same k-ordered chain of
//! fused multiply-adds whatever the kernel, the row count or the column split, so results depend
//! on none of them.
//!
//! Two things keep the weights coming from memory fast enough, where a product's weights are not in
//! the caches (a live stream's Whisper pass streams 28 MB of them, more than a core's share of L3,
//! and a paced stream sleeps between passes): the first row group of each block prefetches the next
//! block into L2, and weights that are all exactly f16 values (Whisper's ship as f16) are held as
//! f16 where the kernel reads them, half the bytes, widened in the kernel to the same f32 values, so
//! to the same bits.

use half::f16;
use ndarray::{ArrayView2, ArrayViewMut2, Axis};
use rayon::prelude::*;

use super::kernel_path;
use super::panel_kernel::{PanelBlock, PanelKernel};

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
/// Bytes of one panel's weight rows held in L1 while every row group reads them, in f32 (f16 panels
/// take the same rows, in half the bytes).
const BLOCK_BYTES: usize = 24 << 10;

impl PanelKernel {
    /// The kernel of the process's [`KernelPath`], if it has one.
    pub(super) fn for_selected_path() -> Option<&'static PanelKernel> {
        let path = kernel_path::selected();
        if path.uses_avx512_panels() {
            Some(&super::few_rows::KERNEL)
        } else if path.uses_avx2_panels() {
            Some(&super::avx2_panels::KERNEL)
        } else {
            None
        }
    }
}

/// The most rows a product of a constant weight takes on the packed panels of the process's kernel
/// path (32 with AVX-512, 128 with AVX2, 0 on the `gemm` path): products of this many rows or fewer
/// have the same bits whatever their row count.
pub fn max_rows() -> usize {
    PanelKernel::for_selected_path().map_or(0, |k| k.max_rows)
}

/// A `[K, N]` matrix as `ceil(N / cols)` panels of `[K, cols]`, the last one zero-padded, for
/// one [`PanelKernel`].
#[derive(Debug, Clone)]
pub struct Panels {
    k: usize,
    n: usize,
    kernel: &'static PanelKernel,
    data: PanelData,
}

/// The panels' values, and the kernel call that reads them.
#[derive(Debug, Clone)]
enum PanelData {
    F32(Vec<f32>),
    /// Every weight exactly an f16: the same values in half the bytes.
    F16(Vec<f16>, unsafe fn(&PanelBlock<f16>)),
}

/// `w` as f16 if every value is exactly one (the same bits back in f32).
fn exactly_f16(w: ArrayView2<f32>) -> bool {
    w.iter()
        .all(|&v| f16::from_f32(v).to_f32().to_bits() == v.to_bits())
}

/// `w`'s values converted by `convert` and laid out in panels of `cols` columns.
fn pack_panels<V: Copy, W: Copy + Default>(
    w: ArrayView2<V>,
    cols: usize,
    convert: impl Fn(V) -> W,
) -> Vec<W> {
    let (k, n) = w.dim();
    let panels = n.div_ceil(cols);
    let mut data = vec![W::default(); panels * k * cols];
    // (With K = 0 there is nothing to pack.)
    for (p, panel) in data
        .chunks_exact_mut((k * cols).max(1))
        .enumerate()
        .take(panels)
    {
        let c0 = p * cols;
        let width = (n - c0).min(cols);
        for (row, dst) in panel.chunks_exact_mut(cols).enumerate() {
            for (c, d) in dst[..width].iter_mut().enumerate() {
                *d = convert(w[[row, c0 + c]]);
            }
        }
    }
    data
}

impl Panels {
    /// For the kernel path's panel kernel (f16 where the path allows); `None` where it has none.
    pub fn pack(w: ArrayView2<f32>) -> Option<Self> {
        let allow_f16 = kernel_path::selected().allows_f16_panels();
        PanelKernel::for_selected_path().map(|kernel| Self::pack_for(w, kernel, allow_f16))
    }

    /// In f16 if `allow_f16`, the kernel reads f16 and every value is exactly one; else in f32.
    pub(super) fn pack_for(
        w: ArrayView2<f32>,
        kernel: &'static PanelKernel,
        allow_f16: bool,
    ) -> Self {
        let exact = || allow_f16 && exactly_f16(w);
        Self::pack_values(w, kernel, exact, f16::from_f32, |v| v)
    }

    /// For the kernel path's panel kernel, from f16 values: kept in f16 where the path allows and
    /// the kernel reads f16, else widened to f32; `None` where the path has no panel kernel.
    pub fn pack_f16(w: ArrayView2<f16>) -> Option<Self> {
        let allow_f16 = kernel_path::selected().allows_f16_panels();
        PanelKernel::for_selected_path()
            .map(|kernel| Self::pack_values(w, kernel, || allow_f16, |v| v, f16::to_f32))
    }

    /// `w` in f16 panels (`to_f16`) where the kernel reads f16 and `as_f16` says so (asked only
    /// then), else in f32 panels (`to_f32`).
    fn pack_values<V: Copy>(
        w: ArrayView2<V>,
        kernel: &'static PanelKernel,
        as_f16: impl FnOnce() -> bool,
        to_f16: impl Fn(V) -> f16,
        to_f32: impl Fn(V) -> f32,
    ) -> Self {
        let (k, n) = w.dim();
        let data = match kernel.product_f16 {
            Some(product) if as_f16() => {
                PanelData::F16(pack_panels(w, kernel.cols, to_f16), product)
            }
            _ => PanelData::F32(pack_panels(w, kernel.cols, to_f32)),
        };
        Self { k, n, kernel, data }
    }

    pub fn dims(&self) -> (usize, usize) {
        (self.k, self.n)
    }

    /// Whether the values are held as f16.
    #[cfg(test)]
    pub fn is_f16(&self) -> bool {
        matches!(self.data, PanelData::F16(..))
    }

    /// Bytes of packed weights.
    pub fn weight_bytes(&self) -> usize {
        match &self.data {
            PanelData::F32(d) => std::mem::size_of_val(&d[..]),
            PanelData::F16(d, _) => std::mem::size_of_val(&d[..]),
        }
    }

    /// The most rows a product with these panels takes.
    pub fn max_rows(&self) -> usize {
        self.kernel.max_rows
    }
}

/// `out = x · w` for `x` `[M, K]` with M ≤ [`Panels::max_rows`] and `out` `[M, N]` with unit
/// column stride; returns `false`, touching nothing, for other shapes. Panels are split over the
/// rayon pool when the product is large enough.
pub fn matmul(x: ArrayView2<f32>, w: &Panels, mut out: ArrayViewMut2<f32>) -> bool {
    let (m, k) = x.dim();
    if m > w.max_rows() || (k, out.ncols()) != w.dims() || out.nrows() != m || out.strides()[1] != 1
    {
        return false;
    }
    let x = x.as_standard_layout();
    let threads = rayon::current_num_threads();
    let (n, cols) = (w.n, w.kernel.cols);
    let large = w.weight_bytes() >= PARALLEL_MIN_WEIGHT_BYTES || m * n * k >= PARALLEL_MIN_MACS;
    let serial = |first_panel, out| match &w.data {
        PanelData::F32(data) => {
            matmul_serial(x.view(), w, data, w.kernel.product, first_panel, out)
        }
        PanelData::F16(data, product) => {
            matmul_serial(x.view(), w, data, *product, first_panel, out)
        }
    };
    if threads > 1 && large && n >= 2 * cols {
        let split = n.div_ceil(threads).next_multiple_of(cols);
        out.axis_chunks_iter_mut(Axis(1), split)
            .into_par_iter()
            .enumerate()
            .for_each(|(i, o)| serial(i * split / cols, o));
    } else {
        serial(0, out);
    }
    true
}

/// `out` = `x` (standard layout) times the panels `data` of `w` from `first_panel` on, as many as
/// `out` has columns for, by `product`.
fn matmul_serial<W>(
    x: ArrayView2<f32>,
    w: &Panels,
    data: &[W],
    product: unsafe fn(&PanelBlock<W>),
    first_panel: usize,
    mut out: ArrayViewMut2<f32>,
) {
    let (m, k) = x.dim();
    let n = out.ncols();
    let o_rs = out.strides()[0];
    let PanelKernel {
        cols, row_group, ..
    } = *w.kernel;
    let panel_len = k * cols;
    let k_block = BLOCK_BYTES / (4 * cols);
    let x = x.as_slice().expect("standard layout");
    // This call's panels, which the prefetches stay inside.
    let data = &data[first_panel * panel_len..][..n.div_ceil(cols) * panel_len];
    // Panel by panel, `k_block` weight rows at a time; later blocks continue the sums the first
    // one stored.
    for (p, c0) in (0..n).step_by(cols).enumerate() {
        let width = (n - c0).min(cols);
        // K = 0 still makes one pass, which stores the zero sums.
        for k0 in (0..k.max(1)).step_by(k_block) {
            let k_len = k.saturating_sub(k0).min(k_block);
            let start = p * panel_len + k0 * cols;
            let (block, after) = data[start..].split_at(k_len * cols);
            let next = &after[..after.len().min(k_block * cols)];
            for r0 in (0..m).step_by(row_group) {
                let call = PanelBlock {
                    rows: m.min(r0 + row_group) - r0,
                    k_len,
                    x: &x[r0 * k + k0..],
                    x_rs: k,
                    panel: block,
                    prefetch: if r0 == 0 { next } else { &[] },
                    width,
                    // SAFETY: (r0, c0) is inside `out` (r0 < m, c0 < n).
                    out: unsafe { out.as_mut_ptr().offset(r0 as isize * o_rs).add(c0) },
                    o_rs,
                    accumulate: k0 > 0,
                };
                // SAFETY: `Panels` are packed only for a kernel this CPU runs; `call.x` starts at
                // (r0, k0) of the contiguous `x` and holds `rows` rows of stride K from there,
                // `block` holds `k_len` rows of `cols`, and `width` columns of `rows` rows of
                // `out` from (r0, c0) lie inside the view.
                unsafe { product(&call) };
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::nn::kernel_path::KernelPath;
    use ndarray::{s, Array, Array2};

    fn naive(x: &Array2<f32>, w: ArrayView2<f32>) -> Array2<f32> {
        Array2::from_shape_fn((x.nrows(), w.ncols()), |(r, c)| {
            (0..x.ncols())
                .map(|i| x[[r, i]] as f64 * w[[i, c]] as f64)
                .sum::<f64>() as f32
        })
    }

    /// Every kernel this CPU runs (AVX-512 CPUs run the AVX2 one too).
    fn kernels() -> Vec<&'static PanelKernel> {
        // Every panel kernel this CPU has, whatever the process's kernel path.
        let mut all = Vec::new();
        for (path, kernel) in [
            (KernelPath::Avx512, &super::super::few_rows::KERNEL),
            (KernelPath::Avx2F16, &super::super::avx2_panels::KERNEL),
        ] {
            match path.missing() {
                None => all.push(kernel),
                Some(lacking) => crate::testing::not_run(
                    &format!("nn::panels tests of the {}-column kernel", kernel.cols),
                    lacking,
                ),
            }
        }
        all
    }

    /// Each kernel's panels of `w`: in f32, and in f16 too where the kernel reads f16 and `w`'s
    /// values are all f16 (they must be).
    fn packings(w: ArrayView2<f32>, kernel: &'static PanelKernel) -> impl Iterator<Item = Panels> {
        let f16 = kernel.product_f16.map(|_| {
            let panels = Panels::pack_for(w, kernel, true);
            assert!(panels.is_f16(), "f16 values packed as f32");
            panels
        });
        std::iter::once(Panels::pack_for(w, kernel, false)).chain(f16)
    }

    #[test]
    fn matches_the_product_for_every_row_count_and_column_tail() {
        let pool = crate::testing::pool(2);
        for kernel in kernels() {
            for (m, k, n) in [
                (1, 50, 15069),
                (16, 384, 576),
                (53, 384, 1536),
                (3, 7, 5),
                (5, 1, 130),
                (32, 33, 64),
                (13, 500, 17),
                (2, 0, 9),
            ] {
                let m = m.min(kernel.max_rows);
                let x = Array::from_shape_fn((m, k), |(r, i)| {
                    ((r * 5 + i * 3) % 11) as f32 / 11.0 - 0.4
                });
                // (Sixteenths: exactly f16 values.)
                let w = Array::from_shape_fn((k, n + 3), |(i, c)| {
                    ((i * 7 + c) % 13) as f32 / 16.0 - 0.5
                });
                // Packed from a column slice (row stride n + 3).
                let w = w.slice(s![.., ..n]);
                let want = naive(&x, w);
                for (panels, threads) in packings(w, kernel).flat_map(|p| [(p.clone(), 1), (p, 2)])
                {
                    let mut got = Array2::from_elem((m, n), f32::NAN);
                    let ran = if threads == 1 {
                        matmul(x.view(), &panels, got.view_mut())
                    } else {
                        pool.install(|| matmul(x.view(), &panels, got.view_mut()))
                    };
                    let what = format!(
                        "{m}×{k}·{k}×{n}, {} columns, f16 {}, {threads} threads",
                        kernel.cols,
                        panels.is_f16()
                    );
                    assert!(ran, "{what}: not taken");
                    let err = (&got - &want).mapv(f32::abs).fold(0.0f32, |a, &v| a.max(v));
                    assert!(err < 1e-4, "{what}: max error {err}");
                }
            }
        }
    }

    #[test]
    fn kernels_splits_and_row_counts_do_not_change_a_single_bit() {
        let (m, k, n) = (9, 384, 1000);
        let x = Array::from_shape_fn((m, k), |(r, i)| {
            ((r * 31 + i * 17) % 101) as f32 / 37.0 - 1.3
        });
        // (64ths: exactly f16 values, so that the f16 panels hold the same weights.)
        let w = Array::from_shape_fn((k, n), |(i, c)| {
            ((i * 13 + c * 7) % 89) as f32 / 64.0 - 0.75
        });
        let pool = crate::testing::pool(2);
        let mut first: Option<Array2<f32>> = None;
        for (kernel, panels) in kernels()
            .into_iter()
            .flat_map(|kernel| packings(w.view(), kernel).map(move |p| (kernel, p)))
        {
            let mut whole = Array2::zeros((m, n));
            assert!(matmul(x.view(), &panels, whole.view_mut()));
            let mut split = Array2::zeros((m, n));
            assert!(pool.install(|| matmul(x.view(), &panels, split.view_mut())));
            assert_eq!(whole, split, "{} columns: column split", kernel.cols);
            for r in 0..m {
                let mut one = Array2::zeros((1, n));
                assert!(matmul(x.slice(s![r..r + 1, ..]), &panels, one.view_mut()));
                assert_eq!(
                    one.row(0),
                    whole.row(r),
                    "{} columns: row {r} alone",
                    kernel.cols
                );
            }
            match &first {
                Some(f) => assert_eq!(
                    f,
                    &whole,
                    "{} columns, f16 {}, against the first kernel",
                    kernel.cols,
                    panels.is_f16()
                ),
                None => first = Some(whole),
            }
        }
    }

    #[test]
    fn declines_what_it_cannot_take() {
        for kernel in kernels() {
            let panels = Panels::pack_for(Array2::<f32>::zeros((4, 8)).view(), kernel, true);
            for (m, k, n) in [(kernel.max_rows + 1, 4, 8), (2, 5, 8), (2, 4, 9)] {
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

    #[test]
    fn f16_only_where_every_weight_is_exactly_one() {
        let f16 = |values: &[f32]| {
            exactly_f16(ndarray::ArrayView2::from_shape((1, values.len()), values).unwrap())
        };
        assert!(f16(&[0.5, -0.0, 65504.0, 2f32.powi(-24), -3.25]));
        // Not an f16: a tenth, past the largest f16, below the smallest, a mantissa bit too many.
        for v in [0.1, 65520.0, 2f32.powi(-26), 1.0 + 2f32.powi(-11)] {
            assert!(!f16(&[0.5, v]), "{v}");
        }
        for kernel in kernels() {
            let w = Array2::from_elem((3, 20), 0.1f32);
            assert!(!Panels::pack_for(w.view(), kernel, true).is_f16());
        }
    }
}

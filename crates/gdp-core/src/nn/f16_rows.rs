//! Products of many rows with a weight held as the file's f16 `[out, in]` rows, read in place.
//!
//! Whisper's weights ship as f16. To multiply them, the `gemm` crate needs them in f32: for the base
//! encoder 80 MB of fresh memory (its page faults and the conversion were a quarter of a 5 s clip's
//! process on an AVX2 CPU), which `gemm` then packs again on every product. Here each output is the
//! dot product of an input row and a weight row, both contiguous along K: each call takes a few
//! input rows and six weight rows ([`Lanes`]: with AVX2 two rows, twelve 8-lane accumulators of
//! the 16 registers; with AVX-512 four rows, 24 16-lane accumulators of the 32). Rows are taken
//! in blocks that stay in L2 while the weights stream past them once per block, K in blocks whose
//! six weight rows, widened to f32 once per row block (F16C, exact), stay in L1 for every call.
//! (Three rows by four weights, widened in the loop, needed all 16 registers: the compiler spilled
//! and shuffled them, and the product ran at half the `gemm` crate's rate.)
//!
//! Each output is summed in one fixed order for each [`Lanes`] (the lanes over a K block, the lanes
//! added pairwise, the K remainder after them, block after block), so the result depends neither on
//! the row count nor on how outputs are split between threads; it differs from `gemm`'s, the panels'
//! and the other lane width's sums in rounding only.

use half::f16;
use ndarray::{ArrayView2, ArrayViewMut2, Axis};
use rayon::prelude::*;

/// Input rows per block: 128 rows of [`K_BLOCK`] f32 (256 KB) stay in L2 while the weights stream
/// past them (widened once per block: a 5 s window's 250 rows are two).
const ROW_BLOCK: usize = 128;
/// Weight columns per block: six rows of 512, widened to f32 (12 KB), stay in L1 while a row block
/// walks them.
const K_BLOCK: usize = 512;
/// Weight rows per kernel call (input rows: [`Lanes::rows`]).
const OUTS: usize = 6;
/// A product is split over the pool's threads, by outputs, from this many multiply-adds on.
const PARALLEL_MIN_MACS: usize = 1 << 21;

/// The vector width the kernel multiplies with.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Lanes {
    /// Eight lanes: AVX2, FMA and F16C (the AVX2 panels' requirement).
    Avx2,
    /// Sixteen lanes: AVX-512F and AVX-512VL beside those.
    Avx512,
}

impl Lanes {
    /// Whether this CPU runs the kernel at this width.
    pub fn available(self) -> bool {
        let avx2 = super::avx2_panels::available();
        match self {
            Lanes::Avx2 => avx2,
            Lanes::Avx512 => avx2 && super::few_rows::available() && avx512vl(),
        }
    }

    /// Input rows per kernel call: as many as leave room, beside their `OUTS` accumulators each,
    /// for the input rows' vectors and one weight vector in the registers.
    fn rows(self) -> usize {
        match self {
            Lanes::Avx2 => 2,
            Lanes::Avx512 => 4,
        }
    }
}

/// Whether the CPU has AVX-512VL (std caches the detection).
fn avx512vl() -> bool {
    #[cfg(target_arch = "x86_64")]
    return std::arch::is_x86_feature_detected!("avx512vl");
    #[cfg(not(target_arch = "x86_64"))]
    false
}

/// `out = x · wᵀ`: `x` `[M, K]` (any strides), `w` the `[N, K]` rows of a weight in row-major
/// order, `out` `[M, N]` with unit column stride, multiplied `lanes` wide. Panics if the shapes
/// disagree or the CPU lacks the `lanes` (callers check both: a kernel path that selects this
/// kernel requires them).
pub fn matmul(lanes: Lanes, x: ArrayView2<f32>, w: &[f16], mut out: ArrayViewMut2<f32>) {
    let (m, k) = x.dim();
    let n = out.ncols();
    assert!(
        w.len() == n * k && out.nrows() == m && (out.strides()[1] == 1 || n <= 1),
        "f16_rows::matmul: [{m}, {k}] · [{n}, {k}] ({} weights) into {:?}",
        w.len(),
        out.dim()
    );
    assert!(
        lanes.available(),
        "f16_rows::matmul: this CPU lacks {lanes:?}"
    );
    if m == 0 || n == 0 {
        return;
    }
    let x = x.as_standard_layout();
    let threads = rayon::current_num_threads();
    if threads > 1 && m * n * k >= PARALLEL_MIN_MACS && n >= 2 * OUTS {
        let split = n.div_ceil(threads).next_multiple_of(OUTS);
        out.axis_chunks_iter_mut(Axis(1), split)
            .into_par_iter()
            .enumerate()
            .for_each(|(i, o)| serial(lanes, x.view(), &w[i * split * k..], o));
    } else {
        serial(lanes, x.view(), w, out);
    }
}

/// [`matmul`] on this thread, for as many outputs as `out` has columns (the first rows of `w`).
fn serial(lanes: Lanes, x: ArrayView2<f32>, w: &[f16], mut out: ArrayViewMut2<f32>) {
    let (m, k) = x.dim();
    let n = out.ncols();
    let x = x.as_slice().expect("standard layout");
    let o_rs = out.strides()[0];
    let o = out.as_mut_ptr();
    // `OUTS` weight rows of one K block in f32, each `K_BLOCK` apart.
    let mut widened = vec![0.0f32; OUTS * K_BLOCK];
    for m0 in (0..m).step_by(ROW_BLOCK) {
        let m1 = (m0 + ROW_BLOCK).min(m);
        // K = 0 still makes one pass, which stores the zero sums.
        for k0 in (0..k.max(1)).step_by(K_BLOCK) {
            let k_len = k.saturating_sub(k0).min(K_BLOCK);
            for n0 in (0..n).step_by(OUTS) {
                let outs = (n - n0).min(OUTS);
                for (c, row) in widened.chunks_exact_mut(K_BLOCK).take(outs).enumerate() {
                    let from = (n0 + c) * k + k0;
                    // SAFETY: `matmul` checked the CPU.
                    unsafe { widen(&w[from..from + k_len], &mut row[..k_len]) };
                }
                for r0 in (m0..m1).step_by(lanes.rows()) {
                    let call = Call {
                        rows: (m1 - r0).min(lanes.rows()),
                        outs,
                        k_len,
                        x: &x[r0 * k + k0..],
                        x_rs: k,
                        w: &widened,
                        w_rs: K_BLOCK,
                        // SAFETY: (r0, n0) is inside `out` (r0 < m, n0 < n).
                        out: unsafe { o.offset(r0 as isize * o_rs).add(n0) },
                        o_rs,
                        accumulate: k0 > 0,
                    };
                    // SAFETY: `matmul` checked the CPU; `call.x` holds `rows` rows of stride K from
                    // (r0, k0) with `k_len` values each, `call.w` `outs` rows of `k_len`, and `outs`
                    // columns of `rows` rows of `out` from (r0, n0) lie inside the view.
                    unsafe { product(lanes, &call) };
                }
            }
        }
    }
}

/// `to[i] = from[i]` in f32 (exact), for `from.len() == to.len()`. Not `half`'s
/// `convert_to_f32_slice`, which `weights` uses once per tensor: here it runs on every 512-value
/// block, and its per-call feature dispatch, not inlined, was 8 % of a base encoder's process.
///
/// SAFETY: the CPU has F16C.
unsafe fn widen(from: &[f16], to: &mut [f32]) {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: passed on from the caller.
    unsafe {
        avx2::widen(from, to)
    }
    #[cfg(not(target_arch = "x86_64"))]
    unreachable!("no f16 row kernel off x86-64 ({} values)", from.len());
}

/// One kernel call's operands: `rows` rows of `x` (stride `x_rs`) times `outs` rows of `w` (stride
/// `w_rs`), `k_len` values each, into `rows × outs` of `out` (row stride `o_rs`, columns
/// contiguous): stored, or added to what is there when `accumulate`.
struct Call<'a> {
    rows: usize,
    outs: usize,
    k_len: usize,
    x: &'a [f32],
    x_rs: usize,
    w: &'a [f32],
    w_rs: usize,
    out: *mut f32,
    o_rs: isize,
    accumulate: bool,
}

impl Call<'_> {
    /// In debug builds, that a kernel compiled for `rows × outs` (at most `max`) gets such a call
    /// and that its slices hold what it reads.
    fn debug_check(&self, rows: usize, outs: usize, max: (usize, usize)) {
        debug_assert!(rows == self.rows && outs == self.outs && rows <= max.0 && outs <= max.1);
        debug_assert!(
            self.x.len() >= (rows - 1) * self.x_rs + self.k_len
                && self.w.len() >= (outs - 1) * self.w_rs + self.k_len
        );
    }
}

/// The kernel compiled for `call`'s row and output counts, so its accumulators stay in registers.
///
/// SAFETY: the CPU has the `lanes`, and `call`'s slices and `out` hold what [`Call`] says.
unsafe fn product(lanes: Lanes, call: &Call) {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: passed on from the caller.
    unsafe {
        macro_rules! by_shape {
            ($lanes:ident, [$($r:literal),*]) => {
                by_shape!(@rows $lanes, [$($r),*], [6, 5, 4, 3, 2, 1])
            };
            (@rows $lanes:ident, [$($r:literal),*], $cs:tt) => {
                match call.rows {
                    $($r => by_shape!(@outs $lanes, $r, $cs),)*
                    r => unreachable!("a call of {r} rows"),
                }
            };
            (@outs $lanes:ident, $r:literal, [$($c:literal),*]) => {
                match call.outs {
                    $($c => $lanes::dot_block::<$r, $c>(call),)*
                    c => unreachable!("a call of {c} outputs"),
                }
            };
        }
        match lanes {
            Lanes::Avx2 => by_shape!(avx2, [2, 1]),
            Lanes::Avx512 => by_shape!(avx512, [4, 3, 2, 1]),
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    unreachable!("no f16 row kernel off x86-64 ({} rows)", call.rows);
}

#[cfg(target_arch = "x86_64")]
mod avx2 {
    use std::arch::x86_64::*;

    use super::Call;

    /// See [`super::widen`]: eight at a time, the rest one by one (the same values).
    #[target_feature(enable = "avx2,f16c")]
    pub(super) unsafe fn widen(from: &[half::f16], to: &mut [f32]) {
        debug_assert_eq!(from.len(), to.len());
        let whole = from.len() / 8 * 8;
        for i in (0..whole).step_by(8) {
            // SAFETY: `i + 8 <= whole <= from.len() == to.len()`; f16 is 16 bits, as the lanes read.
            unsafe {
                let v = _mm256_cvtph_ps(_mm_loadu_si128(from.as_ptr().add(i).cast()));
                _mm256_storeu_ps(to.as_mut_ptr().add(i), v);
            }
        }
        for i in whole..from.len() {
            to[i] = from[i].to_f32();
        }
    }

    /// The sums of four 8-lane accumulators, lanes added pairwise.
    #[inline]
    #[target_feature(enable = "avx2")]
    unsafe fn sums4(a: __m256, b: __m256, c: __m256, d: __m256) -> __m128 {
        let pairs = _mm256_hadd_ps(_mm256_hadd_ps(a, b), _mm256_hadd_ps(c, d));
        _mm_add_ps(
            _mm256_castps256_ps128(pairs),
            _mm256_extractf128_ps::<1>(pairs),
        )
    }

    /// The sums of `C` ≤ 8 accumulators, in the first `C` of eight.
    #[inline]
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn sums<const C: usize>(a: [__m256; C]) -> [f32; 8] {
        let mut all = [_mm256_setzero_ps(); 8];
        all[..C].copy_from_slice(&a);
        let mut s = [0.0f32; 8];
        // SAFETY: `s` has room for both stores.
        unsafe {
            _mm_storeu_ps(s.as_mut_ptr(), sums4(all[0], all[1], all[2], all[3]));
            if C > 4 {
                _mm_storeu_ps(s.as_mut_ptr().add(4), sums4(all[4], all[5], all[6], all[7]));
            }
        }
        s
    }

    // Indexed loops over the constant R and C: every accumulator stays in a register.
    #[allow(clippy::needless_range_loop)]
    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn dot_block<const R: usize, const C: usize>(b: &Call) {
        let Call {
            k_len,
            x,
            x_rs,
            w,
            w_rs,
            out,
            o_rs,
            accumulate,
            ..
        } = *b;
        b.debug_check(R, C, (R, 8));
        let whole = k_len / 8 * 8;
        // SAFETY: the caller guarantees AVX2 and FMA, that `x` holds R rows of `k_len` at stride
        // `x_rs` and `w` C rows of `k_len` at stride `w_rs` (checked above in debug builds), so
        // every 8-wide load below `whole` is inside them, and that `out` has R rows of C columns
        // from here.
        unsafe {
            let (xp, wp) = (x.as_ptr(), w.as_ptr());
            let mut acc = [[_mm256_setzero_ps(); C]; R];
            let mut kk = 0;
            while kk < whole {
                let xv: [__m256; R] =
                    std::array::from_fn(|r| _mm256_loadu_ps(xp.add(r * x_rs + kk)));
                for c in 0..C {
                    let wv = _mm256_loadu_ps(wp.add(c * w_rs + kk));
                    for r in 0..R {
                        acc[r][c] = _mm256_fmadd_ps(xv[r], wv, acc[r][c]);
                    }
                }
                kk += 8;
            }
            for (r, acc_r) in acc.into_iter().enumerate() {
                let mut sums = sums::<C>(acc_r);
                for (c, sum) in sums.iter_mut().enumerate().take(C) {
                    for t in whole..k_len {
                        *sum = (*x.get_unchecked(r * x_rs + t))
                            .mul_add(*w.get_unchecked(c * w_rs + t), *sum);
                    }
                    let o = out.offset(r as isize * o_rs).add(c);
                    *o = if accumulate { *o + *sum } else { *sum };
                }
            }
        }
    }
}

#[cfg(target_arch = "x86_64")]
mod avx512 {
    use std::arch::x86_64::*;

    use super::Call;

    const LANES: usize = 16;

    /// The eight sums of a 16-lane accumulator's lane pairs (i, i + 8).
    ///
    /// SAFETY: the CPU has AVX-512F and AVX-512VL.
    #[inline]
    #[target_feature(enable = "avx512f,avx512vl")]
    unsafe fn halves(a: __m512) -> __m256 {
        let high = _mm512_extractf64x4_pd::<1>(_mm512_castps_pd(a));
        _mm256_add_ps(_mm512_castps512_ps256(a), _mm256_castpd_ps(high))
    }

    /// `$body` for each index `$i` below `$n`, written out, so that every accumulator has a constant
    /// index and stays in a register (loops over 4 × 6 were left rolled).
    macro_rules! each {
        ($i:ident < $n:expr, [$($k:literal),*], $body:block) => {
            $(if $k < $n {
                let $i = $k;
                $body
            })*
        };
    }

    /// As [`super::avx2::dot_block`], sixteen lanes wide, for R ≤ 4 rows and C ≤ 6 outputs; the K
    /// remainder is one masked step (its missing lanes load as zeros, which add nothing).
    ///
    /// AVX-512VL lets the 256-bit additions that fold the accumulators at the end read registers
    /// 16–31: without it those additions are VEX-encoded, which reaches only registers 0–15, so
    /// the allocator kept every accumulator there and spilled in the loop (at the AVX2 kernel's
    /// rate, no faster).
    #[target_feature(enable = "avx512f,avx512vl,avx2,fma")]
    pub(super) unsafe fn dot_block<const R: usize, const C: usize>(b: &Call) {
        b.debug_check(R, C, (4, 6));
        let (k_len, x_rs, w_rs) = (b.k_len, b.x_rs, b.w_rs);
        let whole = k_len / LANES * LANES;
        let tail: __mmask16 = ((1u32 << (k_len - whole)) - 1) as __mmask16;
        // SAFETY: the caller guarantees AVX-512F, AVX-512VL, AVX2 and FMA, that `b.x` holds R
        // rows of `k_len` at stride `x_rs` and `b.w` C rows of `k_len` at stride `w_rs` (checked
        // above in debug builds), so every full load below `whole` is inside them and the masked
        // loads read only lanes below `k_len`, and that `b.out` has R rows of C columns from here.
        unsafe {
            let (xp, wp) = (b.x.as_ptr(), b.w.as_ptr());
            let mut acc = [[_mm512_setzero_ps(); C]; R];
            let mut xv = [_mm512_setzero_ps(); R];
            let mut kk = 0;
            while kk < whole {
                each!(r < R, [0, 1, 2, 3], {
                    xv[r] = _mm512_loadu_ps(xp.add(r * x_rs + kk));
                });
                each!(c < C, [0, 1, 2, 3, 4, 5], {
                    let wv = _mm512_loadu_ps(wp.add(c * w_rs + kk));
                    each!(r < R, [0, 1, 2, 3], {
                        acc[r][c] = _mm512_fmadd_ps(xv[r], wv, acc[r][c]);
                    });
                });
                kk += LANES;
            }
            if whole < k_len {
                each!(r < R, [0, 1, 2, 3], {
                    xv[r] = _mm512_maskz_loadu_ps(tail, xp.add(r * x_rs + kk));
                });
                each!(c < C, [0, 1, 2, 3, 4, 5], {
                    let wv = _mm512_maskz_loadu_ps(tail, wp.add(c * w_rs + kk));
                    each!(r < R, [0, 1, 2, 3], {
                        acc[r][c] = _mm512_fmadd_ps(xv[r], wv, acc[r][c]);
                    });
                });
            }
            for (r, acc_r) in acc.into_iter().enumerate() {
                let mut folded = [_mm256_setzero_ps(); C];
                each!(c < C, [0, 1, 2, 3, 4, 5], {
                    folded[c] = halves(acc_r[c]);
                });
                let sums = super::avx2::sums::<C>(folded);
                for (c, sum) in sums.into_iter().enumerate().take(C) {
                    let o = b.out.offset(r as isize * b.o_rs).add(c);
                    *o = if b.accumulate { *o + sum } else { sum };
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ndarray::{Array, Array2};

    fn inputs(m: usize, n: usize, k: usize) -> (Array2<f32>, Vec<f16>) {
        let x = Array::from_shape_fn((m, k), |(r, i)| ((r * 5 + i * 3) % 11) as f32 / 11.0 - 0.45);
        let w = (0..n * k)
            .map(|j| f16::from_f32(((j * 7) % 19) as f32 / 19.0 - 0.5))
            .collect();
        (x, w)
    }

    /// `x · wᵀ` summed in f64.
    fn naive(x: &Array2<f32>, w: &[f16], n: usize) -> Array2<f64> {
        let k = x.ncols();
        Array::from_shape_fn((x.nrows(), n), |(r, o)| {
            (0..k)
                .map(|i| x[[r, i]] as f64 * w[o * k + i].to_f64())
                .sum()
        })
    }

    /// The lane widths this CPU runs; each one it lacks is reported as not run.
    fn lanes_here(test: &str) -> Vec<Lanes> {
        [Lanes::Avx2, Lanes::Avx512]
            .into_iter()
            .filter(|&lanes| {
                lanes.available() || {
                    crate::testing::not_run(
                        &format!("{test} ({lanes:?})"),
                        "this CPU lacks the lanes' instructions",
                    );
                    false
                }
            })
            .collect()
    }

    #[test]
    fn matches_a_sum_in_f64_for_every_remainder_of_rows_outputs_and_k() {
        let (one, two) = (crate::testing::pool(1), crate::testing::pool(2));
        for lanes in lanes_here("f16 row kernel") {
            sums_match_f64(lanes, &one, &two);
        }
    }

    fn sums_match_f64(lanes: Lanes, one: &rayon::ThreadPool, two: &rayon::ThreadPool) {
        for (m, n, k) in [
            (1, 1, 1),
            (2, 3, 7),
            (3, 4, 8),
            (4, 5, 9),
            (5, 7, 17),
            (7, 9, 0),
            (6, 6, 31),
            (100, 13, 513),
            (97, 64, 1100),
            (200, 40, 300),
        ] {
            let (x, w) = inputs(m, n, k);
            let want = naive(&x, &w, n);
            let mut got = Array2::from_elem((m, n), f32::NAN);
            one.install(|| matmul(lanes, x.view(), &w, got.view_mut()));
            let err = (&got.mapv(f64::from) - &want)
                .mapv(f64::abs)
                .fold(0.0f64, |a, &v| a.max(v));
            assert!(
                err < 1e-4 * (k as f64).max(1.0).sqrt(),
                "{lanes:?}: [{m}, {k}] · [{n}, {k}]: max error {err}"
            );
            // The same bits split over two threads, and for a column-major input.
            let mut split = Array2::zeros((m, n));
            two.install(|| matmul(lanes, x.view(), &w, split.view_mut()));
            assert_eq!(
                split, got,
                "{lanes:?}: [{m}, {k}] · [{n}, {k}] on two threads"
            );
            let column_major = x.t().as_standard_layout().into_owned().reversed_axes();
            let mut from_columns = Array2::zeros((m, n));
            one.install(|| matmul(lanes, column_major.view(), &w, from_columns.view_mut()));
            assert_eq!(
                from_columns, got,
                "{lanes:?}: [{m}, {k}] · [{n}, {k}] from a column-major input"
            );
        }
    }

    #[test]
    fn a_row_gets_the_same_bits_whatever_rows_are_beside_it() {
        let (x, w) = inputs(250, 11, 600);
        for lanes in lanes_here("f16 row kernel, a row alone") {
            let mut all = Array2::zeros((250, 11));
            matmul(lanes, x.view(), &w, all.view_mut());
            for r in [0, 1, 2, 3, 127, 128, 129, 249] {
                let mut one = Array2::zeros((1, 11));
                matmul(
                    lanes,
                    x.slice(ndarray::s![r..r + 1, ..]),
                    &w,
                    one.view_mut(),
                );
                assert_eq!(one.row(0), all.row(r), "{lanes:?}: row {r}");
            }
        }
    }
}

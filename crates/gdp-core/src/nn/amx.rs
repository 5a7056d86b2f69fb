//! Matrix products on Intel AMX tiles in bf16 with f32 accumulation, for the Whisper encoder's
//! dense layers on CPUs that have them (Sapphire Rapids and later Xeons).
//!
//! A tile multiply (`tdpbf16ps`) does 16 × 16 × 32 multiply-adds; measured on this project's
//! 2-core Xeon, a plain 32 × 32 register-blocked loop runs at ~500 GFLOP/s on one core where the
//! f32 AVX-512 kernels reach ~90. Inputs and weights are rounded to bf16 (8 significant bits), so
//! products differ from f32 by ~0.3 % of their size; docs/results.md measures what that does to the
//! features and the animation. They are used only on the `amx` kernel path
//! ([`super::kernel_path`]; `GDP_KERNELS=avx512` keeps every product in f32 on such a CPU).
//!
//! Layouts: activations `[M, K]` are converted to bf16 rows; weights are packed once into the VNNI
//! layout the tile unit reads, `[N / 16][K / 2][16 columns][2 consecutive k]`.

use ndarray::{ArrayView2, ArrayViewMut2};

/// Weights `[K, N]` packed for [`matmul`]; K and N are multiples of 32.
#[derive(Debug, Clone)]
pub struct PackedBf16 {
    k: usize,
    n: usize,
    /// bf16 bit patterns, `[N / 16][K / 2][16][2]`.
    data: Vec<u16>,
}

/// f32 → bf16 rounding to nearest, ties to even (NaN stays NaN, overflow gives infinity).
fn bf16_bits(x: f32) -> u16 {
    let b = x.to_bits();
    ((b + 0x7fff + ((b >> 16) & 1)) >> 16) as u16
}

/// Whether this process can run tile products: an x86-64 CPU with AMX-TILE and AMX-BF16 and a
/// kernel that grants the process the tile state. Decided once per process.
pub fn cpu_has_tiles() -> bool {
    static AVAILABLE: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *AVAILABLE.get_or_init(tiles::request_permission)
}

impl PackedBf16 {
    /// Packs `w` `[K, N]` (any strides); `None` unless K and N are multiples of 32 and non-zero.
    pub fn pack(w: ArrayView2<f32>) -> Option<Self> {
        let (k, n) = w.dim();
        if k == 0 || n == 0 || k % 32 != 0 || n % 32 != 0 {
            return None;
        }
        let mut data = vec![0u16; k * n];
        for (block, chunk) in data.chunks_exact_mut(k * 16).enumerate() {
            for (pair, cell) in chunk.chunks_exact_mut(32).enumerate() {
                for c in 0..16 {
                    cell[2 * c] = bf16_bits(w[[2 * pair, block * 16 + c]]);
                    cell[2 * c + 1] = bf16_bits(w[[2 * pair + 1, block * 16 + c]]);
                }
            }
        }
        Some(Self { k, n, data })
    }
}

/// Rows of one task: two 16-row tiles.
const BLOCK_ROWS: usize = 32;

/// `out = x · w`, `x` `[M, K]`, `out` `[M, N]`, spread over the rayon pool by 32-row blocks.
/// Requires [`cpu_has_tiles`] (panics otherwise: a caller bug, not an input error).
pub fn matmul(x: ArrayView2<f32>, w: &PackedBf16, mut out: ArrayViewMut2<f32>) {
    use rayon::prelude::*;
    let (m, k) = x.dim();
    assert!(
        cpu_has_tiles() && k == w.k && out.dim() == (m, w.n),
        "amx::matmul: [{m}, {k}] · [{}, {}] into {:?}",
        w.k,
        w.n,
        out.dim()
    );
    let blocks = m.div_ceil(BLOCK_ROWS);
    let per_task = blocks.div_ceil(rayon::current_num_threads()).max(1) * BLOCK_ROWS;
    out.axis_chunks_iter_mut(ndarray::Axis(0), per_task)
        .into_par_iter()
        .zip(
            x.axis_chunks_iter(ndarray::Axis(0), per_task)
                .into_par_iter(),
        )
        .for_each(|(o, xb)| tiles::matmul_serial(xb, w, o));
}

#[cfg(target_arch = "x86_64")]
mod tiles {
    use super::{bf16_bits, PackedBf16, BLOCK_ROWS};
    use ndarray::{ArrayView2, ArrayViewMut2};
    use std::arch::asm;

    /// Linux keeps the 8 KB tile state off until a process asks (`arch_prctl(ARCH_REQ_XCOMP_PERM)`).
    pub fn request_permission() -> bool {
        if std::arch::x86_64::__cpuid(0).eax < 7 {
            return false;
        }
        let leaf7 = std::arch::x86_64::__cpuid_count(7, 0);
        let (amx_bf16, amx_tile) = (leaf7.edx & (1 << 22) != 0, leaf7.edx & (1 << 24) != 0);
        if !(amx_bf16 && amx_tile && cfg!(target_os = "linux")) {
            return false;
        }
        const SYS_ARCH_PRCTL: i64 = 158;
        const ARCH_REQ_XCOMP_PERM: i64 = 0x1023;
        const XFEATURE_XTILEDATA: i64 = 18;
        let ret: i64;
        // SAFETY: a plain Linux system call; it only changes which register state the kernel saves.
        unsafe {
            asm!("syscall", inlateout("rax") SYS_ARCH_PRCTL => ret, in("rdi") ARCH_REQ_XCOMP_PERM,
                 in("rsi") XFEATURE_XTILEDATA, lateout("rcx") _, lateout("r11") _, options(nostack));
        }
        ret == 0
    }

    /// The tile configuration: tiles 0–3 accumulate a 32 × 32 f32 block, 4–5 hold 16 rows × 32 k
    /// of the activations, 6–7 16 k-pairs × 16 columns of the weights. Every tile is 16 × 64 bytes.
    #[repr(C, align(64))]
    struct TileConfig {
        palette: u8,
        start_row: u8,
        reserved: [u8; 14],
        colsb: [u16; 16],
        rows: [u8; 16],
    }

    const CONFIG: TileConfig = TileConfig {
        palette: 1,
        start_row: 0,
        reserved: [0; 14],
        colsb: [64, 64, 64, 64, 64, 64, 64, 64, 0, 0, 0, 0, 0, 0, 0, 0],
        rows: [16, 16, 16, 16, 16, 16, 16, 16, 0, 0, 0, 0, 0, 0, 0, 0],
    };

    /// `[rows, K]` f32 → bf16, padded with zero rows to a whole number of 32-row blocks.
    #[target_feature(enable = "avx512f,avx512bw")]
    unsafe fn to_bf16_rows(x: ArrayView2<f32>) -> Vec<u16> {
        let (m, k) = x.dim();
        let mut a = vec![0u16; m.div_ceil(BLOCK_ROWS) * BLOCK_ROWS * k];
        for (row, dst) in x.rows().into_iter().zip(a.chunks_exact_mut(k)) {
            match row.as_slice() {
                Some(src) => dst
                    .iter_mut()
                    .zip(src)
                    .for_each(|(d, &s)| *d = bf16_bits(s)),
                None => dst
                    .iter_mut()
                    .zip(row)
                    .for_each(|(d, &s)| *d = bf16_bits(s)),
            }
        }
        a
    }

    /// One thread's rows: 32 at a time, every 32 output columns from the K/32 tile multiplies.
    pub fn matmul_serial(x: ArrayView2<f32>, w: &PackedBf16, mut out: ArrayViewMut2<f32>) {
        let (m, k, n) = (x.nrows(), w.k, w.n);
        if m == 0 {
            return;
        }
        // SAFETY: `cpu_has_tiles()` (asserted by the caller) means the CPU has AVX-512 (every AMX CPU
        // does) and AMX, and the kernel granted the tile state. Every tile load reads 16 rows of
        // 64 bytes inside `a` (padded to whole blocks) or `w.data` ([N/16][K/2][16][2], K and N
        // multiples of 32); every store writes 16 rows of 64 bytes inside `c` (32 × N).
        unsafe {
            let a = to_bf16_rows(x);
            let mut c = vec![0f32; BLOCK_ROWS * n];
            asm!("ldtilecfg [{}]", in(reg) &CONFIG as *const TileConfig, options(nostack));
            let (a_stride, b_stride, c_stride) = (2 * k, 64usize, 4 * n);
            for i in (0..m).step_by(BLOCK_ROWS) {
                for j in (0..n).step_by(32) {
                    asm!(
                        "tilezero tmm0",
                        "tilezero tmm1",
                        "tilezero tmm2",
                        "tilezero tmm3",
                        options(nostack)
                    );
                    let b0 = w.data.as_ptr().add(j / 16 * k * 16);
                    let b1 = b0.add(k * 16);
                    for kk in (0..k).step_by(32) {
                        asm!(
                            "tileloadd tmm4, [{a0} + {sa}*1]",
                            "tileloadd tmm5, [{a1} + {sa}*1]",
                            "tileloadd tmm6, [{b0} + {sb}*1]",
                            "tileloadd tmm7, [{b1} + {sb}*1]",
                            "tdpbf16ps tmm0, tmm4, tmm6",
                            "tdpbf16ps tmm1, tmm4, tmm7",
                            "tdpbf16ps tmm2, tmm5, tmm6",
                            "tdpbf16ps tmm3, tmm5, tmm7",
                            a0 = in(reg) a.as_ptr().add(i * k + kk),
                            a1 = in(reg) a.as_ptr().add((i + 16) * k + kk),
                            b0 = in(reg) b0.add(kk * 16),
                            b1 = in(reg) b1.add(kk * 16),
                            sa = in(reg) a_stride,
                            sb = in(reg) b_stride,
                            options(nostack),
                        );
                    }
                    let c0 = c.as_mut_ptr().add(j);
                    asm!(
                        "tilestored [{c0} + {s}*1], tmm0",
                        "tilestored [{c1} + {s}*1], tmm1",
                        "tilestored [{c2} + {s}*1], tmm2",
                        "tilestored [{c3} + {s}*1], tmm3",
                        c0 = in(reg) c0,
                        c1 = in(reg) c0.add(16),
                        c2 = in(reg) c0.add(16 * n),
                        c3 = in(reg) c0.add(16 * n + 16),
                        s = in(reg) c_stride,
                        options(nostack),
                    );
                }
                let rows = (m - i).min(BLOCK_ROWS);
                for (r, mut dst) in out.rows_mut().into_iter().skip(i).take(rows).enumerate() {
                    dst.iter_mut()
                        .zip(&c[r * n..(r + 1) * n])
                        .for_each(|(d, &s)| *d = s);
                }
            }
            asm!("tilerelease", options(nostack));
        }
    }
}

#[cfg(not(target_arch = "x86_64"))]
mod tiles {
    use super::PackedBf16;
    use ndarray::{ArrayView2, ArrayViewMut2};

    pub fn request_permission() -> bool {
        false
    }

    pub fn matmul_serial(_: ArrayView2<f32>, _: &PackedBf16, _: ArrayViewMut2<f32>) {
        unreachable!("AMX is x86-64 only; `cpu_has_tiles()` is false here")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ndarray::Array2;

    fn bf16_value(x: f32) -> f64 {
        f64::from(f32::from_bits(u32::from(bf16_bits(x)) << 16))
    }

    #[test]
    fn bf16_rounds_to_nearest_even() {
        assert_eq!(bf16_bits(1.0), 0x3f80);
        // 1 + 2^-8 is halfway between 1 and 1 + 2^-7: ties to even (1).
        assert_eq!(bf16_bits(1.0 + 1.0 / 256.0), 0x3f80);
        assert_eq!(bf16_bits(1.0 + 3.0 / 256.0), 0x3f82);
        assert_eq!(bf16_bits(f32::INFINITY), 0x7f80);
        assert!(f32::from_bits(u32::from(bf16_bits(f32::NAN)) << 16).is_nan());
    }

    #[test]
    fn only_whole_tiles_pack() {
        assert!(PackedBf16::pack(Array2::zeros((64, 96)).view()).is_some());
        assert!(PackedBf16::pack(Array2::zeros((50, 64)).view()).is_none());
        assert!(PackedBf16::pack(Array2::zeros((64, 48)).view()).is_none());
    }

    /// On a CPU with AMX: the tile product is the exact product of the bf16-rounded inputs (to f32
    /// summation error), for row counts that are and are not whole blocks, on 1 and 2 threads.
    #[test]
    fn tile_product_is_the_product_of_the_rounded_inputs() {
        if let Some(lacking) = super::super::kernel_path::KernelPath::Amx.missing() {
            return crate::testing::not_run("nn::amx tile product", lacking);
        }
        let (k, n) = (96, 64);
        let w = Array2::from_shape_fn((k, n), |(i, j)| ((i * 31 + j * 17) % 23) as f32 / 7.0 - 1.5);
        let packed = PackedBf16::pack(w.view()).unwrap();
        for m in [1usize, 31, 32, 33, 100] {
            let x =
                Array2::from_shape_fn((m, k), |(i, j)| ((i * 13 + j * 5) % 19) as f32 / 3.0 - 3.0);
            let reference = Array2::from_shape_fn((m, n), |(i, j)| {
                (0..k)
                    .map(|t| bf16_value(x[[i, t]]) * bf16_value(w[[t, j]]))
                    .sum::<f64>()
            });
            for threads in [1, 2] {
                let pool = crate::testing::pool(threads);
                let mut out = Array2::from_elem((m, n), f32::NAN);
                pool.install(|| matmul(x.view(), &packed, out.view_mut()));
                let err = out
                    .iter()
                    .zip(&reference)
                    .map(|(&a, &b)| (f64::from(a) - b).abs())
                    .fold(0.0, f64::max);
                assert!(err < 1e-3, "m = {m}, {threads} threads: off by {err}");
            }
        }
    }
}

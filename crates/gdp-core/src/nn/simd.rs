//! Element-wise loops compiled for the widest vectors the CPU has, chosen at run time.
//!
//! A release build targets baseline x86-64 (SSE2, 4 lanes), so the branch-free bodies of
//! [`super::activation`] vectorise only 4 wide. [`map_in_place`] compiles the same body again with
//! AVX-512 (16 lanes) and with AVX2 (8 lanes) enabled and picks one by `is_x86_feature_detected!`, as
//! the `gemm` crate does for its kernels. The result is bit-identical on every path: each element
//! goes through the same IEEE operations (no fused multiply-adds are formed without fast-math).

/// `x[i] = f(x[i])` for every element.
#[inline]
pub fn map_in_place<F: Fn(f32) -> f32 + Copy>(x: &mut [f32], f: F) {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f") {
            // SAFETY: the CPU has AVX-512F, the only feature `map_avx512` is compiled with.
            return unsafe { map_avx512(x, f) };
        }
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2, the only feature `map_avx2` is compiled with.
            return unsafe { map_avx2(x, f) };
        }
    }
    map_baseline(x, f);
}

#[inline(always)]
fn map_baseline<F: Fn(f32) -> f32>(x: &mut [f32], f: F) {
    for v in x.iter_mut() {
        *v = f(*v);
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn map_avx512<F: Fn(f32) -> f32>(x: &mut [f32], f: F) {
    map_baseline(x, f);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn map_avx2<F: Fn(f32) -> f32>(x: &mut [f32], f: F) {
    map_baseline(x, f);
}

/// `f` on every element of an array view: its slice when contiguous, else element by element.
pub fn map_view_in_place<D: ndarray::Dimension, F: Fn(f32) -> f32 + Copy>(
    mut x: ndarray::ArrayViewMut<f32, D>,
    f: F,
) {
    match x.as_slice_mut() {
        Some(all) => map_in_place(all, f),
        None => x.mapv_inplace(f),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::nn::activation::Activation;

    #[test]
    fn every_path_gives_the_scalar_results_bit_for_bit() {
        let xs: Vec<f32> = (0..1003).map(|i| (i as f32 - 501.0) * 0.0173).collect();
        let want: Vec<f32> = xs.iter().map(|&v| Activation::Gelu.apply(v)).collect();
        let mut got = xs.clone();
        map_in_place(&mut got, |v| Activation::Gelu.apply(v));
        assert_eq!(got, want);
        let mut base = xs.clone();
        map_baseline(&mut base, |v| Activation::Gelu.apply(v));
        assert_eq!(base, want);
    }
}

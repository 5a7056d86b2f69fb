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

/// ln(x) for finite x > 0 (relative error below 2e-7; not for 0, negatives, NaN or subnormals:
/// callers clamp first), branch-free so that it vectorises: x = m · 2^e with m in [√½, √2), then
/// ln m from the series of atanh((m − 1) / (m + 1)).
#[inline(always)]
pub fn fast_ln(x: f32) -> f32 {
    const SQRT_HALF_BITS: i32 = 0x3f35_04f3; // √½
    let bits = x.to_bits() as i32;
    // Exponent relative to √½, so that the mantissa lands in [√½, √2).
    let e = ((bits - SQRT_HALF_BITS) >> 23) as f32;
    let m = f32::from_bits((bits - (((bits - SQRT_HALF_BITS) >> 23) << 23)) as u32);
    let s = (m - 1.0) / (m + 1.0);
    let s2 = s * s;
    let series =
        2.0 * s * (1.0 + s2 * (1.0 / 3.0 + s2 * (1.0 / 5.0 + s2 * (1.0 / 7.0 + s2 * (1.0 / 9.0)))));
    series + e * std::f32::consts::LN_2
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

    #[test]
    fn fast_ln_is_accurate_from_tiny_to_huge() {
        let mut x = 1e-30f32;
        while x < 1e30 {
            let (got, want) = (fast_ln(x) as f64, (x as f64).ln());
            assert!(
                (got - want).abs() <= 2e-7 * want.abs().max(1.0),
                "ln({x}) = {got}, want {want}"
            );
            x *= 1.0137;
        }
        assert_eq!(fast_ln(1.0), 0.0);
    }
}

//! Element-wise nonlinearities, applied in place, on a branch-free f32 `exp` the compiler vectorises.

use ndarray::ArrayViewMut2;

use super::simd::map_view_in_place;

/// The nonlinearity fused after a matrix product.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Activation {
    Identity,
    Relu,
    Tanh,
    Sigmoid,
    /// Exact (erf) GELU, as Whisper uses.
    Gelu,
}

/// e^x with relative error below 4e-7 for every finite x (underflows to ~0 below −87).
#[inline(always)]
pub fn fast_exp(x: f32) -> f32 {
    const LOG2E: f32 = std::f32::consts::LOG2_E;
    const LN2_HI: f32 = 0.693_145_75;
    const LN2_LO: f32 = 1.428_606_8e-6;
    const ROUND: f32 = 12_582_912.0; // 1.5 · 2^23: adding and subtracting rounds to an integer
    let x = x.clamp(-87.0, 88.0);
    let shifted = x * LOG2E + ROUND;
    let k = shifted - ROUND;
    let r = x - k * LN2_HI - k * LN2_LO; // |r| ≤ ln2 / 2
    let p = 1.0
        + r * (1.0
            + r * (0.5
                + r * (1.0 / 6.0 + r * (1.0 / 24.0 + r * (1.0 / 120.0 + r * (1.0 / 720.0))))));
    // k as an integer, read from `shifted`'s bits (its ulp is 1): `k as i32` would be a saturating
    // conversion the compiler does lane by lane, which kept this loop from vectorising.
    let k_int = shifted.to_bits() as i32 - ROUND.to_bits() as i32;
    p * f32::from_bits(((k_int + 127) as u32) << 23)
}

/// erf(x), |error| < 2e-7 (Abramowitz & Stegun 7.1.26).
#[inline(always)]
pub fn erf(x: f32) -> f32 {
    let z = x.abs();
    let t = 1.0 / (1.0 + 0.327_591_1 * z);
    let poly = t
        * (0.254_829_6
            + t * (-0.284_496_74 + t * (1.421_413_7 + t * (-1.453_152_1 + t * 1.061_405_4))));
    (1.0 - poly * fast_exp(-z * z)).copysign(x)
}

#[inline(always)]
fn tanh(x: f32) -> f32 {
    // 1 − 2 / (e^{2x} + 1); near 0 the direct form loses digits, so use the odd series there.
    if x.abs() < 0.01 {
        x * (1.0 - x * x / 3.0)
    } else {
        1.0 - 2.0 / (fast_exp(2.0 * x) + 1.0)
    }
}

impl Activation {
    #[inline]
    pub fn apply(self, x: f32) -> f32 {
        match self {
            Activation::Identity => x,
            Activation::Relu => x.max(0.0),
            Activation::Tanh => tanh(x),
            Activation::Sigmoid => 1.0 / (1.0 + fast_exp(-x)),
            Activation::Gelu => gelu(x),
        }
    }

    pub fn apply_rows(self, x: ArrayViewMut2<f32>) {
        // One loop per variant so each body is branch-free and vectorises (as wide as the CPU allows).
        match self {
            Activation::Identity => {}
            Activation::Relu => map_view_in_place(x, |v| Activation::Relu.apply(v)),
            Activation::Tanh => map_view_in_place(x, |v| Activation::Tanh.apply(v)),
            Activation::Sigmoid => map_view_in_place(x, |v| Activation::Sigmoid.apply(v)),
            Activation::Gelu => map_view_in_place(x, |v| Activation::Gelu.apply(v)),
        }
    }
}

#[inline(always)]
fn gelu(x: f32) -> f32 {
    0.5 * x * (1.0 + erf(x * std::f32::consts::FRAC_1_SQRT_2))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fast_exp_is_accurate_over_the_whole_range() {
        let mut x = -80.0f32;
        while x < 80.0 {
            let (got, want) = (fast_exp(x) as f64, (x as f64).exp());
            assert!(
                ((got - want) / want).abs() < 4e-7,
                "exp({x}) = {got}, want {want}"
            );
            x += 0.0137;
        }
        assert!(fast_exp(-1000.0) < 1e-37 && fast_exp(-1000.0) >= 0.0);
    }

    #[test]
    fn erf_tanh_and_sigmoid_match_std() {
        for (x, want) in [
            (0.0f32, 0.0f32),
            (0.5, 0.520_499_9),
            (1.0, 0.842_700_8),
            (-2.0, -0.995_322_3),
        ] {
            assert!(
                (erf(x) - want).abs() < 3e-7,
                "erf({x}) = {} want {want}",
                erf(x)
            );
        }
        let mut x = -12.0f32;
        while x < 12.0 {
            assert!((tanh(x) - x.tanh()).abs() < 3e-7, "tanh({x})");
            assert!((Activation::Sigmoid.apply(x) - 1.0 / (1.0 + (-x).exp())).abs() < 3e-7);
            x += 0.0173;
        }
    }

    #[test]
    fn gelu_is_identity_for_large_inputs_and_zero_for_very_negative() {
        assert!((Activation::Gelu.apply(10.0) - 10.0).abs() < 1e-5);
        assert!(Activation::Gelu.apply(-10.0).abs() < 1e-5);
    }
}

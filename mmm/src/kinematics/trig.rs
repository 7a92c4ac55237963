//! `sin` and `cos` of many angles at once, within a few ulp of `f64::sin_cos` but branch-free so
//! that the compiler vectorises it: the FK of the MMM model spends much of its time in the sines
//! of its 94 joint angles.
//!
//! Reduction by π/2 in three parts (exact for the angles kinematics sees), then the Taylor series
//! on [−π/4, π/4], truncated where the next term is below 1e-16. Very large or non-finite angles
//! fall back to the standard library.

use std::f64::consts::FRAC_PI_2;

/// Above this the three-part reduction loses exactness; the standard library takes over.
const REDUCTION_LIMIT: f64 = 1.0e5;

/// π/2 with the low 20 mantissa bits cleared, so that `k · PIO2_HI` is exact for `k < 2^20`.
const PIO2_HI: f64 = f64::from_bits(FRAC_PI_2.to_bits() & !0xF_FFFF);
/// The rest of `f64` π/2 (exact: few significant bits).
const PIO2_MID: f64 = FRAC_PI_2 - PIO2_HI;
/// π/2 − fl(π/2): the part of π/2 below `f64` precision.
const PIO2_LO: f64 = 6.123_233_995_736_766e-17;

const FRAC_2_PI: f64 = std::f64::consts::FRAC_2_PI;

/// Adding and subtracting this rounds any |v| < 2^51 to the nearest integer.
const ROUNDING_SHIFT: f64 = 6_755_399_441_055_744.0;

/// `sin[i], cos[i] = sin x[i], cos x[i]` for slices of equal length. The main loop has no
/// branches, so the compiler vectorises it; rare out-of-range angles are redone afterwards.
pub(crate) fn sin_cos_slice(x: &[f64], sin: &mut [f64], cos: &mut [f64]) {
    // Equal lengths up front let the compiler drop the bounds checks and use packed SIMD.
    let n = x.len().min(sin.len()).min(cos.len());
    let (x, sin, cos) = (&x[..n], &mut sin[..n], &mut cos[..n]);
    for i in 0..n {
        (sin[i], cos[i]) = sin_cos_reduced(x[i]);
    }
    for i in 0..n {
        if !in_fast_range(x[i]) {
            (sin[i], cos[i]) = x[i].sin_cos();
        }
    }
}

#[inline(always)]
fn in_fast_range(x: f64) -> bool {
    x.abs() < REDUCTION_LIMIT
}

/// The fast path, valid for |x| < `REDUCTION_LIMIT`.
#[inline(always)]
fn sin_cos_reduced(x: f64) -> (f64, f64) {
    // Adding 1.5·2^52 rounds to nearest and leaves k in the low mantissa bits (`f64::round` is
    // a library call on baseline x86-64).
    let shifted = x * FRAC_2_PI + ROUNDING_SHIFT;
    let k = shifted - ROUNDING_SHIFT;
    let r = ((x - k * PIO2_HI) - k * PIO2_MID) - k * PIO2_LO;
    let (s, c) = kernel(r);
    // Quadrant k mod 4 without branches: odd quadrants swap sin and cos, quadrants 2 and 3 negate
    // sin, 1 and 2 negate cos.
    let n = shifted.to_bits() & 3;
    let swap = 0u64.wrapping_sub(n & 1);
    let (s_bits, c_bits) = (s.to_bits(), c.to_bits());
    let sin = (s_bits & !swap) | (c_bits & swap);
    let cos = (c_bits & !swap) | (s_bits & swap);
    let sin_sign = ((n >> 1) & 1) << 63;
    let cos_sign = (((n + 1) >> 1) & 1) << 63;
    (
        f64::from_bits(sin ^ sin_sign),
        f64::from_bits(cos ^ cos_sign),
    )
}

/// sin and cos on [−π/4, π/4] by their Taylor series (Horner in r²).
#[inline(always)]
fn kernel(r: f64) -> (f64, f64) {
    const S: [f64; 7] = [
        -1.0 / 6.0,
        1.0 / 120.0,
        -1.0 / 5040.0,
        1.0 / 362_880.0,
        -1.0 / 39_916_800.0,
        1.0 / 6_227_020_800.0,
        -1.0 / 1_307_674_368_000.0,
    ];
    const C: [f64; 8] = [
        -1.0 / 2.0,
        1.0 / 24.0,
        -1.0 / 720.0,
        1.0 / 40_320.0,
        -1.0 / 3_628_800.0,
        1.0 / 479_001_600.0,
        -1.0 / 87_178_291_200.0,
        1.0 / 20_922_789_888_000.0,
    ];
    let z = r * r;
    let sp = S.iter().rev().fold(0.0, |acc, &s| acc * z + s);
    let cp = C.iter().rev().fold(0.0, |acc, &c| acc * z + c);
    (r + r * z * sp, 1.0 + z * cp)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn one(x: f64) -> (f64, f64) {
        let (mut s, mut c) = ([0.0], [0.0]);
        sin_cos_slice(&[x], &mut s, &mut c);
        (s[0], c[0])
    }

    #[test]
    fn agrees_with_the_standard_library() {
        let x: Vec<f64> = (-200_000..=200_000)
            .map(|i| i as f64 * 1.3e-4 + 0.1 * (i as f64).sin())
            .collect();
        let (mut s, mut c) = (vec![0.0; x.len()], vec![0.0; x.len()]);
        sin_cos_slice(&x, &mut s, &mut c);
        let mut worst: f64 = 0.0;
        for (i, x) in x.iter().enumerate() {
            let (es, ec) = x.sin_cos();
            worst = worst.max((s[i] - es).abs()).max((c[i] - ec).abs());
        }
        assert!(worst < 4e-16, "max error {worst:e}");
        for x in [
            0.0,
            -0.0,
            FRAC_PI_2,
            -FRAC_PI_2,
            std::f64::consts::PI,
            9.9e4,
            -9.9e4,
        ] {
            let ((s, c), (es, ec)) = (one(x), x.sin_cos());
            assert!((s - es).abs() < 1e-11 && (c - ec).abs() < 1e-11, "{x}");
        }
    }

    #[test]
    fn falls_back_for_huge_and_non_finite_angles() {
        assert_eq!(one(1e12), 1e12_f64.sin_cos());
        assert!(one(f64::NAN).0.is_nan());
        assert!(one(f64::INFINITY).1.is_nan());
    }
}

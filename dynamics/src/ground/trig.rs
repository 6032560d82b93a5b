//! sin and cos from IEEE 754's basic operations only, so that a rough surface has the same
//! bits on every platform (std's `sin_cos` is the platform's libm), and cheaply: the
//! rough surface evaluates one per harmonic.
//!
//! Reduction by π/2 in two parts (Cody & Waite; the split of fdlibm's `__ieee754_rem_pio2`,
//! π/2 = PIO2_HI + PIO2_LO with PIO2_HI of 33 bits, so n · PIO2_HI is exact for
//! |n| < 2²⁰), then the Taylor polynomials on |r| ≤ π/4 to r¹⁵ and r¹⁶ (truncation below
//! 4e-17). Accurate to a few units in the last place for |x| ≤ 2¹⁹ (8·10⁵ rad, some 45 km
//! at the roughness's highest frequency); beyond, std's functions are used.

use crate::scalar::Scalar;

const PIO2_HI: f64 = 1.570_796_326_734_125_6;
const PIO2_LO: f64 = 6.077_100_506_506_192e-11;
const TWO_OVER_PI: f64 = std::f64::consts::FRAC_2_PI;
const LIMIT: f64 = 524_288.0;

/// (sin x, cos x).
#[inline]
pub(crate) fn sin_cos(x: f64) -> (f64, f64) {
    if x.is_nan() || x.abs() > LIMIT {
        return x.sin_cos();
    }
    reduced(x)
}

/// sin and cos of each of `x`, written for the compiler to vectorise: no branch in the
/// loop (the same numbers as [`sin_cos`], element by element).
#[inline]
pub(crate) fn sin_cos_many<const N: usize>(x: &[f64; N]) -> ([f64; N], [f64; N]) {
    if !x.iter().all(|x| x.abs() <= LIMIT) {
        let (mut s, mut c) = ([0.0; N], [0.0; N]);
        for i in 0..N {
            (s[i], c[i]) = sin_cos(x[i]);
        }
        return (s, c);
    }
    // Each step a loop over all of them, of one operation each: what vectorises.
    let shifted: [f64; N] = std::array::from_fn(|i| x[i] * TWO_OVER_PI + SHIFT);
    let r: [f64; N] = std::array::from_fn(|i| {
        let n = shifted[i] - SHIFT;
        (x[i] - n * PIO2_HI) - n * PIO2_LO
    });
    let s: [f64; N] = std::array::from_fn(|i| sin_poly(r[i]));
    let c: [f64; N] = std::array::from_fn(|i| cos_poly(r[i]));
    let mut out = ([0.0; N], [0.0; N]);
    for i in 0..N {
        (out.0[i], out.1[i]) = quadrant(shifted[i], s[i], c[i]);
    }
    out
}

/// 1.5 · 2⁵²: adding it rounds a number below 2⁵¹ in magnitude to the nearest integer
/// (ties to even), which then stands in the low bits of the sum's mantissa.
const SHIFT: f64 = 6_755_399_441_055_744.0;

/// sin and cos for |x| ≤ [`LIMIT`], branch-free: the quadrant's swap and signs are bit
/// operations, so that a loop of them vectorises (std's `round` is a call on x86-64's
/// baseline, which has no rounding instruction).
#[inline(always)]
fn reduced(x: f64) -> (f64, f64) {
    let shifted = x * TWO_OVER_PI + SHIFT;
    let n = shifted - SHIFT;
    let r = (x - n * PIO2_HI) - n * PIO2_LO;
    quadrant(shifted, sin_poly(r), cos_poly(r))
}

/// sin r for |r| ≤ π/4: Taylor to r¹⁵ (1/k! for the odd terms).
#[inline(always)]
fn sin_poly(r: f64) -> f64 {
    let r2 = r * r;
    r + r
        * r2
        * (-1.0 / 6.0
            + r2 * (1.0 / 120.0
                + r2 * (-1.0 / 5040.0
                    + r2 * (1.0 / 362_880.0
                        + r2 * (-1.0 / 39_916_800.0
                            + r2 * (1.0 / 6_227_020_800.0 - r2 / 1_307_674_368_000.0))))))
}

/// cos r for |r| ≤ π/4: Taylor to r¹⁶.
#[inline(always)]
fn cos_poly(r: f64) -> f64 {
    let r2 = r * r;
    1.0 + r2
        * (-0.5
            + r2 * (1.0 / 24.0
                + r2 * (-1.0 / 720.0
                    + r2 * (1.0 / 40_320.0
                        + r2 * (-1.0 / 3_628_800.0
                            + r2 * (1.0 / 479_001_600.0
                                + r2 * (-1.0 / 87_178_291_200.0 + r2 / 20_922_789_888_000.0)))))))
}

/// (sin x, cos x) from sin r and cos r and the shifted quotient (n = x·2/π rounded,
/// n mod 4 in its mantissa's low bits: 2⁵¹ + n there, 2⁵¹ a multiple of 4): swap for
/// odd n, the sine negative for n = 2, 3 and the cosine for n = 1, 2 (mod 4).
#[inline(always)]
fn quadrant(shifted: f64, s: f64, c: f64) -> (f64, f64) {
    let q = shifted.to_bits() & 3;
    let (sb, cb) = (s.to_bits(), c.to_bits());
    let swap = 0u64.wrapping_sub(q & 1);
    let a = (sb & !swap) | (cb & swap);
    let b = (cb & !swap) | (sb & swap);
    let sign_a = (q >> 1) << 63;
    let sign_b = (((q + 1) >> 1) & 1) << 63;
    (f64::from_bits(a ^ sign_a), f64::from_bits(b ^ sign_b))
}

/// (sin x, cos x) in any scalar: the values at the real part, expanded to second order in
/// x − x_re (exact for f64, first-order dual numbers and hyper-dual numbers, whose
/// third powers of the dual part vanish).
#[inline]
pub(crate) fn sin_cos_of<T: Scalar>(x: T) -> (T, T) {
    let re = x.re();
    let (s, c) = sin_cos(re);
    let d = x - T::c(re);
    let h = d * d * T::c(0.5);
    (
        T::c(s) + d * T::c(c) - h * T::c(s),
        T::c(c) - d * T::c(s) - h * T::c(c),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn agrees_with_std_to_a_few_ulps() {
        // Against the platform's libm over 2·10⁵ arguments up to 10⁴ rad: 4e-16, a few
        // units in the last place of values of order one (the reduction's error grows
        // as n · 2⁻⁵³ · PIO2_LO, negligible here).
        let mut worst = 0.0f64;
        for k in 0..200_000 {
            let x = (k as f64 - 100_000.0) * 0.0501 + 0.1 * (k % 7) as f64;
            let (s, c) = sin_cos(x);
            let (s0, c0) = x.sin_cos();
            worst = worst.max((s - s0).abs()).max((c - c0).abs());
        }
        assert!(worst < 4e-16, "{worst:e}");
        let (s, c) = sin_cos(1e7);
        assert_eq!((s, c), 1e7f64.sin_cos());
    }

    #[test]
    fn expands_exactly_for_duals() {
        use num_dual::{Dual64, HyperDual64};
        let x = 2.3;
        let (s, c) = sin_cos_of(Dual64::new(x, 1.0));
        assert!((s.eps - x.cos()).abs() < 1e-15 && (c.eps + x.sin()).abs() < 1e-15);
        let (s, _) = sin_cos_of(HyperDual64::new(x, 1.0, 1.0, 0.0));
        assert!((s.eps1eps2 + x.sin()).abs() < 1e-15);
    }
}

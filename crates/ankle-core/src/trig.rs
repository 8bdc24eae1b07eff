//! sin and cos of one angle together, within 1 ulp of `f64::sin_cos` (tested) in about half
//! the system library's instructions: the pose needs them for both joints in every right-hand
//! side.

use std::f64::consts::FRAC_2_PI;

/// 1.5·2⁵²: adding it rounds a double of magnitude < 2⁵¹ to an integer, in the low bits.
const ROUNDING: f64 = 6_755_399_441_055_744.0;
/// π/2 split so that k·PIO2_HI is exact for |k| < 2²⁰ (its first 33 bits; fdlibm's pio2_1 and
/// pio2_1t, bit for bit).
const PIO2_HI: f64 = f64::from_bits(0x3ff9_21fb_5440_0000);
const PIO2_LO: f64 = f64::from_bits(0x3dd0_b461_1a62_6331);
/// Beyond this the two-part reduction loses accuracy: the system library takes over.
const REDUCTION_LIMIT: f64 = 1.0e5;
/// (−1)ⁿ/(2n+1)! for n = 8 down to 1: Taylor series of sin r / r − 1 in r² on |r| ≤ π/4
/// (truncation < 1e-19).
const SIN: [f64; 8] = [
    1.0 / 355_687_428_096_000.0,
    -1.0 / 1_307_674_368_000.0,
    1.0 / 6_227_020_800.0,
    -1.0 / 39_916_800.0,
    1.0 / 362_880.0,
    -1.0 / 5_040.0,
    1.0 / 120.0,
    -1.0 / 6.0,
];
/// (−1)ⁿ/(2n)! for n = 8 down to 2: cos r − 1 + r²/2 in r⁴ on |r| ≤ π/4 (truncation < 1e-17 r²).
const COS: [f64; 7] = [
    1.0 / 20_922_789_888_000.0,
    -1.0 / 87_178_291_200.0,
    1.0 / 479_001_600.0,
    -1.0 / 3_628_800.0,
    1.0 / 40_320.0,
    -1.0 / 720.0,
    1.0 / 24.0,
];

/// (sin x, cos x).
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    // Also NaN, ±∞ and ±0 (whose sign the polynomial would lose): the system library's results.
    if x.is_nan() || x.abs() > REDUCTION_LIMIT || x == 0.0 {
        return x.sin_cos();
    }
    // x = k π/2 + r with |r| ≤ π/4 (a little more where k·π/2's rounding moves it).
    let shifted = x * FRAC_2_PI + ROUNDING;
    let k = shifted - ROUNDING;
    let r = (x - k * PIO2_HI) - k * PIO2_LO;
    let r2 = r * r;
    // Estrin's scheme in r² (three dependent multiply-adds instead of seven: the pose waits
    // on this chain). `SIN[7 - n]` and `COS[6 - n]` are the coefficients of r²ⁿ.
    let (r4, s, c) = (r2 * r2, |n: usize| SIN[7 - n], |n: usize| COS[6 - n]);
    let r8 = r4 * r4;
    let sin_poly = ((s(0) + s(1) * r2) + (s(2) + s(3) * r2) * r4)
        + ((s(4) + s(5) * r2) + (s(6) + s(7) * r2) * r4) * r8;
    let sin_r = r + r * r2 * sin_poly;
    let cos_poly =
        ((c(0) + c(1) * r2) + (c(2) + c(3) * r2) * r4) + ((c(4) + c(5) * r2) + c(6) * r4) * r8;
    // 1 − r²/2 with its rounding error carried into the small terms (as fdlibm's kernel).
    let half = 0.5 * r2;
    let w = 1.0 - half;
    let cos_r = w + (((1.0 - w) - half) + r2 * r2 * cos_poly);
    // The quadrant is k mod 4, in the low bits of `shifted` (two's complement for k < 0).
    match shifted.to_bits() & 3 {
        0 => (sin_r, cos_r),
        1 => (cos_r, -sin_r),
        2 => (-sin_r, -cos_r),
        _ => (-cos_r, sin_r),
    }
}

/// [`sin_cos`] of each lane, bit for bit (the same operations; the quadrant picked by
/// selects, so the lanes stay vector code).
#[inline(always)]
pub fn sin_cos_lanes<const L: usize>(x: [f64; L]) -> ([f64; L], [f64; L]) {
    // One loop per step (each turns into vector code).
    let lanes = |f: &dyn Fn(usize) -> f64| -> [f64; L] { std::array::from_fn(f) };
    let shifted = lanes(&|i| x[i] * FRAC_2_PI + ROUNDING);
    let k = lanes(&|i| shifted[i] - ROUNDING);
    let r = lanes(&|i| (x[i] - k[i] * PIO2_HI) - k[i] * PIO2_LO);
    let r2 = lanes(&|i| r[i] * r[i]);
    let r4 = lanes(&|i| r2[i] * r2[i]);
    let r8 = lanes(&|i| r4[i] * r4[i]);
    let (s, c) = (|n: usize| SIN[7 - n], |n: usize| COS[6 - n]);
    let sin_r = lanes(&|i| {
        let (r2, r4) = (r2[i], r4[i]);
        let sin_poly = ((s(0) + s(1) * r2) + (s(2) + s(3) * r2) * r4)
            + ((s(4) + s(5) * r2) + (s(6) + s(7) * r2) * r4) * r8[i];
        r[i] + r[i] * r2 * sin_poly
    });
    let cos_r = lanes(&|i| {
        let (r2, r4) = (r2[i], r4[i]);
        let cos_poly = ((c(0) + c(1) * r2) + (c(2) + c(3) * r2) * r4)
            + ((c(4) + c(5) * r2) + c(6) * r4) * r8[i];
        let half = 0.5 * r2;
        let w = 1.0 - half;
        w + (((1.0 - w) - half) + r2 * r2 * cos_poly)
    });
    // Quadrant q: sin is ±(q odd ? cos_r : sin_r), negative for q = 2, 3; cos is
    // ±(q odd ? sin_r : cos_r), negative for q = 1, 2.
    let mut q = [0u64; L];
    for (q, s) in q.iter_mut().zip(&shifted) {
        *q = s.to_bits() & 3;
    }
    let a = lanes(&|i| if q[i] & 1 != 0 { cos_r[i] } else { sin_r[i] });
    let b = lanes(&|i| if q[i] & 1 != 0 { sin_r[i] } else { cos_r[i] });
    let mut sin = lanes(&|i| if q[i] & 2 != 0 { -a[i] } else { a[i] });
    let mut cos = lanes(&|i| if (q[i] + 1) & 2 != 0 { -b[i] } else { b[i] });
    if x.iter()
        .any(|&v| v.is_nan() || v.abs() > REDUCTION_LIMIT || v == 0.0)
    {
        for i in 0..L {
            if x[i].is_nan() || x[i].abs() > REDUCTION_LIMIT || x[i] == 0.0 {
                (sin[i], cos[i]) = x[i].sin_cos();
            }
        }
    }
    (sin, cos)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ulps(a: f64, b: f64) -> u64 {
        // Same-sign doubles are ordered like their bit patterns; a tiny value may differ in sign.
        if a.signum() != b.signum() {
            return (a.to_bits() & !(1 << 63)) + (b.to_bits() & !(1 << 63));
        }
        a.to_bits().abs_diff(b.to_bits())
    }

    /// Within 1 ulp of the system library from −20 to 20 rad (joint angles stay within ±π),
    /// and exactly 0 at 0; near-zero sines and cosines (at multiples of π/2) are held to an
    /// absolute 1e-16.
    #[test]
    fn matches_the_system_library() {
        let mut worst = 0;
        for i in -200_000..=200_000 {
            let x = i as f64 * 1e-4 + 1.234e-7 * (i % 7) as f64;
            let (s, c) = sin_cos(x);
            let (ws, wc) = x.sin_cos();
            for (got, want) in [(s, ws), (c, wc)] {
                if want.abs() < 1e-3 {
                    assert!((got - want).abs() < 1e-16, "x = {x}: {got} vs {want}");
                } else {
                    worst = worst.max(ulps(got, want));
                    assert!(ulps(got, want) <= 1, "x = {x}: {got} vs {want}");
                }
            }
        }
        assert!(worst <= 1);
        assert_eq!(sin_cos(0.0), (0.0, 1.0));
        assert_eq!(sin_cos(-0.0).0.to_bits(), (-0.0f64).to_bits());
    }

    /// Each lane is the scalar form, in every quadrant and at the fallbacks.
    #[test]
    fn lanes_are_the_scalar_form() {
        let special = [0.0, -0.0, 1.0e6, f64::INFINITY, -f64::INFINITY, 1e-300];
        for i in -5_000i64..5_000 {
            let base = i as f64 * 3.1e-3 + 1.7e-9 * (i % 11) as f64;
            let x = [
                base,
                -base * 0.7,
                special[(i.unsigned_abs() as usize) % 6],
                base * 2.3,
            ];
            let (s, c) = sin_cos_lanes(x);
            for k in 0..4 {
                let (ws, wc) = sin_cos(x[k]);
                assert_eq!(
                    (s[k].to_bits(), c[k].to_bits()),
                    (ws.to_bits(), wc.to_bits()),
                    "{}",
                    x[k]
                );
            }
        }
        let (s, c) = sin_cos_lanes([f64::NAN]);
        assert!(s[0].is_nan() && c[0].is_nan());
    }

    /// Outside the reduction's range and for non-finite input: the system library's answer.
    #[test]
    fn falls_back_beyond_its_range() {
        for x in [1.0e6, -3.0e7, f64::INFINITY, f64::NEG_INFINITY] {
            let (s, c) = sin_cos(x);
            let (ws, wc) = x.sin_cos();
            assert_eq!(
                (s.to_bits(), c.to_bits()),
                (ws.to_bits(), wc.to_bits()),
                "{x}"
            );
        }
        let (s, c) = sin_cos(f64::NAN);
        assert!(s.is_nan() && c.is_nan());
    }
}

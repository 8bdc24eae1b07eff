//! e^x and e^x − 1 for the exponential force laws, within 2 ulp of `f64::exp` and
//! `f64::exp_m1` and within 1 ulp for all but ~0.1 % of arguments in [−1, 1] (tested on a
//! dense grid), in about two thirds of the system library's instructions: they run ~36
//! times per right-hand side (glibc's `exp` also goes through an errno wrapper).

use crate::cpu::mul_add;

/// 1.5·2⁵²: adding it rounds a double of magnitude < 2⁵¹ to an integer, in the low bits.
const ROUNDING: f64 = 6_755_399_441_055_744.0;
const INV_LN2: f64 = std::f64::consts::LOG2_E;
/// ln 2 split so that k·LN2_HI is exact for |k| < 2²⁰ (fdlibm's Cody-Waite constants
/// 6.93147180369123816490e-01 and 1.90821492927058770002e-10, bit for bit).
const LN2_HI: f64 = f64::from_bits(0x3fe6_2e42_fee0_0000);
const LN2_LO: f64 = f64::from_bits(0x3dea_39ef_3579_3c76);
/// 1/n! for n = 13 down to 2: Taylor series of e^r − 1 on |r| ≤ ln2/2 (truncation < 1e-17 r).
const TAYLOR: [f64; 12] = [
    1.0 / 6_227_020_800.0,
    1.0 / 479_001_600.0,
    1.0 / 39_916_800.0,
    1.0 / 3_628_800.0,
    1.0 / 362_880.0,
    1.0 / 40_320.0,
    1.0 / 5_040.0,
    1.0 / 720.0,
    1.0 / 120.0,
    1.0 / 24.0,
    1.0 / 6.0,
    0.5,
];

/// 2^(k−1) from `shifted` = ROUNDING + k (k an integer with k − 1 + 1023 in [1, 2046]):
/// ROUNDING + k + 1022 has k + 1022 in its low mantissa bits (ROUNDING's are zero there), and
/// shifting them into the exponent field gives the power of two. Float add and integer shift
/// only, so it vectorises; garbage (but no panic) outside that range, where callers select
/// another value.
#[inline(always)]
fn half_power_of_two(shifted: f64) -> f64 {
    f64::from_bits((shifted + 1022.0).to_bits() << 52)
}

/// The shared reduction x = k ln2 + r, |r| ≤ ln2/2, in every lane: (2^(k−1), e^r − 1), the
/// latter from the Taylor series. Each step is one loop over the lanes, so the compiler turns
/// it into vector instructions (the bit tricks included).
#[inline(always)]
fn reduce<const L: usize>(x: [f64; L]) -> ([f64; L], [f64; L]) {
    let mut shifted = [0.0; L];
    for i in 0..L {
        shifted[i] = mul_add(x[i], INV_LN2, ROUNDING);
    }
    let mut r = [0.0; L];
    for i in 0..L {
        let kf = shifted[i] - ROUNDING;
        r[i] = mul_add(-kf, LN2_LO, mul_add(-kf, LN2_HI, x[i]));
    }
    // Estrin's scheme: four dependent multiply-adds instead of Horner's eleven (the chain's
    // latency, not its operation count, bounds a scalar ligament's or one lane group's time).
    let c = |n: usize| TAYLOR[11 - n]; // coefficient of r^n in q
    let (mut h, mut em1_r) = ([0.0; L], [0.0; L]);
    for i in 0..L {
        let r1 = r[i];
        let r2 = r1 * r1;
        let r4 = r2 * r2;
        let pair = |n: usize| mul_add(c(n + 1), r1, c(n));
        let p0 = mul_add(pair(2), r2, pair(0));
        let p4 = mul_add(pair(6), r2, pair(4));
        let p8 = mul_add(pair(10), r2, pair(8));
        let q = mul_add(mul_add(p8, r4, p4), r4, p0);
        h[i] = half_power_of_two(shifted[i]);
        em1_r[i] = mul_add(r2, q, r1);
    }
    (h, em1_r)
}

/// e^x − 1 in every lane, accurate near 0 (the toe regions of the exponential curves).
///
/// e^x − 1 = 2^k (e^r − 1) + (2^k − 1), written as 2 (h (e^r − 1) + (h − ½)) with
/// h = 2^(k−1) so that every k up to overflow has a normal h. −1 below x = −40, +∞ above
/// ln(f64::MAX); NaN stays NaN.
#[inline(always)]
pub fn expm1_lanes<const L: usize>(x: [f64; L]) -> [f64; L] {
    let (h, em1_r) = reduce(x);
    let mut out = [0.0; L];
    for i in 0..L {
        let y = 2.0 * mul_add(h[i], em1_r[i], h[i] - 0.5);
        let y = if x[i] < -40.0 { -1.0 } else { y };
        out[i] = if x[i] > 709.78 { f64::INFINITY } else { y };
    }
    out
}

/// [`expm1_lanes`] of one value.
#[inline]
pub fn expm1(x: f64) -> f64 {
    expm1_lanes([x])[0]
}

/// [`exp`] in every lane, bit for bit: the reduction and select in vector code, then the rare
/// lanes below −707 (or NaN) from `f64::exp` one by one.
#[inline(always)]
pub fn exp_lanes<const L: usize>(x: [f64; L]) -> [f64; L] {
    let (h, em1_r) = reduce(x);
    let mut out = [0.0; L];
    for i in 0..L {
        let y = 2.0 * (h[i] * (1.0 + em1_r[i]));
        out[i] = if x[i] > 709.78 { f64::INFINITY } else { y };
    }
    // Tested for all lanes at once and fixed up out of line: inside the loop the compiler
    // speculated `f64::exp` for every lane (a libm call each).
    let mut rare = false;
    for &v in &x {
        rare |= v < -707.0 || v.is_nan();
    }
    if rare {
        exp_of_rare_lanes(&x, &mut out);
    }
    out
}

/// [`exp_lanes`]'s lanes below −707 or NaN, by `f64::exp`.
#[cold]
#[inline(never)]
fn exp_of_rare_lanes<const L: usize>(x: &[f64; L], out: &mut [f64; L]) {
    for i in 0..L {
        if x[i] < -707.0 || x[i].is_nan() {
            out[i] = x[i].exp();
        }
    }
}

/// e^x = 2^k (1 + (e^r − 1)), with 2^k as 2·2^(k−1) (the reduction of [`expm1_lanes`]). +∞
/// above ln(f64::MAX); below −707 (results near the subnormal range) it defers to `f64::exp`.
#[inline]
pub fn exp(x: f64) -> f64 {
    if x > 709.78 {
        return f64::INFINITY;
    }
    if x < -707.0 || x.is_nan() {
        // The subnormal range, and NaN.
        return x.exp();
    }
    let ([h], [em1_r]) = reduce([x]);
    2.0 * (h * (1.0 + em1_r))
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// Distance in units in the last place (same-sign finite values).
    fn ulps(a: f64, b: f64) -> u64 {
        if a == b {
            return 0;
        }
        (a.to_bits() as i64 - b.to_bits() as i64).unsigned_abs()
    }

    proptest! {
        #[test]
        fn matches_std_across_the_range(x in -45.0f64..709.7) {
            let (got, want) = (expm1(x), x.exp_m1());
            prop_assert!(ulps(got, want) <= 2, "x = {x:e}: {got:e} vs {want:e}");
        }

        #[test]
        fn matches_std_near_zero(x in -1e-3f64..1e-3) {
            let (got, want) = (expm1(x), x.exp_m1());
            prop_assert!(ulps(got, want) <= 2, "x = {x:e}: {got:e} vs {want:e}");
        }
    }

    proptest! {
        #[test]
        fn exp_matches_std(x in -707.0f64..709.7) {
            let (got, want) = (exp(x), x.exp());
            prop_assert!(ulps(got, want) <= 2, "x = {x:e}: {got:e} vs {want:e}");
        }

        #[test]
        fn exp_matches_std_on_the_force_range(x in -60.0f64..20.0) {
            let (got, want) = (exp(x), x.exp());
            prop_assert!(ulps(got, want) <= 2, "x = {x:e}: {got:e} vs {want:e}");
        }
    }

    proptest! {
        /// Four lanes at once (the vectorised build) are as accurate as one.
        #[test]
        fn four_lanes_match_std(x in prop::array::uniform4(-45.0f64..709.7)) {
            let v = expm1_lanes(x);
            for i in 0..4 {
                prop_assert!(ulps(v[i], x[i].exp_m1()) <= 2, "x = {:e}: {:e}", x[i], v[i]);
            }
        }
    }

    /// A dense grid: never more than 2 ulp off, and 1 ulp off at most for nearly all
    /// arguments (2 ulp for ~0.13 % of [−1, 1], where the reduction's k = ±1 leaves
    /// |r| near ln2/2; none above x = 5).
    #[test]
    fn dense_grid_error_in_ulps() {
        for (lo, hi, allowed_two) in [(-1.0, 1.0, 0.003), (-45.0, 5.0, 0.001), (5.0, 709.0, 0.0)] {
            let n = 400_000;
            let (mut worst, mut two) = (0, 0);
            for j in 0..n {
                let x: f64 = lo + (hi - lo) * (j as f64 + 0.5) / n as f64;
                for u in [ulps(expm1(x), x.exp_m1()), ulps(exp(x), x.exp())] {
                    worst = worst.max(u);
                    two += usize::from(u > 1);
                }
            }
            assert!(worst <= 2, "[{lo}, {hi}]: {worst} ulp");
            let share = two as f64 / (2 * n) as f64;
            assert!(
                share <= allowed_two,
                "[{lo}, {hi}]: {share} of values 2 ulp off"
            );
        }
    }

    #[test]
    fn exp_special_values() {
        assert!(exp(f64::NAN).is_nan());
        assert_eq!(exp(0.0), 1.0);
        assert_eq!(exp(710.0), f64::INFINITY);
        assert_eq!(exp(-1e6), 0.0);
        assert_eq!(exp(-720.0), (-720.0f64).exp());
        assert!(ulps(exp(709.7), 709.7f64.exp()) <= 1);
    }

    #[test]
    fn exp_lanes_are_exp_bit_for_bit() {
        let special = [
            f64::NAN,
            -1e6,
            -720.0,
            -707.0,
            -706.9,
            0.0,
            -0.0,
            709.7,
            709.79,
            710.0,
        ];
        let mut xs: Vec<f64> = special.to_vec();
        xs.extend((0..4000).map(|k| -750.0 + 1500.0 * k as f64 / 3999.0));
        xs.extend((0..4000).map(|k| -3.0 + 6.0 * k as f64 / 3999.0));
        for chunk in xs.chunks(4) {
            let mut x = [0.0; 4];
            x[..chunk.len()].copy_from_slice(chunk);
            for (i, y) in exp_lanes(x).into_iter().enumerate() {
                assert_eq!(y.to_bits(), exp(x[i]).to_bits(), "{}", x[i]);
            }
        }
    }

    #[test]
    fn tiny_exact_and_special_values() {
        for x in [1e-300, -1e-300, 1e-17, 5e-9, 0.0, 1.0, -1.0] {
            assert!(ulps(expm1(x), x.exp_m1()) <= 1, "{x:e}");
        }
        assert!(expm1(f64::NAN).is_nan());
        assert_eq!(expm1(710.0), f64::INFINITY);
        assert_eq!(expm1(f64::INFINITY), f64::INFINITY);
        assert_eq!(expm1(-1e6), -1.0);
        assert_eq!(expm1(f64::NEG_INFINITY), -1.0);
        // Just below overflow: finite and within an ulp of std.
        assert!(ulps(expm1(709.7), 709.7f64.exp_m1()) <= 1);
        // Rounding boundaries of k.
        for k in -50..1024 {
            let x = k as f64 * std::f64::consts::LN_2 * 0.5;
            if x < 709.7 {
                assert!(ulps(expm1(x), x.exp_m1()) <= 1, "{x:e}");
            }
        }
    }
}

//! The Radau IIA (order 5) method's constants: nodes, the error estimate's weights, the
//! transformation T that diagonalises its matrix (Hairer's digits), the eigenvalues, and the
//! collocation polynomial the stage increments define.

// Hairer's constants are kept digit for digit as published.
#![allow(clippy::excessive_precision)]

pub(super) const SQ6: f64 = 2.449_489_742_783_178;
pub(super) const C1: f64 = (4.0 - SQ6) / 10.0;
pub(super) const C2: f64 = (4.0 + SQ6) / 10.0;
pub(super) const C1M1: f64 = C1 - 1.0;
pub(super) const C2M1: f64 = C2 - 1.0;
pub(super) const C1MC2: f64 = C1 - C2;
pub(super) const DD1: f64 = -(13.0 + 7.0 * SQ6) / 3.0;
pub(super) const DD2: f64 = (-13.0 + 7.0 * SQ6) / 3.0;
pub(super) const DD3: f64 = -1.0 / 3.0;
// T and T⁻¹ diagonalise the Radau IIA matrix (Hairer's values).
pub(super) const T11: f64 = 9.123_239_487_089_294_279e-2;
pub(super) const T12: f64 = -0.141_255_295_020_954_208_43;
pub(super) const T13: f64 = -3.002_919_410_514_742_449_2e-2;
pub(super) const T21: f64 = 0.241_717_932_707_107_018_96;
pub(super) const T22: f64 = 0.204_129_352_293_799_931_99;
pub(super) const T23: f64 = 0.382_942_112_757_261_937_79;
pub(super) const T31: f64 = 0.966_048_182_615_092_936_19;
pub(super) const TI11: f64 = 4.325_579_890_063_155_351;
pub(super) const TI12: f64 = 0.339_199_251_815_809_869_54;
pub(super) const TI13: f64 = 0.541_770_539_935_874_871_19;
pub(super) const TI21: f64 = -4.178_718_591_551_904_727_3;
pub(super) const TI22: f64 = -0.327_682_820_761_062_387_08;
pub(super) const TI23: f64 = 0.476_623_554_500_550_451_96;
pub(super) const TI31: f64 = -0.502_872_634_945_786_875_95;
pub(super) const TI32: f64 = 2.571_926_949_855_605_429_2;
pub(super) const TI33: f64 = -0.596_039_204_828_224_924_97;

/// The eigenvalue parameters γ = 1/u1 and α ± iβ of the inverse Radau matrix.
pub(super) fn eigen_params() -> (f64, f64, f64) {
    let c81 = 81f64.cbrt();
    let c9 = 9f64.cbrt();
    let u1 = (6.0 + c81 - c9) / 30.0;
    let alph = (12.0 - c81 + c9) / 60.0;
    let beta = (c81 + c9) * 3f64.sqrt() / 60.0;
    let cno = alph * alph + beta * beta;
    (1.0 / u1, alph / cno, beta / cno)
}

/// Coefficients (c1, c2, c3) of the collocation polynomial of one component from its stage
/// increments z: y(x_end + s h) = y_end + s (c1 + (s − C2M1)(c2 + (s − C1M1) c3)).
#[inline]
pub(super) fn collocation(z1: f64, z2: f64, z3: f64) -> [f64; 3] {
    // Reciprocals of the node constants: multiplications instead of five divisions.
    const R_C2M1: f64 = 1.0 / C2M1;
    const R_C1MC2: f64 = 1.0 / C1MC2;
    const R_C1: f64 = 1.0 / C1;
    const R_C2: f64 = 1.0 / C2;
    const R_C1M1: f64 = 1.0 / C1M1;
    let c1 = (z2 - z3) * R_C2M1;
    let ak = (z1 - z2) * R_C1MC2;
    let acont3 = (ak - z1 * R_C1) * R_C2;
    let c2 = (ak - c1) * R_C1M1;
    [c1, c2, c2 - acont3]
}

/// Dense output of a step not yet accepted (y at its start, stage increments z), at
/// s = (t − x_end)/h: the polynomial [`Radau5::accept`] keeps.
pub(super) fn candidate_dense(
    y: &[f64],
    z1: &[f64],
    z2: &[f64],
    z3: &[f64],
    s: f64,
    out: &mut [f64],
) {
    for i in 0..y.len() {
        let [c1, c2, c3] = collocation(z1[i], z2[i], z3[i]);
        out[i] = y[i] + z3[i] + s * (c1 + (s - C2M1) * (c2 + (s - C1M1) * c3));
    }
}

//! OpenSim's Thelen2003Muscle curve set (Thelen 2003, J Biomech Eng 125:70-77, as implemented
//! in opensim-core `OpenSim/Actuators/Thelen2003Muscle.cpp`, OpenSim 4.x), so that a muscle
//! imported from an `.osim` file behaves as it does in OpenSim.
//!
//! - active force-length: Gaussian `f_l = exp(−(l̃ − 1)²/KshapeActive)`;
//! - passive: `f_pe = (exp(KshapePassive (l̃ − 1)/FmaxMuscleStrain) − 1)/(exp(KshapePassive) − 1)`
//!   for l̃ > 1, else 0 (no damping);
//! - tendon: exponential toe (k_toe = 3, F_toe = 0.33, ε_toe = 99 ε0 e³/(166 e³ − 67)) then linear
//!   with slope k_lin = 0.67/(ε0 − ε_toe), so `f_t(ε0) = 1`;
//! - force-velocity: Thelen's eqs. 6-7 solved for the fibre velocity with `Af` and `Flen`, with
//!   linear extrapolation below zero force and above `fv_linear_extrap_threshold · Flen · a f_l`;
//! - activation: `ȧ = (u − a)/τ`, `τ = τ_act (0.5 + 1.5 a)` rising, `τ_deact/(0.5 + 1.5 a)`
//!   falling, excitation and activation both clamped to `[minimum_activation, 1]` as in
//!   `MuscleFirstOrderActivationDynamicModel::calcDerivative`; forces use the clamped activation;
//! - minimum fibre length (`MuscleFixedWidthPennationModel`): `h / sin(maximum_pennation_angle)`
//!   (h = l_opt sin θ0), or `0.01 l_opt` when the maximum pennation angle is zero. A shorter fibre
//!   state is evaluated at that length, and while it would shorten further its velocity is zero
//!   (`Thelen2003Muscle::isFiberStateClamped`).
//!
//! The parameters shared with the paper's set (FmaxTendonStrain, FmaxMuscleStrain,
//! KshapePassive, time constants, v_max) are read from [`MuscleParams`]; [`ThelenParams`] holds
//! the rest.

use serde::{Deserialize, Serialize};

use super::exp::exp;
use super::muscle::{MtuConstants, MuscleParams, MuscleState};
use crate::error::{AnkleError, Result};

mod lanes;

pub use lanes::ThelenLanes;

/// Toe-region shape of the Thelen tendon curve.
pub const K_TOE: f64 = 3.0;
/// Normalised tendon force at the end of the toe region.
pub const F_TOE: f64 = 0.33;

/// OpenSim 4.6 class defaults of `Thelen2003Muscle` (used for properties absent from a file).
pub mod defaults {
    pub const KSHAPE_ACTIVE: f64 = 0.45;
    pub const KSHAPE_PASSIVE: f64 = 5.0;
    pub const FMAX_MUSCLE_STRAIN: f64 = 0.6;
    pub const FMAX_TENDON_STRAIN: f64 = 0.04;
    pub const AF: f64 = 0.25;
    pub const FLEN: f64 = 1.4;
    pub const FV_LINEAR_EXTRAP_THRESHOLD: f64 = 0.95;
    /// acos(0.1) ≈ 84.26°.
    pub const MAXIMUM_PENNATION_ANGLE: f64 = 1.4706289056333368;
    pub const MINIMUM_ACTIVATION: f64 = 0.01;
    pub const ACTIVATION_TIME_CONSTANT: f64 = 0.015;
    pub const DEACTIVATION_TIME_CONSTANT: f64 = 0.050;
}

/// The Thelen2003-only parameters of one muscle.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ThelenParams {
    /// KshapeActive: width of the Gaussian active force-length curve.
    pub kshape_active: f64,
    /// Af: force-velocity shape factor.
    pub af: f64,
    /// Flen: maximum normalised eccentric force.
    pub flen: f64,
    /// fv_linear_extrap_threshold (fraction of Flen above which f_v is extrapolated linearly).
    pub fv_linear_extrap_threshold: f64,
    /// maximum_pennation_angle (rad).
    pub maximum_pennation_angle: f64,
    /// minimum_activation.
    pub minimum_activation: f64,
}

impl Default for ThelenParams {
    fn default() -> Self {
        Self {
            kshape_active: defaults::KSHAPE_ACTIVE,
            af: defaults::AF,
            flen: defaults::FLEN,
            fv_linear_extrap_threshold: defaults::FV_LINEAR_EXTRAP_THRESHOLD,
            maximum_pennation_angle: defaults::MAXIMUM_PENNATION_ANGLE,
            minimum_activation: defaults::MINIMUM_ACTIVATION,
        }
    }
}

impl ThelenParams {
    /// The checks of `Thelen2003Muscle::extendFinalizeFromProperties`; errors name `{path}.field`.
    pub fn validate(&self, path: &str) -> Result<()> {
        let bad = |name: &str, v: f64, want: &str| {
            Err(AnkleError::model(
                format!("{path}.{name}"),
                format!("must be {want}, got {v}"),
            ))
        };
        let fin = |v: f64| v.is_finite();
        if !(fin(self.kshape_active) && self.kshape_active > 0.0) {
            return bad("kshape_active", self.kshape_active, "finite and > 0");
        }
        if !(fin(self.af) && self.af > 0.0) {
            return bad("af", self.af, "finite and > 0");
        }
        if !(fin(self.flen) && self.flen > 1.0) {
            return bad("flen", self.flen, "finite and > 1");
        }
        let t = self.fv_linear_extrap_threshold;
        if !(fin(t) && t > 1.0 / self.flen && t <= 1.0) {
            return bad("fv_linear_extrap_threshold", t, "in (1/flen, 1]");
        }
        let m = self.maximum_pennation_angle;
        if !(fin(m) && (0.0..std::f64::consts::FRAC_PI_2).contains(&m)) {
            return bad("maximum_pennation_angle", m, "in [0, pi/2) rad");
        }
        let a = self.minimum_activation;
        if !(fin(a) && a > 0.0 && a < 1.0) {
            return bad("minimum_activation", a, "in (0, 1)");
        }
        Ok(())
    }

    /// Activation clamped to `[minimum_activation, 1]` (`clampActivation`).
    #[inline]
    pub fn clamp_activation(&self, a: f64) -> f64 {
        a.clamp(self.minimum_activation, 1.0)
    }
}

/// ε_toe = 99 ε0 e³/(166 e³ − 67) (the exact value behind Thelen's rounded 0.609 ε0).
#[inline]
pub fn toe_strain(e0: f64) -> f64 {
    let e3 = K_TOE.exp();
    99.0 * e0 * e3 / (166.0 * e3 - 67.0)
}

/// k_lin = 0.67/(ε0 − ε_toe).
#[inline]
pub fn linear_stiffness(e0: f64) -> f64 {
    (1.0 - F_TOE) / (e0 - toe_strain(e0))
}

/// Normalised tendon force at strain `strain` (`calcfse`).
#[inline]
pub fn tendon_force(strain: f64, e0: f64) -> f64 {
    let e_toe = toe_strain(e0);
    if strain > e_toe {
        linear_stiffness(e0) * (strain - e_toe) + F_TOE
    } else if strain > 0.0 {
        F_TOE / (K_TOE.exp() - 1.0) * (exp(K_TOE * strain / e_toe) - 1.0)
    } else {
        0.0
    }
}

/// d f_t / d ε (`calcDfseDtlN`).
#[inline]
pub fn tendon_stiffness(strain: f64, e0: f64) -> f64 {
    let e_toe = toe_strain(e0);
    if strain > e_toe {
        linear_stiffness(e0)
    } else if strain > 0.0 {
        F_TOE / (K_TOE.exp() - 1.0) * (K_TOE / e_toe) * exp(K_TOE * strain / e_toe)
    } else {
        0.0
    }
}

/// Gaussian active force-length multiplier (`calcfal`).
#[inline]
pub fn active_force_length(l_norm: f64, kshape_active: f64) -> f64 {
    let x = l_norm - 1.0;
    exp(-(x * x) / kshape_active)
}

/// Exponential passive force-length multiplier (`calcfpe`): zero for l̃ ≤ 1.
#[inline]
pub fn passive_force_length(l_norm: f64, kshape_passive: f64, e0: f64) -> f64 {
    if l_norm > 1.0 {
        (exp(kshape_passive * (l_norm - 1.0) / e0) - 1.0) / (kshape_passive.exp() - 1.0)
    } else {
        0.0
    }
}

/// Normalised fibre velocity (l_opt·v_max units, lengthening +) at which a fibre with
/// activation `a` and active force-length `fal` develops the active force `a_fal_fv`
/// (`Thelen2003Muscle::calcdlceN`: Thelen 2003 eqs. 6-7 with linear extrapolation).
pub fn normalized_fiber_velocity(tp: &ThelenParams, a: f64, fal: f64, a_fal_fv: f64) -> f64 {
    let af = tp.af;
    let flen = tp.flen;
    let afl = a * fal;
    let fm = a_fal_fv;
    let asy_c = 0.0;
    let asy_e = afl * flen;
    let thr = tp.fv_linear_extrap_threshold;
    let scale = 0.25 + 0.75 * a;
    let b_of = |f: f64| -> (f64, f64) {
        if f <= afl {
            (afl + f / af, 1.0 / af)
        } else {
            (
                (2.0 + 2.0 / af) * (afl * flen - f) / (flen - 1.0),
                -(2.0 + 2.0 / af) / (flen - 1.0),
            )
        }
    };
    if fm > asy_c && fm < asy_e * thr {
        let (b, _) = b_of(fm);
        scale * (fm - afl) / b
    } else {
        let fm0 = if fm <= asy_c { asy_c } else { thr * asy_e };
        let (b, db) = b_of(fm0);
        let v0 = scale * (fm0 - afl) / b;
        let slope = scale / b - scale * (fm0 - afl) / (b * b) * db;
        v0 + slope * (fm - fm0)
    }
}

/// Shortest fibre length (`MuscleFixedWidthPennationModel`): h / sin(maximum pennation), or
/// 1 % of the optimal length for a zero maximum pennation angle.
pub fn min_fiber_length(p: &MuscleParams, tp: &ThelenParams) -> f64 {
    if tp.maximum_pennation_angle > 1e-14 {
        p.fiber_thickness() / tp.maximum_pennation_angle.sin()
    } else {
        0.01 * p.optimal_fiber_length
    }
}

/// cos θ at fibre length l ≥ h (l sin θ = h).
#[inline]
fn cos_pennation(h: f64, l: f64) -> f64 {
    if l <= 0.0 {
        return 1.0;
    }
    ((l - h).max(0.0) * (l + h)).sqrt() / l
}

/// Activation dynamics of `MuscleFirstOrderActivationDynamicModel::calcDerivative`.
pub fn activation_rate(
    p: &MuscleParams,
    tp: &ThelenParams,
    excitation: f64,
    activation: f64,
) -> f64 {
    let u = tp.clamp_activation(excitation);
    let a = tp.clamp_activation(activation);
    let tau = if u > a {
        p.activation_time_constant * (0.5 + 1.5 * a)
    } else {
        p.deactivation_time_constant / (0.5 + 1.5 * a)
    };
    (u - a) / tau
}

/// ∂ȧ/∂a of [`activation_rate`] (zero outside `[minimum_activation, 1]`, where the state is clamped).
pub fn activation_rate_da(
    p: &MuscleParams,
    tp: &ThelenParams,
    excitation: f64,
    activation: f64,
) -> f64 {
    if activation < tp.minimum_activation || activation > 1.0 {
        return 0.0;
    }
    let u = tp.clamp_activation(excitation);
    let a = activation;
    let s = 0.5 + 1.5 * a;
    if u > a {
        (-s - 1.5 * (u - a)) / (p.activation_time_constant * s * s)
    } else {
        (-s + 1.5 * (u - a)) / p.deactivation_time_constant
    }
}

/// The constants of one Thelen2003 muscle that an evaluation would otherwise recompute (two
/// sines and four `exp`): built once per simulation by [`ThelenConstants::new`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ThelenConstants {
    params: ThelenParams,
    pub mtu: MtuConstants,
    toe_strain: f64,
    linear_stiffness: f64,
    /// F_toe/(e^k_toe − 1) and k_toe/ε_toe of the toe region.
    toe_scale: f64,
    toe_rate: f64,
    /// KshapePassive/FmaxMuscleStrain and 1/(e^KshapePassive − 1).
    passive_rate: f64,
    passive_scale: f64,
}

impl ThelenConstants {
    pub fn new(p: &MuscleParams, tp: &ThelenParams) -> Self {
        let e0 = p.tendon_strain_at_max_force;
        let toe = toe_strain(e0);
        Self {
            params: *tp,
            mtu: MtuConstants::new(p, min_fiber_length(p, tp)),
            toe_strain: toe,
            linear_stiffness: linear_stiffness(e0),
            toe_scale: F_TOE / (K_TOE.exp() - 1.0),
            toe_rate: K_TOE / toe,
            passive_rate: p.passive_shape / p.passive_strain_at_max_force,
            passive_scale: (p.passive_shape.exp() - 1.0).recip(),
        }
    }

    #[cfg(test)]
    fn tendon_force(&self, strain: f64) -> f64 {
        if strain > self.toe_strain {
            self.linear_stiffness * (strain - self.toe_strain) + F_TOE
        } else if strain > 0.0 {
            self.toe_scale * (exp(self.toe_rate * strain) - 1.0)
        } else {
            0.0
        }
    }

    #[cfg(test)]
    fn passive_force_length(&self, l_norm: f64) -> f64 {
        if l_norm > 1.0 {
            (exp(self.passive_rate * (l_norm - 1.0)) - 1.0) * self.passive_scale
        } else {
            0.0
        }
    }
}

/// Evaluates the muscle as `Thelen2003Muscle::calcMuscleLengthInfo`, `calcFiberVelocityInfo`
/// and `calcMuscleDynamicsInfo` do.
pub fn evaluate(
    p: &MuscleParams,
    tp: &ThelenParams,
    mtu_length: f64,
    fiber_length: f64,
    activation: f64,
) -> MuscleState {
    evaluate_with(
        &ThelenConstants::new(p, tp),
        mtu_length,
        fiber_length,
        activation,
    )
}

/// [`evaluate`] with the muscle's constants computed beforehand: the one-lane
/// [`ThelenLanes`] kernel, so a group of lanes gives these bits.
#[inline]
pub fn evaluate_with(
    k: &ThelenConstants,
    mtu_length: f64,
    fiber_length: f64,
    activation: f64,
) -> MuscleState {
    let [state] = ThelenLanes::new([k]).evaluate([mtu_length], [fiber_length], [activation]);
    state
}

/// The branching form the lane kernel follows (kept as its reference).
#[cfg(test)]
fn evaluate_branching(
    k: &ThelenConstants,
    mtu_length: f64,
    fiber_length: f64,
    activation: f64,
) -> MuscleState {
    let (tp, g) = (&k.params, &k.mtu);
    let l_min = g.min_fiber_length;
    let l_ce = if fiber_length < l_min {
        l_min
    } else {
        fiber_length
    };
    let cos = cos_pennation(g.thickness, l_ce);
    let tendon_length = mtu_length - l_ce * cos;
    let tendon_strain = g.tendon_strain(mtu_length, l_ce * cos);
    let fse = k.tendon_force(tendon_strain);
    let l_norm = l_ce * g.inv_optimal_fiber_length;
    let fal = active_force_length(l_norm, tp.kshape_active);
    let fpe = k.passive_force_length(l_norm);
    let a = tp.clamp_activation(activation);
    let a_fal_fv = fse / cos - fpe;
    let mut fv = a_fal_fv / (a * fal);
    let mut v_norm = normalized_fiber_velocity(tp, a, fal, a_fal_fv);
    // isFiberStateClamped: the state (not the clamped length) at or below the minimum and not lengthening.
    let clamped = fiber_length <= l_min && v_norm <= 0.0;
    if clamped {
        v_norm = 0.0;
        fv = 1.0;
    }
    let f_max = g.max_isometric_force;
    MuscleState {
        fiber_length: l_ce,
        cos_pennation: cos,
        tendon_length,
        tendon_strain,
        tendon_force: f_max * fse,
        active_force: if clamped { 0.0 } else { f_max * a * fal * fv },
        passive_force: f_max * fpe,
        fiber_velocity: v_norm * g.velocity_scale,
        normalized_velocity: v_norm,
        force_length: fal,
        force_velocity: fv,
    }
}

/// Fibre length in static equilibrium with the tendon at zero fibre velocity:
/// `f_t = (a f_l + f_pe) cos θ` with the activation clamped to `[minimum_activation, 1]`.
/// Root choice as in [`crate::force::muscle::static_equilibrium_fiber_length`]: the shortest
/// balancing fibre on `[l_min, l_slack]`; `l_min` when the fibre out-pulls a tendon there or the
/// tendon is slack even at `l_min`.
pub fn static_equilibrium_fiber_length(
    p: &MuscleParams,
    tp: &ThelenParams,
    mtu_length: f64,
    activation: f64,
) -> Result<f64> {
    let fail = |message: String| {
        AnkleError::Numerical {
        what: "muscle static equilibrium (Thelen2003)".into(),
        message: format!(
            "{message}: mtu_length = {mtu_length} m, activation = {activation}, l_opt = {} m, l_ts = {} m",
            p.optimal_fiber_length, p.tendon_slack_length
        ),
    }
    };
    if !(mtu_length.is_finite() && activation.is_finite()) {
        return Err(fail("non-finite input".into()));
    }
    let a = tp.clamp_activation(activation);
    let h = p.fiber_thickness();
    let residual = |l: f64| {
        let cos = cos_pennation(h, l);
        let strain = (mtu_length - l * cos - p.tendon_slack_length) / p.tendon_slack_length;
        let l_norm = l / p.optimal_fiber_length;
        tendon_force(strain, p.tendon_strain_at_max_force)
            - (a * active_force_length(l_norm, tp.kshape_active)
                + passive_force_length(l_norm, p.passive_shape, p.passive_strain_at_max_force))
                * cos
    };
    let l_min = min_fiber_length(p, tp);
    let along_slack = mtu_length - p.tendon_slack_length;
    if along_slack <= l_min * cos_pennation(h, l_min) {
        return Ok(l_min);
    }
    let r_min = residual(l_min);
    if !r_min.is_finite() {
        return Err(fail("non-finite force at the minimum fibre length".into()));
    }
    if r_min <= 0.0 {
        return Ok(l_min);
    }
    let l_slack = along_slack.hypot(h);
    const N: usize = 256;
    let (mut l0, mut r0) = (l_min, r_min);
    for i in 1..=N {
        let l1 = if i == N {
            l_slack
        } else {
            l_min + (l_slack - l_min) * (i as f64 / N as f64)
        };
        let r1 = residual(l1);
        if !r1.is_finite() {
            return Err(fail(format!("non-finite force at fibre length {l1} m")));
        }
        if r1 <= 0.0 {
            // Bisection to round-off.
            let (mut lo, mut hi) = (l0, l1);
            if r1 == 0.0 {
                return Ok(l1);
            }
            for _ in 0..200 {
                let mid = 0.5 * (lo + hi);
                if mid <= lo || mid >= hi {
                    break;
                }
                let rm = residual(mid);
                if rm > 0.0 {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            return Ok(0.5 * (lo + hi));
        }
        (l0, r0) = (l1, r1);
    }
    if r0 <= 1e-12 {
        return Ok(l_slack);
    }
    Err(fail("no sign change of tendon minus fibre force".into()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// gait2392's tibialis anterior with its Thelen2003 settings, scaled by `s`.
    fn muscle(s: f64, pennation: f64) -> MuscleParams {
        MuscleParams {
            max_isometric_force: 905.0 * s,
            optimal_fiber_length: 0.098 * s,
            tendon_slack_length: 0.223 * s,
            pennation_at_optimal: pennation,
            max_contraction_velocity: 10.0,
            activation_time_constant: 0.01,
            deactivation_time_constant: 0.04,
            tendon_strain_at_max_force: 0.033,
            passive_strain_at_max_force: 0.6,
            passive_shape: 4.0,
        }
    }

    fn bits(s: &MuscleState) -> [u64; 11] {
        [
            s.fiber_length,
            s.cos_pennation,
            s.tendon_length,
            s.tendon_strain,
            s.tendon_force,
            s.active_force,
            s.passive_force,
            s.fiber_velocity,
            s.normalized_velocity,
            s.force_length,
            s.force_velocity,
        ]
        .map(f64::to_bits)
    }

    proptest! {
        /// Four different muscles side by side: every lane is the branching form bit for bit,
        /// across held fibres, slack and toe-region tendons, the linear tendon, activations
        /// below the minimum and above 1, and both extrapolated ends of the velocity curve.
        #[test]
        fn lanes_are_the_branching_form(
            scale in prop::array::uniform4(0.6f64..1.5),
            pennation in prop::array::uniform4(0.0f64..0.5),
            af in prop::array::uniform4(0.1f64..0.5),
            flen in prop::array::uniform4(1.1f64..1.8),
            mtu in prop::array::uniform4(0.15f64..0.45),
            fiber in prop::array::uniform4(0.0f64..0.25),
            activation in prop::array::uniform4(-0.1f64..1.2),
        ) {
            let k: Vec<ThelenConstants> = (0..4)
                .map(|i| {
                    let tp = ThelenParams { af: af[i], flen: flen[i], ..ThelenParams::default() };
                    ThelenConstants::new(&muscle(scale[i], pennation[i]), &tp)
                })
                .collect();
            let lanes = ThelenLanes::new([&k[0], &k[1], &k[2], &k[3]]);
            let states = lanes.evaluate(mtu, fiber, activation);
            for i in 0..4 {
                let want = evaluate_branching(&k[i], mtu[i], fiber[i], activation[i]);
                prop_assert_eq!(bits(&states[i]), bits(&want), "lane {}", i);
                let one = evaluate_with(&k[i], mtu[i], fiber[i], activation[i]);
                prop_assert_eq!(bits(&one), bits(&want), "one lane {}", i);
            }
        }
    }

    #[test]
    fn non_finite_states_give_the_branching_forms_values() {
        let k = ThelenConstants::new(&muscle(1.0, 0.1), &ThelenParams::default());
        for (mtu, fiber, a) in [
            (f64::NAN, 0.1, 0.5),
            (0.3, f64::NAN, 0.5),
            (0.3, 0.1, f64::NAN),
            (f64::INFINITY, 0.1, 0.5),
            (0.3, 0.0, 0.0),
        ] {
            let got = evaluate_with(&k, mtu, fiber, a);
            let want = evaluate_branching(&k, mtu, fiber, a);
            assert_eq!(bits(&got), bits(&want), "{mtu} {fiber} {a}");
        }
    }

    #[test]
    fn toe_strain_matches_thelen_rounding() {
        assert!((toe_strain(1.0) - 0.609).abs() < 5e-4);
    }
}

//! The paper's Hill-muscle curve set: spline active force-length, eq.-16 force-velocity,
//! exponential passive fibre and tendon curves.

use serde::{Deserialize, Serialize};

use super::exp::{expm1, expm1_lanes};
use super::spline::NaturalCubicSpline;
use crate::error::{AnkleError, Result};

/// Where the default active force-length points come from.
pub const FORCE_LENGTH_SOURCE: &str = "OpenSim Delp1990 active force-length data points, \
     wrist.osim (Schutte1993Muscle_Deprecated) variant, with the far guards at ±35 dropped \
     (opensim-org/opensim-core Delp1990Muscle_Deprecated.cpp; opensim-models \
     Models/WristModel/wrist.osim)";

/// Default active force-length abscissae l̃ = l_ce / l_opt (see [`FORCE_LENGTH_SOURCE`]).
pub const FORCE_LENGTH_X: [f64; 13] = [
    0.401, 0.402, 0.4035, 0.52725, 0.62875, 0.71875, 0.86125, 1.045, 1.2175, 1.43875, 1.61875,
    1.62, 1.621,
];

/// Default active force-length ordinates f_l (see [`FORCE_LENGTH_SOURCE`]).
pub const FORCE_LENGTH_Y: [f64; 13] = [
    0.0, 0.0, 0.0, 0.226667, 0.636667, 0.856667, 0.95, 0.993333, 0.77, 0.246667, 0.0, 0.0, 0.0,
];

/// The paper's curve set (Jamwal et al. 2017, eqs. 16-20 as corrected in DESIGN.md).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MuscleCurves {
    /// Active force-length f_l(l̃); clamped at zero when evaluated.
    pub force_length: NaturalCubicSpline,
    /// Hill's a_f of the shortening branch a_f(1+ṽ)/(a_f−ṽ).
    pub fv_shortening_af: f64,
    /// Lengthening asymptote of f_v as ṽ → ∞.
    pub fv_eccentric_max: f64,
    /// Normalised fibre damping c_pe: F = Fmax · c_pe · ṽ (must be > 0 for a unique equilibrium).
    pub passive_damping: f64,
    /// k_T in f_t(ε) = (exp(k_T ε/ε0T) − 1)/(exp(k_T) − 1).
    pub tendon_shape: f64,
}

impl Default for MuscleCurves {
    fn default() -> Self {
        Self {
            force_length: NaturalCubicSpline::new(FORCE_LENGTH_X.to_vec(), FORCE_LENGTH_Y.to_vec())
                .expect("the built-in force-length points are strictly increasing"),
            fv_shortening_af: 0.25,
            fv_eccentric_max: 1.8,
            // Thelen2003Muscle_Deprecated default damping (OpenSim).
            passive_damping: 0.05,
            // Thelen's toe-region shape.
            tendon_shape: 3.0,
        }
    }
}

impl MuscleCurves {
    /// Checks the scalar parameters; errors name `{path}.field`.
    pub fn validate(&self, path: &str) -> Result<()> {
        let check = |name: &str, v: f64, ok: bool, want: &str| -> Result<()> {
            if v.is_finite() && ok {
                Ok(())
            } else {
                Err(AnkleError::model(
                    format!("{path}.{name}"),
                    format!("must be {want}, got {v}"),
                ))
            }
        };
        let af = self.fv_shortening_af;
        check("fv_shortening_af", af, af > 0.0, "finite and > 0")?;
        let fm = self.fv_eccentric_max;
        check("fv_eccentric_max", fm, fm > 1.0, "finite and > 1")?;
        let c = self.passive_damping;
        check(
            "passive_damping",
            c,
            c > 0.0,
            "finite and > 0 (the fibre equilibrium needs damping to be unique)",
        )?;
        let k = self.tendon_shape;
        check("tendon_shape", k, k > 0.0, "finite and > 0")?;
        Ok(())
    }

    /// Active force-length f_l(l̃), never negative.
    pub fn force_length(&self, l_norm: f64) -> f64 {
        let f = self.force_length.eval(l_norm);
        // Written so that NaN propagates instead of reading as zero force.
        if f <= 0.0 {
            0.0
        } else {
            f
        }
    }

    /// [`Self::force_length`] in every lane, bit for bit.
    #[inline(always)]
    pub fn force_length_lanes<const L: usize>(&self, l_norm: [f64; L]) -> [f64; L] {
        let f = self.force_length.eval_lanes(l_norm);
        let mut out = [0.0; L];
        for i in 0..L {
            // Written so that NaN propagates instead of reading as zero force.
            out[i] = if f[i] <= 0.0 { 0.0 } else { f[i] };
        }
        out
    }

    /// Active force-length and its derivative d f_l / d l̃ (zero where clamped).
    pub fn force_length_d(&self, l_norm: f64) -> (f64, f64) {
        let (f, df) = self.force_length.eval_d(l_norm);
        // Written so that NaN propagates instead of reading as zero force.
        if f <= 0.0 {
            (0.0, 0.0)
        } else {
            (f, df)
        }
    }

    /// Lengthening coefficient β of (1+αṽ)/(1+βṽ): β = (1 + 1/a_f)/(fmax − 1).
    pub fn fv_beta(&self) -> f64 {
        (1.0 + 1.0 / self.fv_shortening_af) / (self.fv_eccentric_max - 1.0)
    }

    /// Lengthening coefficient α = fmax · β (so f_v → fmax and is C¹ at ṽ = 0).
    pub fn fv_alpha(&self) -> f64 {
        self.fv_eccentric_max * self.fv_beta()
    }

    /// Force-velocity f_v(ṽ), ṽ = v_ce/(v_max l_opt), lengthening positive.
    pub fn force_velocity(&self, v_norm: f64) -> f64 {
        self.force_velocity_d(v_norm).0
    }

    /// Force-velocity and its derivative (eq. 16).
    ///
    /// Shortening (−1 ≤ ṽ ≤ 0): a_f(1+ṽ)/(a_f−ṽ); lengthening: (1+αṽ)/(1+βṽ). Below
    /// ṽ = −1 (fibre faster than v_max) the curve continues linearly with its slope at −1;
    /// this is an extrapolation guard that keeps f_v strictly increasing and C¹ on ℝ so the
    /// fibre equilibrium always has exactly one root.
    pub fn force_velocity_d(&self, v: f64) -> (f64, f64) {
        let af = self.fv_shortening_af;
        if v > 0.0 {
            let (alpha, beta) = (self.fv_alpha(), self.fv_beta());
            let den = 1.0 + beta * v;
            ((1.0 + alpha * v) / den, (alpha - beta) / (den * den))
        } else if v >= -1.0 {
            let den = af - v;
            (af * (1.0 + v) / den, af * (1.0 + af) / (den * den))
        } else {
            let slope = af / (1.0 + af);
            (slope * (1.0 + v), slope)
        }
    }

    /// Passive fibre force-length (exp(k_pe (l̃−1)/ε0M) − 1)/(exp(k_pe) − 1) for l̃ > 1, else 0.
    pub fn passive_force_length(&self, l_norm: f64, shape: f64, strain_at_one: f64) -> f64 {
        self.passive_force_length_d(l_norm, shape, strain_at_one).0
    }

    /// Passive fibre force-length and its derivative d/dl̃.
    pub fn passive_force_length_d(
        &self,
        l_norm: f64,
        shape: f64,
        strain_at_one: f64,
    ) -> (f64, f64) {
        exp_curve(l_norm - 1.0, shape, strain_at_one)
    }

    /// Tendon force-strain f_t(ε) = (exp(k_T ε/ε0T) − 1)/(exp(k_T) − 1), exactly 0 when slack.
    pub fn tendon_force_strain(&self, strain: f64, strain_at_one: f64) -> f64 {
        self.tendon_force_strain_d(strain, strain_at_one).0
    }

    /// Tendon force-strain and its derivative d f_t / dε.
    pub fn tendon_force_strain_d(&self, strain: f64, strain_at_one: f64) -> (f64, f64) {
        exp_curve(strain, self.tendon_shape, strain_at_one)
    }
}

/// (exp(k s/s1) − 1)/(exp(k) − 1) for s > 0, else 0; equals 1 at s = s1. NaN propagates.
fn exp_curve(s: f64, k: f64, s1: f64) -> (f64, f64) {
    ExpCurve::new(k, s1).value_d(s)
}

/// f(s) = (exp(k s/s1) − 1)/(exp(k) − 1) for s > 0, else 0, with k/s1 and 1/(e^k − 1) stored
/// (the muscle keeps one per curve for the whole simulation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ExpCurve {
    pub(crate) rate: f64,
    pub(crate) scale: f64,
}

impl ExpCurve {
    pub(crate) fn new(shape: f64, strain_at_one: f64) -> Self {
        Self {
            rate: shape / strain_at_one,
            scale: shape.exp_m1().recip(),
        }
    }

    /// f(s) in every lane. Written so that NaN propagates instead of reading as a slack
    /// element; expm1 keeps the toe region accurate at tiny strains.
    #[inline(always)]
    pub(crate) fn value_lanes<const L: usize>(&self, s: [f64; L]) -> [f64; L] {
        let em1 = expm1_lanes(s.map(|s| self.rate * s));
        std::array::from_fn(|i| {
            if s[i] <= 0.0 {
                0.0
            } else {
                em1[i] * self.scale
            }
        })
    }

    /// Value and derivative d f/ds.
    pub(crate) fn value_d(&self, s: f64) -> (f64, f64) {
        if s <= 0.0 {
            return (0.0, 0.0);
        }
        let em1 = expm1(self.rate * s);
        (em1 * self.scale, self.rate * (em1 + 1.0) * self.scale)
    }
}

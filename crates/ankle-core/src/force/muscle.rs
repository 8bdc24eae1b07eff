//! Hill-type muscle-tendon unit (paper eqs. 15-23 as corrected in DESIGN.md): elastic
//! tendon in series with a pennated fibre (active, passive and damping elements), fibre
//! length as state, the fibre velocity found from the force equilibrium.

use serde::{Deserialize, Serialize};

use super::curves::{ExpCurve, MuscleCurves};
use crate::error::{AnkleError, Result};

/// Cosine of the largest pennation angle at which the fibre is held (OpenSim: acos(0.1) ≈ 84.26°).
pub const MIN_COS_PENNATION: f64 = 0.1;

/// Smallest fibre length as a fraction of the optimal fibre length (OpenSim's 1 %).
pub const MIN_FIBER_LENGTH_FRACTION: f64 = 0.01;

/// How far past the tendon's slack length (in optimal fibre lengths) a fibre with nothing to
/// balance starts in [`static_equilibrium_fiber_length`].
pub const SLACK_MARGIN: f64 = 1e-4;

/// Number of scan intervals in [`static_equilibrium_fiber_length`] (resolution of root picking).
const EQUILIBRIUM_SCAN_INTERVALS: usize = 256;

/// Parameters of one muscle-tendon unit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MuscleParams {
    /// Fmax (N).
    pub max_isometric_force: f64,
    /// l_opt (m).
    pub optimal_fiber_length: f64,
    /// l_ts (m).
    pub tendon_slack_length: f64,
    /// θ0 (rad), pennation at optimal fibre length, 0 ≤ θ0 < π/2.
    pub pennation_at_optimal: f64,
    /// v_max in optimal fibre lengths per second (gait2392: 10).
    pub max_contraction_velocity: f64,
    /// Activation time constant (s).
    pub activation_time_constant: f64,
    /// Deactivation time constant (s).
    pub deactivation_time_constant: f64,
    /// ε0T: tendon strain at which the tendon force is Fmax (gait2392 FmaxTendonStrain 0.033).
    pub tendon_strain_at_max_force: f64,
    /// ε0M: fibre strain at which the passive force is Fmax (gait2392 FmaxMuscleStrain 0.6).
    pub passive_strain_at_max_force: f64,
    /// k_PE: passive exponential shape (gait2392 KshapePassive 4.0).
    pub passive_shape: f64,
}

impl MuscleParams {
    /// Checks every field; errors name `{path}.field`. NaN and infinities are rejected.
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
        let positive = |name: &str, v: f64, unit: &str| {
            check(name, v, v > 0.0, &format!("finite and > 0{unit}"))
        };
        positive("max_isometric_force", self.max_isometric_force, " N")?;
        positive("optimal_fiber_length", self.optimal_fiber_length, " m")?;
        positive("tendon_slack_length", self.tendon_slack_length, " m")?;
        let theta = self.pennation_at_optimal;
        check(
            "pennation_at_optimal",
            theta,
            (0.0..std::f64::consts::FRAC_PI_2).contains(&theta),
            "in [0, pi/2) rad",
        )?;
        positive(
            "max_contraction_velocity",
            self.max_contraction_velocity,
            " optimal fibre lengths per second",
        )?;
        positive(
            "activation_time_constant",
            self.activation_time_constant,
            " s",
        )?;
        positive(
            "deactivation_time_constant",
            self.deactivation_time_constant,
            " s",
        )?;
        positive(
            "tendon_strain_at_max_force",
            self.tendon_strain_at_max_force,
            "",
        )?;
        positive(
            "passive_strain_at_max_force",
            self.passive_strain_at_max_force,
            "",
        )?;
        positive("passive_shape", self.passive_shape, "")?;
        Ok(())
    }

    /// Constant muscle thickness h = l_opt sin θ0 (so l_ce sin θ = h).
    pub fn fiber_thickness(&self) -> f64 {
        self.optimal_fiber_length * self.pennation_at_optimal.sin()
    }

    /// Shortest fibre length: max(h / sin(acos(0.1)), 0.01 l_opt).
    ///
    /// As in OpenSim's Thelen2003Muscle, the fibre is held here: a shorter state is
    /// evaluated at this length and its shortening velocity is set to zero, so pennation
    /// never passes acos(0.1) ≈ 84° and the fibre never collapses.
    pub fn min_fiber_length(&self) -> f64 {
        let sin_max = (1.0 - MIN_COS_PENNATION * MIN_COS_PENNATION).sqrt();
        (self.fiber_thickness() / sin_max)
            .max(MIN_FIBER_LENGTH_FRACTION * self.optimal_fiber_length)
    }

    /// Cosine of pennation at fibre length `l` (≥ h), from l sin θ = h.
    fn cos_pennation(&self, fiber_length: f64) -> f64 {
        let h = self.fiber_thickness();
        // (l − h)(l + h) avoids cancellation of l² − h² for thin fibres.
        ((fiber_length - h) * (fiber_length + h)).sqrt() / fiber_length
    }
}

/// Activation dynamics ȧ = (u − a)/τ, τ = τ_act when u > a else τ_deact; u clamped to [0, 1].
pub fn activation_rate(p: &MuscleParams, excitation: f64, activation: f64) -> f64 {
    let u = excitation.clamp(0.0, 1.0);
    let tau = if u > activation {
        p.activation_time_constant
    } else {
        p.deactivation_time_constant
    };
    (u - activation) / tau
}

/// Everything about one muscle at one instant.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct MuscleState {
    /// Fibre length used (m): the state, or the minimum length if the state is below it.
    pub fiber_length: f64,
    /// cos θ of the pennation angle.
    pub cos_pennation: f64,
    /// Tendon length l_t = l_mt − l_ce cos θ (m).
    pub tendon_length: f64,
    /// Tendon strain (l_t − l_ts)/l_ts.
    pub tendon_strain: f64,
    /// N, along the MTU path: the force the MTU applies.
    pub tendon_force: f64,
    /// Active fibre force a Fmax f_l f_v (N, along the fibre).
    pub active_force: f64,
    /// Passive fibre force Fmax (f_pe + c_pe ṽ) (N, along the fibre; includes damping).
    pub passive_force: f64,
    /// m/s (d l_ce/dt: the state derivative).
    pub fiber_velocity: f64,
    /// ṽ = v_ce/(v_max l_opt) solving the equilibrium (not zeroed when the fibre is held).
    pub normalized_velocity: f64,
    /// f_l(l̃).
    pub force_length: f64,
    /// f_v(ṽ).
    pub force_velocity: f64,
}

/// The constants of a muscle-tendon unit that both curve sets use, computed once per simulation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MtuConstants {
    pub max_isometric_force: f64,
    /// h = l_opt sin θ0.
    pub thickness: f64,
    /// Where the curve set holds the fibre (its own rule).
    pub min_fiber_length: f64,
    pub inv_optimal_fiber_length: f64,
    pub tendon_slack_length: f64,
    pub inv_tendon_slack_length: f64,
    /// v_max · l_opt (m/s per unit ṽ).
    pub velocity_scale: f64,
}

impl MtuConstants {
    pub fn new(p: &MuscleParams, min_fiber_length: f64) -> Self {
        Self {
            max_isometric_force: p.max_isometric_force,
            thickness: p.fiber_thickness(),
            min_fiber_length,
            inv_optimal_fiber_length: p.optimal_fiber_length.recip(),
            tendon_slack_length: p.tendon_slack_length,
            inv_tendon_slack_length: p.tendon_slack_length.recip(),
            velocity_scale: p.max_contraction_velocity * p.optimal_fiber_length,
        }
    }

    /// Tendon strain at MTU length `mtu_length` with the fibre's path projection `along`.
    #[inline]
    pub fn tendon_strain(&self, mtu_length: f64, along: f64) -> f64 {
        (mtu_length - along - self.tendon_slack_length) * self.inv_tendon_slack_length
    }
}

/// The constants of one muscle under the paper's curve set that an evaluation would otherwise
/// recompute (a sine and two `expm1`): built once per simulation by [`MuscleConstants::new`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MuscleConstants {
    pub mtu: MtuConstants,
    tendon: ExpCurve,
    passive: ExpCurve,
    velocity: VelocityInverse,
}

impl MuscleConstants {
    pub fn new(p: &MuscleParams, c: &MuscleCurves) -> Self {
        Self {
            mtu: MtuConstants::new(p, p.min_fiber_length()),
            tendon: ExpCurve::new(c.tendon_shape, p.tendon_strain_at_max_force),
            passive: ExpCurve::new(p.passive_shape, p.passive_strain_at_max_force),
            velocity: VelocityInverse::new(c),
        }
    }
}

/// Evaluates the muscle at MTU length `mtu_length`, fibre length state `fiber_length` and
/// activation `activation`; negative activation is treated as zero.
///
/// The fibre velocity comes from the equilibrium F_t = (a Fmax f_l f_v(ṽ) + Fmax (f_pe +
/// c_pe ṽ)) cos θ, whose left side minus right side is strictly increasing in ṽ, so the
/// root is unique for every a ≥ 0, also at a = 0 or f_l = 0. Requires
/// `c.passive_damping > 0` ([`MuscleCurves::validate`]); otherwise the velocity is NaN.
pub fn evaluate(
    p: &MuscleParams,
    c: &MuscleCurves,
    mtu_length: f64,
    fiber_length: f64,
    activation: f64,
) -> MuscleState {
    evaluate_with(
        &MuscleConstants::new(p, c),
        c,
        mtu_length,
        fiber_length,
        activation,
    )
}

/// [`evaluate`] with the muscle's constants computed beforehand (the right-hand side's path).
#[inline]
pub fn evaluate_with(
    k: &MuscleConstants,
    c: &MuscleCurves,
    mtu_length: f64,
    fiber_length: f64,
    activation: f64,
) -> MuscleState {
    let g = &k.mtu;
    let (h, l_min) = (g.thickness, g.min_fiber_length);
    let held = fiber_length <= l_min;
    // Comparison form keeps a NaN state NaN instead of silently holding it.
    let l_ce = if fiber_length < l_min {
        l_min
    } else {
        fiber_length
    };
    // r = l cos θ; one division gives both cos θ = r/l and 1/cos θ = l/r (r ≥ 0.1 l: held).
    let r = ((l_ce - h) * (l_ce + h)).sqrt();
    let inv = (l_ce * r).recip();
    let cos = r * r * inv;
    let tendon_length = mtu_length - r;
    let tendon_strain = g.tendon_strain(mtu_length, r);
    let f_t = k.tendon.value(tendon_strain);
    let l_norm = l_ce * g.inv_optimal_fiber_length;
    let f_l = c.force_length(l_norm);
    let f_pe = k.passive.value(l_norm - 1.0);
    let a = if activation < 0.0 { 0.0 } else { activation };
    let active_gain = a * f_l;
    let v_norm = k
        .velocity
        .solve(active_gain, f_t * l_ce * l_ce * inv - f_pe);
    let f_v = c.force_velocity(v_norm);
    let f_max = g.max_isometric_force;
    let mut fiber_velocity = v_norm * g.velocity_scale;
    if held && fiber_velocity < 0.0 {
        fiber_velocity = 0.0;
    }
    MuscleState {
        fiber_length: l_ce,
        cos_pennation: cos,
        tendon_length,
        tendon_strain,
        tendon_force: f_max * f_t,
        active_force: f_max * active_gain * f_v,
        passive_force: f_max * (f_pe + c.passive_damping * v_norm),
        fiber_velocity,
        normalized_velocity: v_norm,
        force_length: f_l,
        force_velocity: f_v,
    }
}

/// The root ṽ of k f_v(ṽ) + c_pe ṽ = target (k = a f_l ≥ 0) in closed form.
///
/// Each branch of f_v is a ratio of linear functions, so on it the equation is a quadratic
/// (a line on the guard below ṽ = −1); the sign of the strictly increasing left side minus
/// target at ṽ = 0 and ṽ = −1 picks the branch, and the branch has exactly one root.
#[derive(Debug, Clone, Copy, PartialEq)]
struct VelocityInverse {
    /// a_f of the shortening branch a_f(1+ṽ)/(a_f−ṽ).
    af: f64,
    /// (1+αṽ)/(1+βṽ) of the lengthening branch.
    alpha: f64,
    beta: f64,
    damping: f64,
}

impl VelocityInverse {
    fn new(c: &MuscleCurves) -> Self {
        Self {
            af: c.fv_shortening_af,
            alpha: c.fv_alpha(),
            beta: c.fv_beta(),
            damping: c.passive_damping,
        }
    }

    #[inline]
    fn solve(&self, k: f64, target: f64) -> f64 {
        // c > 0 is validated with the curves; a NaN input stops here, an infinite one ends
        // as NaN or infinity below (the comparisons are written to let NaN through).
        let (af, c) = (self.af, self.damping);
        let h_at_zero = k - target;
        if h_at_zero.is_nan() || c.is_nan() || c <= 0.0 {
            return f64::NAN;
        }
        if h_at_zero == 0.0 {
            return 0.0;
        }
        if h_at_zero > 0.0 {
            if -c - target >= 0.0 {
                // Root at ṽ ≤ −1 on the linear guard of f_v.
                let s = af / (1.0 + af);
                return (target - k * s) / (k * s + c);
            }
            // k a_f (1+ṽ) + (c ṽ − target)(a_f − ṽ) = 0, i.e. c ṽ² − b ṽ − d = 0 with d > 0:
            // the negative root, in the form that does not cancel.
            let b = af * (k + c) + target;
            let d = af * h_at_zero;
            let root = (b * b + 4.0 * c * d).sqrt();
            let v = if b >= 0.0 {
                -2.0 * d / (b + root)
            } else {
                (b - root) / (2.0 * c)
            };
            v.clamp(-1.0, 0.0)
        } else {
            // k (1+αṽ) + (c ṽ − target)(1+βṽ) = 0, i.e. cβ ṽ² + b ṽ − e = 0 with e > 0:
            // the positive root.
            let (alpha, beta) = (self.alpha, self.beta);
            let b = k * alpha + c - target * beta;
            let e = -h_at_zero;
            let root = (b * b + 4.0 * c * beta * e).sqrt();
            let v = if b > 0.0 {
                2.0 * e / (b + root)
            } else {
                (root - b) / (2.0 * c * beta)
            };
            if v < 0.0 {
                0.0
            } else {
                v
            }
        }
    }
}

/// Fibre length at which the fibre is in static equilibrium with the tendon (ṽ = 0):
/// F_t = (a Fmax f_l + Fmax f_pe) cos θ.
///
/// The search runs over [l_min, l_slack], l_slack being the fibre length that puts the
/// tendon exactly at its slack length. Choices where the answer is not unique:
/// - several roots (descending limb of f_l): the shortest fibre, i.e. the longest tendon;
///   this first crossing from "tendon pulls harder" to "fibre pulls harder" is a stable
///   equilibrium. Roots closer together than 1/256 of the search range may be missed.
/// - a = 0 (or f_l = 0) with the fibre below its passive range once the tendon is slack:
///   every longer fibre balances a slack tendon; the answer is l_slack + [`SLACK_MARGIN`]·l_opt
///   (tendon slack by that much: off the kink of the tendon curve at slack, where an implicit
///   integrator's Newton iteration would start), or l_slack if the passive range begins
///   within that margin.
/// - the MTU so short that the tendon is slack even with the fibre at l_min, or the fibre
///   at l_min already out-pulling the tendon: l_min (the fibre is held there).
pub fn static_equilibrium_fiber_length(
    p: &MuscleParams,
    c: &MuscleCurves,
    mtu_length: f64,
    activation: f64,
) -> Result<f64> {
    let describe = || {
        format!(
            "mtu_length = {mtu_length} m, activation = {activation}, Fmax = {} N, l_opt = {} m, \
             l_ts = {} m, pennation = {} rad",
            p.max_isometric_force,
            p.optimal_fiber_length,
            p.tendon_slack_length,
            p.pennation_at_optimal
        )
    };
    let fail = |message: String| AnkleError::Numerical {
        what: "muscle static equilibrium".into(),
        message,
    };
    if !(mtu_length.is_finite() && activation.is_finite()) {
        return Err(fail(format!("non-finite input: {}", describe())));
    }
    let a = activation.max(0.0);
    let k = MuscleConstants::new(p, c);
    let h = k.mtu.thickness;
    // Tendon minus fibre force along the path, over Fmax, at ṽ = 0.
    let residual = |l_ce: f64| {
        let cos = ((l_ce - h) * (l_ce + h)).sqrt() / l_ce;
        let f_t = k.tendon.value(k.mtu.tendon_strain(mtu_length, l_ce * cos));
        let l_norm = l_ce * k.mtu.inv_optimal_fiber_length;
        let f_fibre = a * c.force_length(l_norm) + k.passive.value(l_norm - 1.0);
        f_t - f_fibre * cos
    };
    let l_min = p.min_fiber_length();
    let along_slack = mtu_length - p.tendon_slack_length;
    if along_slack <= l_min * p.cos_pennation(l_min) {
        return Ok(l_min);
    }
    let r_min = residual(l_min);
    if !r_min.is_finite() {
        return Err(fail(format!(
            "non-finite force at the minimum fibre length {l_min} m: {}",
            describe()
        )));
    }
    if r_min <= 0.0 {
        return Ok(l_min);
    }
    let l_slack = along_slack.hypot(h);
    // A root with the tendon (nearly) at slack and nothing to balance: every fibre a little
    // longer balances too; take one SLACK_MARGIN longer, so the state does not start on the
    // tendon's slack kink (where an implicit integrator's simplified Newton iteration fails).
    let margin = SLACK_MARGIN * p.optimal_fiber_length;
    let off_slack_kink = |l: f64| {
        let near_kink = l > l_slack - margin;
        if near_kink && residual(l) == 0.0 && residual(l.max(l_slack) + margin) == 0.0 {
            l.max(l_slack) + margin
        } else {
            l
        }
    };
    // Without activation the residual is non-increasing in l_ce (the tendon shortens, the
    // passive force and cos θ grow), so its first root needs no scan.
    let intervals = if a > 0.0 {
        EQUILIBRIUM_SCAN_INTERVALS
    } else {
        1
    };
    let (mut l0, mut r0) = (l_min, r_min);
    for i in 1..=intervals {
        let l1 = if i == intervals {
            l_slack
        } else {
            l_min + (l_slack - l_min) * (i as f64 / intervals as f64)
        };
        let r1 = residual(l1);
        if !r1.is_finite() {
            return Err(fail(format!(
                "non-finite force at fibre length {l1} m: {}",
                describe()
            )));
        }
        if r1 <= 0.0 {
            return Ok(off_slack_kink(bisect(&residual, l0, r0, l1, r1)));
        }
        (l0, r0) = (l1, r1);
    }
    // At l_slack the tendon force is zero up to round-off, so a positive residual there is
    // round-off of a tendon exactly at slack with no fibre force to balance.
    if r0 <= 1e-12 {
        return Ok(off_slack_kink(l_slack));
    }
    Err(fail(format!(
        "no sign change of tendon minus fibre force on [{l_min}, {l_slack}] m \
         (residual {r0:e} at the slack end): {}",
        describe()
    )))
}

/// Bisection on [l0, l1] with r(l0) > 0 ≥ r(l1), to round-off.
fn bisect(r: &impl Fn(f64) -> f64, mut l0: f64, mut r0: f64, mut l1: f64, mut r1: f64) -> f64 {
    if r1 == 0.0 {
        return l1;
    }
    for _ in 0..200 {
        let mid = 0.5 * (l0 + l1);
        if mid <= l0 || mid >= l1 {
            break;
        }
        let rm = r(mid);
        if rm == 0.0 {
            return mid;
        }
        if rm > 0.0 {
            (l0, r0) = (mid, rm);
        } else {
            (l1, r1) = (mid, rm);
        }
    }
    if r0.abs() <= r1.abs() {
        l0
    } else {
        l1
    }
}

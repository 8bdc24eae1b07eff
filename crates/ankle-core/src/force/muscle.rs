//! Hill-type muscle-tendon unit (paper eqs. 15-23 as corrected in DESIGN.md): elastic
//! tendon in series with a pennated fibre (active, passive and damping elements), fibre
//! length as state, the fibre velocity found from the force equilibrium.

use serde::{Deserialize, Serialize};

use super::curves::{ExpCurve, MuscleCurves};
use super::exp::expm1_lanes;
use crate::error::{AnkleError, Result};

pub use super::equilibrium::{static_equilibrium_fiber_length, SLACK_MARGIN};

/// Cosine of the largest pennation angle at which the fibre is held (OpenSim: acos(0.1) ≈ 84.26°).
pub const MIN_COS_PENNATION: f64 = 0.1;

/// Smallest fibre length as a fraction of the optimal fibre length (OpenSim's 1 %).
pub const MIN_FIBER_LENGTH_FRACTION: f64 = 0.01;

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
    pub(crate) fn cos_pennation(&self, fiber_length: f64) -> f64 {
        let h = self.fiber_thickness();
        // (l − h)(l + h) avoids cancellation of l² − h² for thin fibres.
        ((fiber_length - h) * (fiber_length + h)).sqrt() / fiber_length
    }
}

/// Activation dynamics ȧ = (u − a)/τ, τ = τ_act when u > a else τ_deact; u clamped to [0, 1].
pub fn activation_rate(p: &MuscleParams, excitation: f64, activation: f64) -> f64 {
    activation_rate_with(
        p.activation_time_constant,
        p.deactivation_time_constant,
        excitation,
        activation,
    )
}

/// [`activation_rate`] from the two time constants (branch-free: a loop of it vectorises).
#[inline(always)]
pub fn activation_rate_with(tau_act: f64, tau_deact: f64, excitation: f64, activation: f64) -> f64 {
    let u = excitation.clamp(0.0, 1.0);
    let tau = if u > activation { tau_act } else { tau_deact };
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
    pub(crate) tendon: ExpCurve,
    pub(crate) passive: ExpCurve,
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

/// [`evaluate`] with the muscle's constants computed beforehand: [`PaperLanes`] with one lane.
#[inline]
pub fn evaluate_with(
    k: &MuscleConstants,
    c: &MuscleCurves,
    mtu_length: f64,
    fiber_length: f64,
    activation: f64,
) -> MuscleState {
    PaperLanes::new([k]).evaluate(c, [mtu_length], [fiber_length], [activation])[0]
}

/// `[f(0), …, f(L − 1)]`: one step of a lane kernel.
#[inline(always)]
fn lanes<const L: usize>(f: impl Fn(usize) -> f64) -> [f64; L] {
    let mut v = [0.0; L];
    for (i, x) in v.iter_mut().enumerate() {
        *x = f(i);
    }
    v
}

/// `L` muscles under the paper's curve set, one per lane, evaluated together: every step is
/// one loop over the lanes with both sides of each choice computed, so the compiler turns it
/// into vector instructions. A lane runs the same operations as a single muscle, so the
/// results are bit for bit those of [`evaluate_with`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PaperLanes<const L: usize> {
    max_isometric_force: [f64; L],
    thickness: [f64; L],
    min_fiber_length: [f64; L],
    inv_optimal_fiber_length: [f64; L],
    tendon_slack_length: [f64; L],
    inv_tendon_slack_length: [f64; L],
    velocity_scale: [f64; L],
    tendon_rate: [f64; L],
    tendon_scale: [f64; L],
    passive_rate: [f64; L],
    passive_scale: [f64; L],
    velocity: VelocityInverse,
}

impl<const L: usize> PaperLanes<L> {
    /// Lanes of `muscles` (all prepared with the same curves).
    pub fn new(muscles: [&MuscleConstants; L]) -> Self {
        Self {
            max_isometric_force: muscles.map(|k| k.mtu.max_isometric_force),
            thickness: muscles.map(|k| k.mtu.thickness),
            min_fiber_length: muscles.map(|k| k.mtu.min_fiber_length),
            inv_optimal_fiber_length: muscles.map(|k| k.mtu.inv_optimal_fiber_length),
            tendon_slack_length: muscles.map(|k| k.mtu.tendon_slack_length),
            inv_tendon_slack_length: muscles.map(|k| k.mtu.inv_tendon_slack_length),
            velocity_scale: muscles.map(|k| k.mtu.velocity_scale),
            tendon_rate: muscles.map(|k| k.tendon.rate),
            tendon_scale: muscles.map(|k| k.tendon.scale),
            passive_rate: muscles.map(|k| k.passive.rate),
            passive_scale: muscles.map(|k| k.passive.scale),
            velocity: muscles[0].velocity,
        }
    }

    /// [`evaluate`] of every lane.
    #[inline(always)]
    pub fn evaluate(
        &self,
        c: &MuscleCurves,
        mtu_length: [f64; L],
        fiber_length: [f64; L],
        activation: [f64; L],
    ) -> [MuscleState; L] {
        let k = self.kernel(c, mtu_length, fiber_length, activation);
        let f_v = self.velocity.force_velocity_lanes(k.v_norm);
        let mut out = [MuscleState::default(); L];
        for (i, o) in out.iter_mut().enumerate() {
            let f_max = self.max_isometric_force[i];
            *o = MuscleState {
                fiber_length: k.l_ce[i],
                cos_pennation: k.r[i] * k.r[i] * k.inv[i],
                tendon_length: mtu_length[i] - k.r[i],
                tendon_strain: k.strain[i],
                tendon_force: f_max * k.f_t[i],
                active_force: f_max * k.gain[i] * f_v[i],
                passive_force: f_max * (k.f_pe[i] + self.velocity.damping * k.v_norm[i]),
                fiber_velocity: k.fiber_velocity[i],
                normalized_velocity: k.v_norm[i],
                force_length: k.f_l[i],
                force_velocity: f_v[i],
            };
        }
        out
    }

    /// Of [`Self::evaluate`], only what the state derivative and the switches read (each
    /// lane's tendon force and strain, fibre velocity and normalised velocity), bit for bit
    /// the same values, without f_v's division and the unused forces (~9 % of one RHS).
    #[inline(always)]
    pub fn evaluate_rates(
        &self,
        c: &MuscleCurves,
        mtu_length: [f64; L],
        fiber_length: [f64; L],
        activation: [f64; L],
    ) -> MuscleRates<L> {
        let k = self.kernel(c, mtu_length, fiber_length, activation);
        MuscleRates {
            tendon_force: lanes::<L>(|i| self.max_isometric_force[i] * k.f_t[i]),
            fiber_velocity: k.fiber_velocity,
            tendon_strain: k.strain,
            normalized_velocity: k.v_norm,
        }
    }

    /// Of [`Self::evaluate`], only each lane's fibre length (held at its minimum) and tendon
    /// force, bit for bit: what an output row reads (no f_l, passive force or velocity).
    #[inline(always)]
    pub fn evaluate_tendons(
        &self,
        mtu_length: [f64; L],
        fiber_length: [f64; L],
    ) -> ([f64; L], [f64; L]) {
        let (l_ce, r) = self.fiber_geometry(fiber_length);
        let (_, f_t) = self.tendon(mtu_length, r);
        (l_ce, lanes::<L>(|i| self.max_isometric_force[i] * f_t[i]))
    }

    /// The fibre length held at its minimum, and its projection r = l cos θ on the tendon.
    #[inline(always)]
    fn fiber_geometry(&self, fiber_length: [f64; L]) -> ([f64; L], [f64; L]) {
        let (l_min, h) = (&self.min_fiber_length, &self.thickness);
        // Comparison form keeps a NaN state NaN instead of silently holding it.
        let l_ce = lanes::<L>(|i| {
            if fiber_length[i] < l_min[i] {
                l_min[i]
            } else {
                fiber_length[i]
            }
        });
        let r = lanes::<L>(|i| ((l_ce[i] - h[i]) * (l_ce[i] + h[i])).sqrt());
        (l_ce, r)
    }

    /// Tendon strain and normalised tendon force from the MTU length and r.
    #[inline(always)]
    fn tendon(&self, mtu_length: [f64; L], r: [f64; L]) -> ([f64; L], [f64; L]) {
        let strain = lanes::<L>(|i| {
            (mtu_length[i] - r[i] - self.tendon_slack_length[i]) * self.inv_tendon_slack_length[i]
        });
        let t_em1 = expm1_lanes(lanes::<L>(|i| self.tendon_rate[i] * strain[i]));
        // Written so that NaN propagates instead of reading as a slack element.
        let f_t = lanes::<L>(|i| {
            let v = t_em1[i] * self.tendon_scale[i];
            if strain[i] <= 0.0 {
                0.0
            } else {
                v
            }
        });
        (strain, f_t)
    }

    /// The steps both evaluations share: fibre geometry, tendon and passive forces, f_l,
    /// and the fibre velocity from the force equilibrium.
    #[inline(always)]
    fn kernel(
        &self,
        c: &MuscleCurves,
        mtu_length: [f64; L],
        fiber_length: [f64; L],
        activation: [f64; L],
    ) -> Kernel<L> {
        let l_min = &self.min_fiber_length;
        // r = l cos θ; one division gives cos θ = r/l and 1/cos θ = l/r (r ≥ 0.1 l: held).
        let (l_ce, r) = self.fiber_geometry(fiber_length);
        let inv = lanes::<L>(|i| (l_ce[i] * r[i]).recip());
        let (strain, f_t) = self.tendon(mtu_length, r);
        let l_norm = lanes::<L>(|i| l_ce[i] * self.inv_optimal_fiber_length[i]);
        let p_em1 = expm1_lanes(lanes::<L>(|i| self.passive_rate[i] * (l_norm[i] - 1.0)));
        let f_pe = lanes::<L>(|i| {
            let v = p_em1[i] * self.passive_scale[i];
            if l_norm[i] - 1.0 <= 0.0 {
                0.0
            } else {
                v
            }
        });
        let f_l = c.force_length_lanes(l_norm);
        let gain = lanes::<L>(|i| {
            let a = activation[i];
            (if a < 0.0 { 0.0 } else { a }) * f_l[i]
        });
        let target = lanes::<L>(|i| f_t[i] * l_ce[i] * l_ce[i] * inv[i] - f_pe[i]);
        let v_norm = self.velocity.solve_lanes(gain, target);
        let fiber_velocity = lanes::<L>(|i| {
            let held = fiber_length[i] <= l_min[i];
            let v = v_norm[i] * self.velocity_scale[i];
            if held && v < 0.0 {
                0.0
            } else {
                v
            }
        });
        Kernel {
            l_ce,
            r,
            inv,
            strain,
            f_t,
            f_pe,
            f_l,
            gain,
            v_norm,
            fiber_velocity,
        }
    }
}

/// What [`PaperLanes::evaluate_rates`] gives, per lane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MuscleRates<const L: usize> {
    pub tendon_force: [f64; L],
    pub fiber_velocity: [f64; L],
    pub tendon_strain: [f64; L],
    pub normalized_velocity: [f64; L],
}

impl<const L: usize> MuscleRates<L> {
    /// Lane `i` into those fields of `state` (the others are left as they are).
    #[inline(always)]
    pub fn write(&self, i: usize, state: &mut MuscleState) {
        state.tendon_force = self.tendon_force[i];
        state.fiber_velocity = self.fiber_velocity[i];
        state.tendon_strain = self.tendon_strain[i];
        state.normalized_velocity = self.normalized_velocity[i];
    }
}

/// A lane group's intermediate values ([`PaperLanes::kernel`]).
struct Kernel<const L: usize> {
    l_ce: [f64; L],
    r: [f64; L],
    inv: [f64; L],
    strain: [f64; L],
    f_t: [f64; L],
    f_pe: [f64; L],
    f_l: [f64; L],
    gain: [f64; L],
    v_norm: [f64; L],
    fiber_velocity: [f64; L],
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

    /// The root in every lane, with one square root and one division: the branch is picked
    /// first (the one a branching solve would take, so a NaN input gives NaN; no damping gives
    /// NaN), then its numerator and denominator (square roots and divisions are the kernel's
    /// slowest steps).
    #[inline(always)]
    fn solve_lanes<const L: usize>(&self, k: [f64; L], target: [f64; L]) -> [f64; L] {
        let (af, c, alpha, beta) = (self.af, self.damping, self.alpha, self.beta);
        let guard_slope = af / (1.0 + af);
        let mut out = [0.0; L];
        for i in 0..L {
            let (k, target) = (k[i], target[i]);
            let h_at_zero = k - target;
            // Both branches as A w² + B w − E = 0 with E > 0 and w the positive root:
            // shortening (ṽ = −w), k a_f (1+ṽ) + (c ṽ − target)(a_f − ṽ) = 0, i.e.
            // c w² + (a_f (k + c) + target) w − a_f h(0) = 0; lengthening (ṽ = w),
            // k (1+αṽ) + (c ṽ − target)(1+βṽ) = 0, i.e. cβ w² + (k α + c − target β) w + h(0) = 0.
            // Every value is computed before it is picked, so the lanes stay vector code.
            let (lin_short, lin_long) = (af * (k + c) + target, k * alpha + c - target * beta);
            let (const_short, const_long) = (af * h_at_zero, -h_at_zero);
            let quad = if h_at_zero > 0.0 { c } else { c * beta };
            let lin = if h_at_zero > 0.0 { lin_short } else { lin_long };
            let constant = if h_at_zero > 0.0 {
                const_short
            } else {
                const_long
            };
            let root = (lin * lin + 4.0 * quad * constant).sqrt();
            // The form of the root that does not cancel.
            let (num_stable, den_stable) = (2.0 * constant, lin + root);
            let (num_other, den_other) = (root - lin, 2.0 * quad);
            let num = if lin >= 0.0 { num_stable } else { num_other };
            let den = if lin >= 0.0 { den_stable } else { den_other };
            // Root at ṽ ≤ −1 on the linear guard of f_v (when h(−1) ≥ 0).
            let (num_guard, den_guard) = (target - k * guard_slope, k * guard_slope + c);
            let guard_test = if h_at_zero > 0.0 { -c - target } else { -1.0 };
            let num = if guard_test >= 0.0 { num_guard } else { num };
            let den = if guard_test >= 0.0 { den_guard } else { den };
            let w = num / den;
            let short = (-w).clamp(-1.0, 0.0);
            let long = if w < 0.0 { 0.0 } else { w };
            let v = if h_at_zero > 0.0 { short } else { long };
            let v = if guard_test >= 0.0 { w } else { v };
            let v = if h_at_zero == 0.0 { 0.0 } else { v };
            out[i] = if c > 0.0 { v } else { f64::NAN };
        }
        out
    }

    /// f_v(ṽ) in every lane ([`MuscleCurves::force_velocity`], same operations).
    #[inline(always)]
    fn force_velocity_lanes<const L: usize>(&self, v: [f64; L]) -> [f64; L] {
        let (af, alpha, beta) = (self.af, self.alpha, self.beta);
        let slope = af / (1.0 + af);
        let mut out = [0.0; L];
        for i in 0..L {
            let v = v[i];
            // Lengthening (1 + αṽ)/(1 + βṽ) or shortening a_f (1 + ṽ)/(a_f − ṽ): one division.
            let (num, den) = if v > 0.0 {
                (1.0 + alpha * v, 1.0 + beta * v)
            } else {
                (af * (1.0 + v), af - v)
            };
            let ratio = num / den;
            let guard = slope * (1.0 + v);
            out[i] = if v > 0.0 || v >= -1.0 { ratio } else { guard };
        }
        out
    }
}

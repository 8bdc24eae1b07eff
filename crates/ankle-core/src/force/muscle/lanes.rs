//! The paper-law muscle as a lane kernel: `L` muscles side by side, every step one loop over
//! the lanes (both sides of each choice computed), so the compiler emits vector instructions.

use super::super::curves::MuscleCurves;
use super::super::exp::expm1_lanes;
use super::{MtuConstants, MuscleConstants, MuscleState};
use crate::cpu::mul_add;
use crate::simd::lanes;

/// `L` muscles under the paper's curve set, one per lane, evaluated together: every step is
/// one loop over the lanes with both sides of each choice computed, so the compiler turns it
/// into vector instructions. A lane runs the same operations as a single muscle, so the
/// results are bit for bit those of [`evaluate_with`](super::evaluate_with).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PaperLanes<const L: usize> {
    mtu: MtuLanes<L>,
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
            mtu: MtuLanes::new(muscles.map(|k| &k.mtu)),
            tendon_rate: muscles.map(|k| k.tendon.rate),
            tendon_scale: muscles.map(|k| k.tendon.scale),
            passive_rate: muscles.map(|k| k.passive.rate),
            passive_scale: muscles.map(|k| k.passive.scale),
            velocity: muscles[0].velocity,
        }
    }

    /// [`evaluate`](super::evaluate) of every lane.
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
            let f_max = self.mtu.max_isometric_force[i];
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
            tendon_force: lanes::<L>(|i| self.mtu.max_isometric_force[i] * k.f_t[i]),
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
        (
            l_ce,
            lanes::<L>(|i| self.mtu.max_isometric_force[i] * f_t[i]),
        )
    }

    /// The fibre length held at its minimum, and its projection r = l cos θ on the tendon.
    #[inline(always)]
    fn fiber_geometry(&self, fiber_length: [f64; L]) -> ([f64; L], [f64; L]) {
        let h = &self.mtu.thickness;
        let l_ce = self.mtu.held_fiber_length(fiber_length);
        let r = lanes::<L>(|i| ((l_ce[i] - h[i]) * (l_ce[i] + h[i])).sqrt());
        (l_ce, r)
    }

    /// Tendon strain and normalised tendon force from the MTU length and r.
    #[inline(always)]
    fn tendon(&self, mtu_length: [f64; L], r: [f64; L]) -> ([f64; L], [f64; L]) {
        let strain = self.mtu.tendon_strain(mtu_length, r);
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
        let l_min = &self.mtu.min_fiber_length;
        // r = l cos θ; one division gives cos θ = r/l and 1/cos θ = l/r (r ≥ 0.1 l: held).
        let (l_ce, r) = self.fiber_geometry(fiber_length);
        let inv = lanes::<L>(|i| (l_ce[i] * r[i]).recip());
        let (strain, f_t) = self.tendon(mtu_length, r);
        let l_norm = lanes::<L>(|i| l_ce[i] * self.mtu.inv_optimal_fiber_length[i]);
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
            let v = v_norm[i] * self.mtu.velocity_scale[i];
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

/// The geometry both curve sets share ([`MtuConstants`]), one muscle per lane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct MtuLanes<const L: usize> {
    pub max_isometric_force: [f64; L],
    pub thickness: [f64; L],
    pub min_fiber_length: [f64; L],
    pub inv_optimal_fiber_length: [f64; L],
    pub tendon_slack_length: [f64; L],
    pub inv_tendon_slack_length: [f64; L],
    pub velocity_scale: [f64; L],
}

impl<const L: usize> MtuLanes<L> {
    #[inline]
    pub fn new(m: [&MtuConstants; L]) -> Self {
        Self {
            max_isometric_force: m.map(|k| k.max_isometric_force),
            thickness: m.map(|k| k.thickness),
            min_fiber_length: m.map(|k| k.min_fiber_length),
            inv_optimal_fiber_length: m.map(|k| k.inv_optimal_fiber_length),
            tendon_slack_length: m.map(|k| k.tendon_slack_length),
            inv_tendon_slack_length: m.map(|k| k.inv_tendon_slack_length),
            velocity_scale: m.map(|k| k.velocity_scale),
        }
    }

    /// The fibre length held at its minimum (the comparison form keeps a NaN state NaN
    /// instead of silently holding it).
    #[inline(always)]
    pub fn held_fiber_length(&self, fiber_length: [f64; L]) -> [f64; L] {
        let l_min = &self.min_fiber_length;
        lanes::<L>(|i| {
            if fiber_length[i] < l_min[i] {
                l_min[i]
            } else {
                fiber_length[i]
            }
        })
    }

    /// Tendon strain from the MTU length and the fibre's projection on the tendon.
    #[inline(always)]
    pub fn tendon_strain(&self, mtu_length: [f64; L], along: [f64; L]) -> [f64; L] {
        lanes::<L>(|i| {
            (mtu_length[i] - along[i] - self.tendon_slack_length[i])
                * self.inv_tendon_slack_length[i]
        })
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
pub(super) struct VelocityInverse {
    /// a_f of the shortening branch a_f(1+ṽ)/(a_f−ṽ).
    af: f64,
    /// (1+αṽ)/(1+βṽ) of the lengthening branch.
    alpha: f64,
    beta: f64,
    damping: f64,
}

impl VelocityInverse {
    pub(super) fn new(c: &MuscleCurves) -> Self {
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
            let lin_short = mul_add(af, k + c, target);
            let lin_long = mul_add(k, alpha, mul_add(-target, beta, c));
            let (const_short, const_long) = (af * h_at_zero, -h_at_zero);
            let quad = if h_at_zero > 0.0 { c } else { c * beta };
            let lin = if h_at_zero > 0.0 { lin_short } else { lin_long };
            let constant = if h_at_zero > 0.0 {
                const_short
            } else {
                const_long
            };
            let root = mul_add(lin, lin, 4.0 * quad * constant).sqrt();
            // The form of the root that does not cancel.
            let (num_stable, den_stable) = (2.0 * constant, lin + root);
            let (num_other, den_other) = (root - lin, 2.0 * quad);
            let num = if lin >= 0.0 { num_stable } else { num_other };
            let den = if lin >= 0.0 { den_stable } else { den_other };
            // Root at ṽ ≤ −1 on the linear guard of f_v (when h(−1) ≥ 0).
            let (num_guard, den_guard) =
                (mul_add(-k, guard_slope, target), mul_add(k, guard_slope, c));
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

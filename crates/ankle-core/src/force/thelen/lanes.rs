//! The Thelen2003 curve set as a lane kernel: `L` muscles side by side, every step one loop
//! over the lanes with both sides of each choice computed, so the compiler emits vector
//! instructions. A lane runs the operations of the scalar form in the same order, and
//! [`evaluate_with`](super::evaluate_with) is the one-lane kernel, so the two agree bit for bit.

use super::super::exp::exp_lanes;
use super::{ThelenConstants, F_TOE};
use crate::force::muscle::{MtuLanes, MuscleState};
use crate::simd::lanes;

/// `L` Thelen2003 muscles, one per lane, each with its own constants.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ThelenLanes<const L: usize> {
    mtu: MtuLanes<L>,
    toe_strain: [f64; L],
    linear_stiffness: [f64; L],
    toe_scale: [f64; L],
    toe_rate: [f64; L],
    passive_rate: [f64; L],
    passive_scale: [f64; L],
    kshape_active: [f64; L],
    af: [f64; L],
    flen: [f64; L],
    fv_linear_extrap_threshold: [f64; L],
    minimum_activation: [f64; L],
}

impl<const L: usize> ThelenLanes<L> {
    /// Lanes of `muscles`.
    #[inline]
    pub fn new(muscles: [&ThelenConstants; L]) -> Self {
        Self {
            mtu: MtuLanes::new(muscles.map(|k| &k.mtu)),
            toe_strain: muscles.map(|k| k.toe_strain),
            linear_stiffness: muscles.map(|k| k.linear_stiffness),
            toe_scale: muscles.map(|k| k.toe_scale),
            toe_rate: muscles.map(|k| k.toe_rate),
            passive_rate: muscles.map(|k| k.passive_rate),
            passive_scale: muscles.map(|k| k.passive_scale),
            kshape_active: muscles.map(|k| k.params.kshape_active),
            af: muscles.map(|k| k.params.af),
            flen: muscles.map(|k| k.params.flen),
            fv_linear_extrap_threshold: muscles.map(|k| k.params.fv_linear_extrap_threshold),
            minimum_activation: muscles.map(|k| k.params.minimum_activation),
        }
    }

    /// [`evaluate_with`](super::evaluate_with) of every lane.
    #[inline(always)]
    pub fn evaluate(
        &self,
        mtu_length: [f64; L],
        fiber_length: [f64; L],
        activation: [f64; L],
    ) -> [MuscleState; L] {
        let (l_min, h) = (&self.mtu.min_fiber_length, &self.mtu.thickness);
        let l_ce = self.mtu.held_fiber_length(fiber_length);
        let cos = lanes::<L>(|i| {
            let l = l_ce[i];
            let c = ((l - h[i]).max(0.0) * (l + h[i])).sqrt() / l;
            if l <= 0.0 {
                1.0
            } else {
                c
            }
        });
        let along = lanes::<L>(|i| l_ce[i] * cos[i]);
        let strain = self.mtu.tendon_strain(mtu_length, along);
        let toe_exp = exp_lanes(lanes::<L>(|i| self.toe_rate[i] * strain[i]));
        // Linear above the toe, exponential in it, zero when slack (a NaN strain reads slack,
        // as in the scalar form's comparisons).
        let fse = lanes::<L>(|i| {
            let linear = self.linear_stiffness[i] * (strain[i] - self.toe_strain[i]) + F_TOE;
            let toe = self.toe_scale[i] * (toe_exp[i] - 1.0);
            let below = if strain[i] > 0.0 { toe } else { 0.0 };
            if strain[i] > self.toe_strain[i] {
                linear
            } else {
                below
            }
        });
        let l_norm = lanes::<L>(|i| l_ce[i] * self.mtu.inv_optimal_fiber_length[i]);
        let fal = exp_lanes(lanes::<L>(|i| {
            let x = l_norm[i] - 1.0;
            -(x * x) / self.kshape_active[i]
        }));
        let passive_exp = exp_lanes(lanes::<L>(|i| self.passive_rate[i] * (l_norm[i] - 1.0)));
        let fpe = lanes::<L>(|i| {
            let v = (passive_exp[i] - 1.0) * self.passive_scale[i];
            if l_norm[i] > 1.0 {
                v
            } else {
                0.0
            }
        });
        let a = lanes::<L>(|i| activation[i].clamp(self.minimum_activation[i], 1.0));
        let a_fal_fv = lanes::<L>(|i| fse[i] / cos[i] - fpe[i]);
        let fv = lanes::<L>(|i| a_fal_fv[i] / (a[i] * fal[i]));
        let v_norm = self.fiber_velocity(a, fal, a_fal_fv);
        let mut out = [MuscleState::default(); L];
        for (i, o) in out.iter_mut().enumerate() {
            // isFiberStateClamped: the state (not the held length) at or below the minimum
            // and not lengthening.
            let clamped = fiber_length[i] <= l_min[i] && v_norm[i] <= 0.0;
            let (v, f_v) = if clamped {
                (0.0, 1.0)
            } else {
                (v_norm[i], fv[i])
            };
            let f_max = self.mtu.max_isometric_force[i];
            *o = MuscleState {
                fiber_length: l_ce[i],
                cos_pennation: cos[i],
                tendon_length: mtu_length[i] - along[i],
                tendon_strain: strain[i],
                tendon_force: f_max * fse[i],
                active_force: if clamped {
                    0.0
                } else {
                    f_max * a[i] * fal[i] * f_v
                },
                passive_force: f_max * fpe[i],
                fiber_velocity: v * self.mtu.velocity_scale[i],
                normalized_velocity: v,
                force_length: fal[i],
                force_velocity: f_v,
            };
        }
        out
    }

    /// [`normalized_fiber_velocity`](super::normalized_fiber_velocity) in every lane: the
    /// force the curve is read at (the active force, or the end of the extrapolated range it
    /// lies beyond), its branch by selects, then the extrapolation where it applies.
    #[inline(always)]
    fn fiber_velocity(&self, a: [f64; L], fal: [f64; L], a_fal_fv: [f64; L]) -> [f64; L] {
        lanes::<L>(|i| {
            let (af, flen, thr) = (self.af[i], self.flen[i], self.fv_linear_extrap_threshold[i]);
            let afl = a[i] * fal[i];
            let fm = a_fal_fv[i];
            let asy_e = afl * flen;
            let scale = 0.25 + 0.75 * a[i];
            let inside = fm > 0.0 && fm < asy_e * thr;
            let fm0 = if fm <= 0.0 { 0.0 } else { thr * asy_e };
            let f = if inside { fm } else { fm0 };
            let low = f <= afl;
            let b_low = afl + f / af;
            let b_high = (2.0 + 2.0 / af) * (afl * flen - f) / (flen - 1.0);
            let db_low = 1.0 / af;
            let db_high = -(2.0 + 2.0 / af) / (flen - 1.0);
            let b = if low { b_low } else { b_high };
            let db = if low { db_low } else { db_high };
            let v0 = scale * (f - afl) / b;
            let slope = scale / b - scale * (f - afl) / (b * b) * db;
            let extrapolated = v0 + slope * (fm - f);
            if inside {
                v0
            } else {
                extrapolated
            }
        })
    }
}

//! Static equilibrium of a paper-law muscle: the fibre length at which fibre and tendon
//! balance at zero fibre velocity (the initialiser's rest state).

use super::curves::MuscleCurves;
use super::muscle::{MuscleConstants, MuscleParams};
use crate::error::{AnkleError, Result};

/// How far past the tendon's slack length (in optimal fibre lengths) a fibre with nothing to
/// balance starts in [`static_equilibrium_fiber_length`].
pub const SLACK_MARGIN: f64 = 1e-4;

/// Number of scan intervals in [`static_equilibrium_fiber_length`] (resolution of root picking).
const EQUILIBRIUM_SCAN_INTERVALS: usize = 256;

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

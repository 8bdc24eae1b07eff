//! Hill-type muscle-tendon unit (paper eqs. 15-23 as corrected in DESIGN.md): elastic
//! tendon in series with a pennated fibre (active, passive and damping elements), fibre
//! length as state, the fibre velocity found from the force equilibrium.

use serde::{Deserialize, Serialize};

use super::curves::{ExpCurve, MuscleCurves};
use crate::error::{AnkleError, Result};

mod lanes;

pub use super::equilibrium::{static_equilibrium_fiber_length, SLACK_MARGIN};
pub(crate) use lanes::MtuLanes;
use lanes::VelocityInverse;
pub use lanes::{MuscleRates, PaperLanes};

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

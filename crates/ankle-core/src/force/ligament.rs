//! Ligament law (paper eqs. 8-14, Funk et al. 2000): exponential elastic branch in parallel
//! with one Maxwell branch, tension only, capped.

use serde::{Deserialize, Serialize};

use super::exp::expm1;
use crate::cpu::mul_add;
use crate::error::{AnkleError, Result};

/// Strain at which the quasi-linear model is linearised to get the Maxwell spring k1.
pub const MAXWELL_LINEARISATION_STRAIN: f64 = 0.1;

/// Default force cap of a ligament (N), as in the paper.
pub const DEFAULT_LIGAMENT_MAX_FORCE: f64 = 700.0;

fn default_max_force() -> f64 {
    DEFAULT_LIGAMENT_MAX_FORCE
}

/// Parameters of one ligament.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LigamentParams {
    /// L0 (m) > 0: length at which the ligament becomes taut.
    pub resting_length: f64,
    /// A (N) ≥ 0 of Fe = A (exp(B ε) − 1).
    pub elastic_a: f64,
    /// B (−) > 0 of Fe = A (exp(B ε) − 1).
    pub elastic_b: f64,
    /// g1 of G(t) = g∞ + g1 e^(−t/τ1), 0 ≤ g1 < 1.
    pub relaxation_g1: f64,
    /// τ1 (s) > 0 of G(t).
    pub relaxation_tau1: f64,
    /// Force cap (N) > 0; defaults to 700 N when absent from a model file.
    #[serde(default = "default_max_force")]
    pub max_force: f64,
}

impl LigamentParams {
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
        let p = self;
        check(
            "resting_length",
            p.resting_length,
            p.resting_length > 0.0,
            "a finite length > 0 m",
        )?;
        check(
            "elastic_a",
            p.elastic_a,
            p.elastic_a >= 0.0,
            "a finite force >= 0 N",
        )?;
        check(
            "elastic_b",
            p.elastic_b,
            p.elastic_b > 0.0,
            "finite and > 0",
        )?;
        check(
            "relaxation_g1",
            p.relaxation_g1,
            (0.0..1.0).contains(&p.relaxation_g1),
            "in [0, 1)",
        )?;
        check(
            "relaxation_tau1",
            p.relaxation_tau1,
            p.relaxation_tau1 > 0.0,
            "a finite time > 0 s",
        )?;
        check(
            "max_force",
            p.max_force,
            p.max_force > 0.0,
            "a finite force > 0 N",
        )?;
        Ok(())
    }

    /// Maxwell spring k1 = g1 · dFe/dx0 at 10 % strain = g1 · A B / L0 · e^{0.1 B} (N/m).
    pub fn maxwell_stiffness(&self) -> f64 {
        self.relaxation_g1 * self.elastic_a * self.elastic_b / self.resting_length
            * (self.elastic_b * MAXWELL_LINEARISATION_STRAIN).exp()
    }

    /// Strain ε = (l − L0)/L0.
    pub fn strain(&self, length: f64) -> f64 {
        (length - self.resting_length) / self.resting_length
    }

    /// Elastic force Fe = A (exp(B ε) − 1) for ε > 0, 0 when slack.
    pub fn elastic_force(&self, length: f64) -> f64 {
        self.elastic_force_d(length).0
    }

    /// Elastic force and its derivative with respect to length (N, N/m).
    pub fn elastic_force_d(&self, length: f64) -> (f64, f64) {
        let eps = self.strain(length);
        // Written so that a NaN length gives NaN, not a slack ligament.
        if eps <= 0.0 {
            return (0.0, 0.0);
        }
        let be = self.elastic_b * eps;
        (
            self.elastic_a * expm1(be),
            self.elastic_a * self.elastic_b / self.resting_length * be.exp(),
        )
    }

    /// Total tension clamp(Fe + k1 x1, 0, max_force): a ligament never pushes.
    pub fn force(&self, length: f64, branch_stretch: f64) -> f64 {
        PreparedLigament::new(self).force(length, branch_stretch)
    }

    /// Rate of the Maxwell spring stretch: ẋ1 = l̇ − x1/τ1.
    pub fn branch_rate(&self, lengthening_speed: f64, branch_stretch: f64) -> f64 {
        lengthening_speed - branch_stretch / self.relaxation_tau1
    }
}

/// One ligament's law with its constants computed once per simulation (k1 has an `exp`; the
/// reciprocals save two divisions per evaluation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PreparedLigament {
    resting_length: f64,
    inv_resting_length: f64,
    elastic_a: f64,
    elastic_b: f64,
    maxwell_stiffness: f64,
    inv_relaxation_tau1: f64,
    max_force: f64,
}

impl PreparedLigament {
    pub fn new(p: &LigamentParams) -> Self {
        Self {
            resting_length: p.resting_length,
            inv_resting_length: p.resting_length.recip(),
            elastic_a: p.elastic_a,
            elastic_b: p.elastic_b,
            maxwell_stiffness: p.maxwell_stiffness(),
            inv_relaxation_tau1: p.relaxation_tau1.recip(),
            max_force: p.max_force,
        }
    }

    pub fn maxwell_stiffness(&self) -> f64 {
        self.maxwell_stiffness
    }

    /// Strain ε = (l − L0)/L0.
    #[inline]
    pub fn strain(&self, length: f64) -> f64 {
        (length - self.resting_length) * self.inv_resting_length
    }

    /// Fe + k1 x1 before the clamp (N).
    #[inline]
    pub fn unclamped_tension(&self, length: f64, branch_stretch: f64) -> f64 {
        let eps = self.strain(length);
        // Written so that a NaN length gives NaN, not a slack ligament.
        let elastic = if eps <= 0.0 {
            0.0
        } else {
            self.elastic_a * expm1(self.elastic_b * eps)
        };
        mul_add(self.maxwell_stiffness, branch_stretch, elastic)
    }

    /// [`LigamentParams::force`].
    #[inline]
    pub fn force(&self, length: f64, branch_stretch: f64) -> f64 {
        let f = self.unclamped_tension(length, branch_stretch);
        // Not `clamp`: an unvalidated cap must not panic, and NaN must stay NaN.
        if f < 0.0 {
            0.0
        } else if f > self.max_force {
            self.max_force
        } else {
            f
        }
    }

    /// [`LigamentParams::branch_rate`].
    #[inline]
    pub fn branch_rate(&self, lengthening_speed: f64, branch_stretch: f64) -> f64 {
        mul_add(-branch_stretch, self.inv_relaxation_tau1, lengthening_speed)
    }

    pub fn max_force(&self) -> f64 {
        self.max_force
    }

    /// ∂ẋ1/∂x1 = −1/τ1.
    pub fn branch_rate_d_stretch(&self) -> f64 {
        -self.inv_relaxation_tau1
    }
}

//! Force laws: spline, muscle curves, ligament and muscle-tendon unit.

use ankle_core::force::*;
use ankle_core::simd::Simd;
use ankle_core::AnkleError;
use proptest::prelude::*;

mod curves;
mod ligament;
mod muscle;
mod spline;

/// gait2392 tibialis anterior.
fn tibialis_anterior() -> MuscleParams {
    MuscleParams {
        max_isometric_force: 905.0,
        optimal_fiber_length: 0.098,
        tendon_slack_length: 0.223,
        pennation_at_optimal: 5f64.to_radians(),
        max_contraction_velocity: 10.0,
        activation_time_constant: 0.01,
        deactivation_time_constant: 0.04,
        tendon_strain_at_max_force: 0.033,
        passive_strain_at_max_force: 0.6,
        passive_shape: 4.0,
    }
}

/// gait2392 soleus.
fn soleus() -> MuscleParams {
    MuscleParams {
        max_isometric_force: 3549.0,
        optimal_fiber_length: 0.05,
        tendon_slack_length: 0.25,
        pennation_at_optimal: 25f64.to_radians(),
        ..tibialis_anterior()
    }
}

fn ligament() -> LigamentParams {
    LigamentParams {
        resting_length: 0.02,
        elastic_a: 5.0,
        elastic_b: 30.0,
        relaxation_g1: 0.4,
        relaxation_tau1: 0.5,
        max_force: 700.0,
    }
}

/// Equilibrium residual g(ṽ) (normalised by Fmax), recomputed from the curves.
fn equilibrium_residual(
    p: &MuscleParams,
    c: &MuscleCurves,
    s: &MuscleState,
    activation: f64,
) -> f64 {
    let l_norm = s.fiber_length / p.optimal_fiber_length;
    let v = s.normalized_velocity;
    let f_t = c.tendon_force_strain(s.tendon_strain, p.tendon_strain_at_max_force);
    activation * c.force_length(l_norm) * c.force_velocity(v)
        + c.passive_force_length(l_norm, p.passive_shape, p.passive_strain_at_max_force)
        + c.passive_damping * v
        - f_t / s.cos_pennation
}

fn model_error_path(e: AnkleError) -> String {
    match e {
        AnkleError::Model { path, .. } => path,
        other => panic!("expected a model error, got {other:?}"),
    }
}

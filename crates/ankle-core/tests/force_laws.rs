//! Force laws: spline, muscle curves, ligament and muscle-tendon unit.

use ankle_core::force::*;
use ankle_core::simd::Simd;
use ankle_core::AnkleError;
use proptest::prelude::*;

// ---------------------------------------------------------------- fixtures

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

// ---------------------------------------------------------------- spline

#[test]
fn spline_three_point_natural_matches_hand_computation() {
    // x = 0, 1, 2; y = 0, 1, 0 ⇒ M1 = −3, S(x) = 1.5x − 0.5x³ on [0, 1].
    let s = NaturalCubicSpline::new(vec![0.0, 1.0, 2.0], vec![0.0, 1.0, 0.0]).unwrap();
    assert_eq!(s.second_derivatives(), &[0.0, -3.0, 0.0]);
    for x in [0.0, 0.25, 0.5, 0.75, 1.0] {
        let (v, d) = s.eval_d(x);
        assert!((v - (1.5 * x - 0.5 * x * x * x)).abs() < 1e-15, "S({x})");
        assert!((d - (1.5 - 1.5 * x * x)).abs() < 1e-14, "S'({x})");
        // Symmetric about x = 1.
        assert!((s.eval(2.0 - x) - v).abs() < 1e-15);
    }
    // Linear extrapolation with the end slopes ±1.5.
    assert!((s.eval(-1.0) + 1.5).abs() < 1e-15);
    assert!((s.eval(3.0) + 1.5).abs() < 1e-15);
    assert_eq!(s.eval_d(-7.0).1, 1.5);
    assert_eq!(s.eval_d(9.0).1, -1.5);
}

#[test]
fn spline_of_a_quadratic_has_zero_end_curvature() {
    let x: Vec<f64> = (0..9)
        .map(|i| 0.3 * i as f64 + 0.05 * (i * i) as f64)
        .collect();
    let y: Vec<f64> = x.iter().map(|v| v * v - 2.0 * v + 0.5).collect();
    let s = NaturalCubicSpline::new(x.clone(), y.clone()).unwrap();
    let m = s.second_derivatives();
    assert_eq!(m[0], 0.0);
    assert_eq!(m[m.len() - 1], 0.0);
    // Second derivative by finite differences just inside the ends tends to 0.
    let h = 1e-4;
    for x0 in [x[0] + 2.0 * h, x[8] - 2.0 * h] {
        let d2 = (s.eval(x0 + h) - 2.0 * s.eval(x0) + s.eval(x0 - h)) / (h * h);
        // S'' is linear on the end interval, so at 2h from the end it is 2h·M'.
        assert!(d2.abs() < 1e-2, "S''({x0}) = {d2}");
    }
    // Interior curvature approaches the quadratic's 2.
    assert!((m[4] - 2.0).abs() < 0.2, "{m:?}");
}

#[test]
fn spline_reproduces_linear_data_exactly() {
    let x = vec![-1.0, 0.0, 0.5, 3.0, 4.0];
    let y: Vec<f64> = x.iter().map(|v| 2.0 * v - 1.0).collect();
    let s = NaturalCubicSpline::new(x, y).unwrap();
    for t in [-5.0, -0.3, 0.2, 1.7, 3.9, 10.0] {
        let (v, d) = s.eval_d(t);
        assert!((v - (2.0 * t - 1.0)).abs() < 1e-13);
        assert!((d - 2.0).abs() < 1e-13);
    }
}

proptest! {
    /// The value-only path (Horner on stored interval cubics) is the same spline as eval_d.
    #[test]
    fn spline_value_path_equals_value_and_slope_path(x in -0.5f64..2.5) {
        let c = ankle_core::force::MuscleCurves::default();
        let s = &c.force_length;
        let (v, _) = s.eval_d(x);
        prop_assert!((s.eval(x) - v).abs() < 1e-14, "{} vs {}", s.eval(x), v);
    }
}

#[test]
fn spline_two_knots_is_a_line() {
    let s = NaturalCubicSpline::new(vec![1.0, 3.0], vec![2.0, 6.0]).unwrap();
    assert_eq!(s.eval(2.0), 4.0);
    assert_eq!(s.eval_d(0.0), (0.0, 2.0));
    assert_eq!(s.eval_d(5.0), (10.0, 2.0));
}

#[test]
fn spline_rejects_bad_knots() {
    let bad = [
        (vec![0.0], vec![1.0], "spline.x"),
        (vec![], vec![], "spline.x"),
        (vec![0.0, 2.0, 1.0], vec![0.0; 3], "spline.x[2]"),
        (vec![0.0, 1.0, 1.0], vec![0.0; 3], "spline.x[2]"),
        (vec![0.0, f64::NAN, 2.0], vec![0.0; 3], "spline.x[1]"),
        (vec![0.0, 1.0, f64::INFINITY], vec![0.0; 3], "spline.x[2]"),
        (vec![0.0, 1.0], vec![0.0, f64::NAN], "spline.y[1]"),
        (vec![0.0, 1.0, 2.0], vec![0.0; 2], "spline"),
    ];
    for (x, y, path) in bad {
        let e = NaturalCubicSpline::new(x.clone(), y).unwrap_err();
        assert_eq!(model_error_path(e.clone()), path, "x = {x:?}: {e}");
        assert!(!e.to_string().is_empty());
    }
}

#[test]
fn spline_serde_round_trip() {
    let s = NaturalCubicSpline::new(vec![0.0, 1.0, 2.5], vec![1.0, -1.0, 0.5]).unwrap();
    let json = serde_json::to_string(&s).unwrap();
    assert_eq!(json, r#"{"x":[0.0,1.0,2.5],"y":[1.0,-1.0,0.5]}"#);
    let back: NaturalCubicSpline = serde_json::from_str(&json).unwrap();
    assert_eq!(back, s);
    // Deserialising validates the knots.
    let e =
        serde_json::from_str::<NaturalCubicSpline>(r#"{"x":[0.0,0.0],"y":[1.0,2.0]}"#).unwrap_err();
    assert!(e.to_string().contains("strictly increasing"), "{e}");
}

fn knots_strategy() -> impl Strategy<Value = (Vec<f64>, Vec<f64>)> {
    (2usize..12).prop_flat_map(|n| {
        (
            prop::collection::vec(0.01f64..2.0, n),
            prop::collection::vec(-5.0f64..5.0, n),
            -3.0f64..3.0,
        )
            .prop_map(|(gaps, y, x0)| {
                let mut x = Vec::with_capacity(gaps.len());
                let mut acc = x0;
                for g in gaps {
                    x.push(acc);
                    acc += g;
                }
                (x, y)
            })
    })
}

proptest! {
    #[test]
    fn spline_passes_through_knots_and_is_c1((x, y) in knots_strategy()) {
        let s = NaturalCubicSpline::new(x.clone(), y.clone()).unwrap();
        let scale = 1.0 + y.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for (xi, yi) in x.iter().zip(&y) {
            prop_assert!((s.eval(*xi) - yi).abs() <= 1e-12 * scale);
            // One-sided derivatives at the knot (and at the ends, into the extrapolation).
            // Small enough that the curvature term M·2δ stays far below the tolerance.
            let d = 1e-12;
            let (vl, sl) = s.eval_d(xi - d);
            let (vr, sr) = s.eval_d(xi + d);
            prop_assert!((sl - sr).abs() <= 1e-6 * scale, "slope jump {} at {}", sl - sr, xi);
            prop_assert!((vl - yi).abs() <= 1e-7 * scale && (vr - yi).abs() <= 1e-7 * scale);
        }
        // Derivative agrees with a central difference everywhere, including outside.
        for t in [x[0] - 1.0, 0.5 * (x[0] + x[1]), x[x.len() - 1] + 1.0] {
            let h = 1e-6;
            let fd = (s.eval(t + h) - s.eval(t - h)) / (2.0 * h);
            prop_assert!((fd - s.eval_d(t).1).abs() <= 1e-5 * scale * scale);
        }
    }
}

fn many_knots_strategy() -> impl Strategy<Value = (Vec<f64>, Vec<f64>)> {
    (2usize..40).prop_flat_map(|n| {
        (
            prop::collection::vec(0.01f64..2.0, n),
            prop::collection::vec(-5.0f64..5.0, n),
        )
            .prop_map(|(gaps, y)| {
                let x = gaps.iter().scan(-10.0, |acc, g| {
                    *acc += g;
                    Some(*acc)
                });
                (x.collect(), y)
            })
    })
}

proptest! {
    /// The lane evaluation (a fixed-size padded knot count up to 16 knots, the plain count
    /// beyond) gives `eval`'s bits at random points, at the knots themselves, outside the
    /// range, at ±∞ and NaN.
    #[test]
    fn spline_lanes_match_eval_bit_for_bit(
        (x, y) in many_knots_strategy(),
        at in prop::array::uniform4(-15.0f64..70.0),
        knot in 0usize..40,
    ) {
        let s = NaturalCubicSpline::new(x.clone(), y).unwrap();
        let on_knot = x[knot % x.len()];
        for probe in [at, [on_knot, f64::INFINITY, f64::NEG_INFINITY, f64::NAN]] {
            let lanes = s.eval_lanes(probe);
            for i in 0..4 {
                let want = s.eval(probe[i]);
                prop_assert!(
                    lanes[i].to_bits() == want.to_bits() || (lanes[i].is_nan() && want.is_nan()),
                    "{} knots, x = {}: {} vs {}", x.len(), probe[i], lanes[i], want
                );
            }
        }
    }
}

// ---------------------------------------------------------------- force-velocity

#[test]
fn force_velocity_coefficients_and_landmarks() {
    let c = MuscleCurves::default();
    assert_eq!(c.fv_beta(), 6.25);
    assert_eq!(c.fv_alpha(), 11.25);
    assert_eq!(c.force_velocity(0.0), 1.0);
    assert_eq!(c.force_velocity(-1.0), 0.0);
    // OpenSim Delp1990 data points (literature.md §4.2).
    assert!((c.force_velocity(-0.5) - 1.0 / 6.0).abs() < 1e-15);
    assert!((c.force_velocity(-0.1) - 0.642857).abs() < 1e-6);
    assert!((c.force_velocity(1e9) - 1.8).abs() < 1e-8);
    assert!(c.force_velocity(50.0) < 1.8);
    // Below −1: linear extrapolation with the slope at −1, a_f/(1 + a_f) = 0.2.
    assert!((c.force_velocity(-2.0) + 0.2).abs() < 1e-15);
    assert_eq!(c.force_velocity_d(-3.0).1, 0.2);
}

#[test]
fn force_velocity_is_c1_at_zero_and_minus_one() {
    let c = MuscleCurves::default();
    for v0 in [0.0, -1.0] {
        let h = 1e-7;
        let f0 = c.force_velocity(v0);
        let left = (f0 - c.force_velocity(v0 - h)) / h;
        let right = (c.force_velocity(v0 + h) - f0) / h;
        assert!(
            (left - right).abs() < 1e-5,
            "slopes {left} vs {right} at {v0}"
        );
        assert!((c.force_velocity(v0 + 1e-12) - f0).abs() < 1e-10);
        assert!((c.force_velocity(v0 - 1e-12) - f0).abs() < 1e-10);
        let (_, dl) = c.force_velocity_d(v0 - 1e-15);
        let (_, dr) = c.force_velocity_d(v0 + 1e-15);
        assert!(
            (dl - dr).abs() < 1e-6,
            "analytic slopes {dl} vs {dr} at {v0}"
        );
    }
    assert_eq!(c.force_velocity_d(0.0).1, 5.0);
}

proptest! {
    #[test]
    fn force_velocity_strictly_increasing(v in -3.0f64..50.0, dv in 1e-6f64..5.0) {
        let c = MuscleCurves::default();
        prop_assert!(c.force_velocity(v + dv) > c.force_velocity(v));
        let (f, df) = c.force_velocity_d(v);
        prop_assert!(df > 0.0);
        prop_assert!(f < 1.8);
        let h = 1e-6;
        let fd = (c.force_velocity(v + h) - c.force_velocity(v - h)) / (2.0 * h);
        prop_assert!((fd - df).abs() < 1e-4 * (1.0 + df));
    }
}

// ---------------------------------------------------------------- force-length, passive, tendon

#[test]
fn force_length_default_curve() {
    let c = MuscleCurves::default();
    assert!(FORCE_LENGTH_SOURCE.contains("Delp1990"));
    let (mut best, mut at) = (0.0, 0.0);
    for i in 0..=30000 {
        let x = -1.0 + i as f64 * 1e-4;
        let f = c.force_length(x);
        assert!(f >= 0.0, "f_l({x}) = {f}");
        if f > best {
            (best, at) = (f, x);
        }
    }
    assert!((best - 1.0).abs() < 0.02, "max f_l = {best}");
    assert!((at - 1.0).abs() < 0.05, "argmax f_l = {at}");
    assert!((c.force_length(1.045) - 0.993333).abs() < 1e-12);
    for x in [-10.0, 0.0, 0.3, 0.40, 1.621, 1.63, 2.0, 5.0, 100.0] {
        assert!(c.force_length(x) < 1e-3, "f_l({x}) = {}", c.force_length(x));
    }
    assert!(c.force_length(0.41) < 2e-3);
    assert!(c.force_length(1.62) < 1e-3);
    // Derivative agrees with finite differences on the physiological range.
    for x in [0.6, 0.9, 1.0, 1.3] {
        let h = 1e-6;
        let fd = (c.force_length(x + h) - c.force_length(x - h)) / (2.0 * h);
        assert!((fd - c.force_length_d(x).1).abs() < 1e-6);
    }
}

#[test]
fn tendon_and_passive_curves() {
    let c = MuscleCurves::default();
    let e0 = 0.033;
    assert_eq!(c.tendon_force_strain(0.0, e0), 0.0);
    assert_eq!(c.tendon_force_strain(-0.01, e0), 0.0);
    assert_eq!(c.tendon_force_strain_d(-0.01, e0), (0.0, 0.0));
    assert!((c.tendon_force_strain(e0, e0) - 1.0).abs() < 1e-15);
    let mut last = 0.0;
    for i in 1..200 {
        let eps = i as f64 * 5e-4;
        let (f, df) = c.tendon_force_strain_d(eps, e0);
        assert!(f > last && df > 0.0);
        let h = 1e-8;
        let fd =
            (c.tendon_force_strain(eps + h, e0) - c.tendon_force_strain(eps - h, e0)) / (2.0 * h);
        assert!((fd - df).abs() < 1e-5 * df);
        last = f;
    }
    // Passive: zero up to l̃ = 1, one at l̃ = 1 + ε0M.
    for l in [0.0, 0.5, 0.99, 1.0] {
        assert_eq!(c.passive_force_length(l, 4.0, 0.6), 0.0);
    }
    assert!((c.passive_force_length(1.6, 4.0, 0.6) - 1.0).abs() < 1e-14);
    assert!(c.passive_force_length(1.3, 4.0, 0.6) > 0.0);
    let (_, d) = c.passive_force_length_d(1.3, 4.0, 0.6);
    let h = 1e-7;
    let fd = (c.passive_force_length(1.3 + h, 4.0, 0.6)
        - c.passive_force_length(1.3 - h, 4.0, 0.6))
        / (2.0 * h);
    assert!((fd - d).abs() < 1e-6);
}

#[test]
fn curves_validate_and_round_trip() {
    let c = MuscleCurves::default();
    c.validate("curves").unwrap();
    let json = serde_json::to_string(&c).unwrap();
    assert_eq!(serde_json::from_str::<MuscleCurves>(&json).unwrap(), c);
    let bad = MuscleCurves {
        passive_damping: 0.0,
        ..MuscleCurves::default()
    };
    assert_eq!(
        model_error_path(bad.validate("curves").unwrap_err()),
        "curves.passive_damping"
    );
    let bad = MuscleCurves {
        fv_eccentric_max: 1.0,
        ..MuscleCurves::default()
    };
    assert_eq!(
        model_error_path(bad.validate("c").unwrap_err()),
        "c.fv_eccentric_max"
    );
}

// ---------------------------------------------------------------- ligament

proptest! {
    #[test]
    fn ligament_never_pushes_nor_exceeds_cap(
        stretch in 0.0f64..100.0,
        branch in -1e3f64..1e3,
        a in 0.0f64..1e3,
        b in 0.1f64..200.0,
    ) {
        let p = LigamentParams { elastic_a: a, elastic_b: b, ..ligament() };
        let l = stretch * p.resting_length;
        let f = p.force(l, branch);
        prop_assert!((0.0..=p.max_force).contains(&f), "F = {}", f);
        prop_assert!(p.elastic_force(l) >= 0.0);
    }
}

#[test]
fn ligament_elastic_branch() {
    let p = ligament();
    assert_eq!(p.elastic_force(0.01), 0.0);
    assert_eq!(p.elastic_force(p.resting_length), 0.0);
    assert_eq!(p.elastic_force_d(0.019), (0.0, 0.0));
    assert_eq!(p.force(0.015, 0.0), 0.0);
    assert!((p.strain(0.022) - 0.1).abs() < 1e-14);
    let l = 1.1 * p.resting_length;
    assert!((p.elastic_force(l) - 5.0 * (3.0f64.exp() - 1.0)).abs() < 1e-12);
    let h = 1e-9;
    let fd = (p.elastic_force(l + h) - p.elastic_force(l - h)) / (2.0 * h);
    assert!((fd - p.elastic_force_d(l).1).abs() < 1e-6 * fd);
    // k1 = g1 · dFe/dx0 at 10 % strain.
    assert!((p.maxwell_stiffness() - p.relaxation_g1 * fd).abs() < 1e-6 * fd);
    // Infinite elastic force is still capped.
    assert_eq!(p.force(1e3, 0.0), p.max_force);
}

#[test]
fn ligament_relaxes_with_tau1_after_a_length_step() {
    let p = ligament();
    let l = 1.1 * p.resting_length;
    let fe = p.elastic_force(l);
    // Length jumps from L0 to 1.1 L0 at t = 0: the Maxwell spring takes the whole step.
    let mut x1 = 0.1 * p.resting_length;
    let f0 = p.force(l, x1);
    assert!(f0 < p.max_force, "fixture must stay below the cap");
    assert!((f0 - fe - p.maxwell_stiffness() * x1).abs() < 1e-9);
    let steps = 200_000;
    let dt = p.relaxation_tau1 / steps as f64;
    for _ in 0..steps {
        // Length held: l̇ = 0.
        x1 += dt * p.branch_rate(0.0, x1);
    }
    let f_tau = p.force(l, x1);
    let expected = fe + (-1.0f64).exp() * (f0 - fe);
    assert!(
        (f_tau - expected).abs() < 1e-4 * (f0 - fe),
        "F(τ1) = {f_tau}, expected {expected}"
    );
    // Stretching at constant speed: ẋ1 = l̇ at x1 = 0.
    assert_eq!(p.branch_rate(0.3, 0.0), 0.3);
}

#[test]
fn ligament_validate_names_fields() {
    ligament().validate("ligaments[0]").unwrap();
    let cases: Vec<(LigamentParams, &str)> = vec![
        (
            LigamentParams {
                resting_length: -0.01,
                ..ligament()
            },
            "resting_length",
        ),
        (
            LigamentParams {
                resting_length: f64::NAN,
                ..ligament()
            },
            "resting_length",
        ),
        (
            LigamentParams {
                elastic_a: -1.0,
                ..ligament()
            },
            "elastic_a",
        ),
        (
            LigamentParams {
                elastic_b: f64::INFINITY,
                ..ligament()
            },
            "elastic_b",
        ),
        (
            LigamentParams {
                relaxation_g1: 1.0,
                ..ligament()
            },
            "relaxation_g1",
        ),
        (
            LigamentParams {
                relaxation_tau1: 0.0,
                ..ligament()
            },
            "relaxation_tau1",
        ),
        (
            LigamentParams {
                max_force: f64::NAN,
                ..ligament()
            },
            "max_force",
        ),
    ];
    for (p, field) in cases {
        let e = p.validate("ligaments[3]").unwrap_err();
        assert!(
            e.to_string().contains(&format!("ligaments[3].{field}")),
            "{e}"
        );
        assert_eq!(model_error_path(e), format!("ligaments[3].{field}"));
    }
}

#[test]
fn ligament_serde_defaults_the_cap() {
    let json = r#"{"resting_length":0.02,"elastic_a":5.0,"elastic_b":30.0,
                   "relaxation_g1":0.4,"relaxation_tau1":0.5}"#;
    let p: LigamentParams = serde_json::from_str(json).unwrap();
    assert_eq!(p.max_force, DEFAULT_LIGAMENT_MAX_FORCE);
    assert_eq!(p, ligament());
}

// ---------------------------------------------------------------- muscle

#[test]
fn muscle_params_geometry_and_validation() {
    let ta = tibialis_anterior();
    let so = soleus();
    ta.validate("muscles[0]").unwrap();
    so.validate("muscles[1]").unwrap();
    assert!((so.fiber_thickness() - 0.05 * 25f64.to_radians().sin()).abs() < 1e-16);
    // Held where pennation reaches acos(0.1).
    let l_min = so.min_fiber_length();
    assert!((so.fiber_thickness() / l_min - 0.99f64.sqrt()).abs() < 1e-14);
    let flat = MuscleParams {
        pennation_at_optimal: 0.0,
        ..ta.clone()
    };
    assert_eq!(flat.min_fiber_length(), 0.01 * 0.098);
    for (p, field) in [
        (
            MuscleParams {
                pennation_at_optimal: std::f64::consts::FRAC_PI_2,
                ..ta.clone()
            },
            "pennation_at_optimal",
        ),
        (
            MuscleParams {
                max_isometric_force: f64::NAN,
                ..ta.clone()
            },
            "max_isometric_force",
        ),
        (
            MuscleParams {
                optimal_fiber_length: -0.1,
                ..ta.clone()
            },
            "optimal_fiber_length",
        ),
        (
            MuscleParams {
                deactivation_time_constant: 0.0,
                ..ta.clone()
            },
            "deactivation_time_constant",
        ),
    ] {
        assert_eq!(
            model_error_path(p.validate("muscles[9]").unwrap_err()),
            format!("muscles[9].{field}")
        );
    }
    let json = serde_json::to_string(&so).unwrap();
    assert_eq!(serde_json::from_str::<MuscleParams>(&json).unwrap(), so);
}

#[test]
fn equilibrium_residual_over_a_grid() {
    let c = MuscleCurves::default();
    let mut count = 0;
    for p in [tibialis_anterior(), soleus()] {
        for &a in &[0.0, 1e-6, 0.01, 0.5, 1.0] {
            for i in 0..=30 {
                let l_ce = (0.3 + 1.5 * i as f64 / 30.0) * p.optimal_fiber_length;
                for j in 0..=20 {
                    let strain = -0.02 + 0.1 * j as f64 / 20.0;
                    let l_held = l_ce.max(p.min_fiber_length());
                    let cos = (1.0 - (p.fiber_thickness() / l_held).powi(2)).sqrt();
                    let l_mt = p.tendon_slack_length * (1.0 + strain) + l_held * cos;
                    let s = evaluate(&p, &c, l_mt, l_ce, a);
                    let g = equilibrium_residual(&p, &c, &s, a);
                    assert!(
                        g.abs() <= 1e-12,
                        "residual {g:e} (a = {a}, l_ce = {l_ce}, strain = {strain}, ṽ = {})",
                        s.normalized_velocity
                    );
                    assert!((s.tendon_strain - strain).abs() < 1e-12);
                    // Force balance in newtons, relative to Fmax.
                    let balance =
                        s.tendon_force - (s.active_force + s.passive_force) * s.cos_pennation;
                    assert!(
                        balance.abs() <= 1e-12 * p.max_isometric_force,
                        "{balance:e} N"
                    );
                    assert!(s.fiber_velocity.is_finite());
                    count += 1;
                }
            }
        }
    }
    assert_eq!(count, 2 * 5 * 31 * 21);
}

#[test]
fn equilibrium_without_active_force_is_linear() {
    let c = MuscleCurves::default();
    let p = tibialis_anterior();
    // l̃ = 0.35: f_l = 0, so a = 1 behaves like a = 0.
    let l_ce = 0.35 * p.optimal_fiber_length;
    let cos = (1.0 - (p.fiber_thickness() / l_ce).powi(2)).sqrt();
    for a in [0.0, 1.0] {
        for strain in [0.0, 0.01, 0.03, 0.08] {
            let l_mt = p.tendon_slack_length * (1.0 + strain) + l_ce * cos;
            let s = evaluate(&p, &c, l_mt, l_ce, a);
            assert_eq!(s.force_length, 0.0);
            assert_eq!(s.active_force, 0.0);
            let f_t = c.tendon_force_strain(s.tendon_strain, p.tendon_strain_at_max_force);
            let v = f_t / s.cos_pennation / c.passive_damping;
            assert!((s.normalized_velocity - v).abs() <= 1e-12 * (1.0 + v.abs()));
            assert!(
                (s.fiber_velocity - v * p.max_contraction_velocity * p.optimal_fiber_length).abs()
                    <= 1e-12 * (1.0 + v.abs())
            );
        }
    }
    // Passive fibre above l̃ = 1 with a slack tendon: it shortens by f_pe/c_pe.
    let l_ce = 1.4 * p.optimal_fiber_length;
    let s = evaluate(&p, &c, 0.2, l_ce, 0.0);
    assert_eq!(s.tendon_force, 0.0);
    let f_pe = c.passive_force_length(1.4, 4.0, 0.6);
    assert!((s.normalized_velocity + f_pe / c.passive_damping).abs() < 1e-12);
}

#[test]
fn isometric_force_at_optimal_length() {
    let c = MuscleCurves::default();
    for p in [tibialis_anterior(), soleus()] {
        let cos0 = p.pennation_at_optimal.cos();
        // The Delp spline gives f_l(1) = 1.0002, not exactly 1.
        let fl1 = c.force_length(1.0);
        assert!((fl1 - 1.0).abs() < 1e-3);
        for a in [0.01, 0.2, 0.5, 1.0] {
            // f_t(ε*) = a f_l(1) cos θ0, inverted analytically.
            let k = c.tendon_shape;
            let strain = p.tendon_strain_at_max_force / k * (a * fl1 * cos0 * k.exp_m1()).ln_1p();
            let l_mt = p.tendon_slack_length * (1.0 + strain) + p.optimal_fiber_length * cos0;
            let s = evaluate(&p, &c, l_mt, p.optimal_fiber_length, a);
            assert!((s.cos_pennation - cos0).abs() < 1e-15);
            assert!(
                s.normalized_velocity.abs() < 1e-12,
                "ṽ = {}",
                s.normalized_velocity
            );
            assert!(s.fiber_velocity.abs() < 1e-12);
            let expected = a * fl1 * p.max_isometric_force * cos0;
            assert!(
                (s.tendon_force - expected).abs() <= 1e-9 * expected,
                "{} vs {expected}",
                s.tendon_force
            );
            assert!((s.tendon_force - a * p.max_isometric_force * cos0).abs() <= 3e-4 * expected);
        }
    }
}

#[test]
fn slack_tendon_carries_no_force() {
    let c = MuscleCurves::default();
    let p = tibialis_anterior();
    for l_mt in [0.0, 0.1, 0.25, 0.223 + 0.098 * 0.99] {
        let s = evaluate(&p, &c, l_mt, p.optimal_fiber_length, 1.0);
        assert!(s.tendon_strain < 0.0);
        assert_eq!(s.tendon_force, 0.0);
        // Active fibre with nothing to pull against shortens.
        assert!(s.fiber_velocity < 0.0);
    }
}

#[test]
fn fibre_held_at_minimum_length() {
    let c = MuscleCurves::default();
    let p = soleus();
    let l_min = p.min_fiber_length();
    let s = evaluate(&p, &c, 0.2, 0.5 * l_min, 1.0);
    assert_eq!(s.fiber_length, l_min);
    assert!((s.cos_pennation - 0.1).abs() < 1e-12);
    assert_eq!(s.fiber_velocity, 0.0);
    assert!(s.normalized_velocity <= 0.0);
    // Lengthening away from the minimum is allowed.
    let s = evaluate(&p, &c, 0.4, l_min, 0.0);
    assert!(s.fiber_velocity > 0.0);
}

#[test]
fn fibre_velocity_is_smooth_in_mtu_length() {
    // Central differences at h and h/2 agree, also where ṽ changes sign (f_v regime switch).
    let c = MuscleCurves::default();
    let p = tibialis_anterior();
    let l_ce = p.optimal_fiber_length;
    let cos0 = p.pennation_at_optimal.cos();
    let fl1 = c.force_length(1.0);
    let a = 0.5;
    let k = c.tendon_shape;
    let strain = p.tendon_strain_at_max_force / k * (a * fl1 * cos0 * k.exp_m1()).ln_1p();
    let l_iso = p.tendon_slack_length * (1.0 + strain) + l_ce * cos0;
    let v = |x: f64| evaluate(&p, &c, x, l_ce, a).fiber_velocity;
    let d = |l: f64, h: f64| (v(l + h) - v(l - h)) / (2.0 * h);
    assert!(v(l_iso).abs() < 1e-12);
    for off in [-1e-3, -1e-5, 1e-5, 1e-3] {
        let l = l_iso + off;
        let (d1, d2) = (d(l, 1e-6), d(l, 5e-7));
        assert!(
            (d1 - d2).abs() < 1e-4 * d1.abs(),
            "{d1} vs {d2} at offset {off}"
        );
        // Round-off noise of the solve would dominate a tiny step.
        let d3 = d(l, 1e-9);
        assert!(
            (d1 - d3).abs() < 1e-4 * d1.abs(),
            "{d1} vs {d3} at offset {off}"
        );
    }
    // At ṽ = 0 f_v is C¹ (not C²): the one-sided slopes agree to O(h).
    let h = 1e-8;
    let left = (v(l_iso) - v(l_iso - h)) / h;
    let right = (v(l_iso + h) - v(l_iso)) / h;
    assert!(
        (left - right).abs() < 1e-3 * left.abs(),
        "{left} vs {right}"
    );
}

#[test]
fn static_equilibrium_has_zero_fibre_velocity() {
    let c = MuscleCurves::default();
    for p in [tibialis_anterior(), soleus()] {
        let l_min = p.min_fiber_length();
        for &a in &[0.0, 0.01, 0.2, 0.5, 1.0] {
            for i in 0..=40 {
                let l_mt = p.tendon_slack_length * (0.95 + 0.13 * i as f64 / 40.0)
                    + p.optimal_fiber_length * (0.2 + 1.5 * i as f64 / 40.0);
                let l_ce = static_equilibrium_fiber_length(&p, &c, l_mt, a).unwrap();
                assert!(l_ce >= l_min && l_ce.is_finite());
                let s = evaluate(&p, &c, l_mt, l_ce, a);
                assert!(
                    s.fiber_velocity.abs() < 1e-9,
                    "v = {:e} m/s (a = {a}, l_mt = {l_mt}, l_ce = {l_ce})",
                    s.fiber_velocity
                );
            }
        }
    }
}

/// Without activation the equilibrium is found without a scan (the residual is monotone):
/// it must still be the shortest one, so every shorter fibre is pulled longer.
#[test]
fn inactive_static_equilibrium_is_the_shortest() {
    let c = MuscleCurves::default();
    for p in [tibialis_anterior(), soleus()] {
        let l_min = p.min_fiber_length();
        for i in 0..=40 {
            let l_mt = p.tendon_slack_length * (0.95 + 0.13 * i as f64 / 40.0)
                + p.optimal_fiber_length * (0.2 + 1.5 * i as f64 / 40.0);
            let l_ce = static_equilibrium_fiber_length(&p, &c, l_mt, 0.0).unwrap();
            for k in 1..=64 {
                let shorter = l_ce - (l_ce - l_min) * k as f64 / 64.0;
                if shorter > l_min {
                    let s = evaluate(&p, &c, l_mt, shorter, 0.0);
                    assert!(
                        s.fiber_velocity >= 0.0,
                        "l_mt = {l_mt}: shorter {shorter} v = {:e}",
                        s.fiber_velocity
                    );
                }
            }
        }
    }
}

#[test]
fn static_equilibrium_choices() {
    let c = MuscleCurves::default();
    let p = tibialis_anterior();
    // a = 0 and the fibre short of its passive range: the fibre takes up the slack and
    // SLACK_MARGIN more, so the tendon is just slack (off its kink) and nothing pulls.
    let l_mt = p.tendon_slack_length + 0.8 * p.optimal_fiber_length;
    let l_ce = static_equilibrium_fiber_length(&p, &c, l_mt, 0.0).unwrap();
    let s = evaluate(&p, &c, l_mt, l_ce, 0.0);
    let slack_by = -s.tendon_strain * p.tendon_slack_length;
    let margin = ankle_core::force::muscle::SLACK_MARGIN * p.optimal_fiber_length;
    assert!(
        slack_by > 0.5 * margin && slack_by < 1.01 * margin,
        "tendon slack by {slack_by} m, margin {margin} m"
    );
    assert_eq!(s.tendon_force, 0.0);
    assert_eq!(s.fiber_velocity, 0.0);
    // MTU too short for a taut tendon even with the shortest fibre: held at l_min.
    let l_ce = static_equilibrium_fiber_length(&p, &c, 0.1, 1.0).unwrap();
    assert_eq!(l_ce, p.min_fiber_length());
    // Active equilibrium: tendon force balances the fibre's isometric force.
    let l_mt = p.tendon_slack_length * 1.02 + p.optimal_fiber_length;
    let l_ce = static_equilibrium_fiber_length(&p, &c, l_mt, 1.0).unwrap();
    let s = evaluate(&p, &c, l_mt, l_ce, 1.0);
    assert!(s.tendon_force > 0.0);
    let fibre = (s.active_force + s.passive_force) * s.cos_pennation;
    assert!((s.tendon_force - fibre).abs() < 1e-9 * p.max_isometric_force);
    // Non-finite input is a numerical error.
    let e = static_equilibrium_fiber_length(&p, &c, f64::NAN, 1.0).unwrap_err();
    assert!(matches!(e, AnkleError::Numerical { .. }), "{e:?}");
}

#[test]
fn nan_inputs_propagate_without_panicking() {
    let c = MuscleCurves::default();
    assert!(c.force_length.eval(f64::NAN).is_nan());
    assert!(c.force_length(f64::NAN).is_nan());
    assert!(c.tendon_force_strain(f64::NAN, 0.033).is_nan());
    assert!(c.passive_force_length(f64::NAN, 4.0, 0.6).is_nan());
    assert!(ligament().force(f64::NAN, 0.0).is_nan());
    let p = tibialis_anterior();
    assert!(evaluate(&p, &c, f64::NAN, 0.1, 0.5).fiber_velocity.is_nan());
    assert!(evaluate(&p, &c, 0.3, f64::NAN, 0.5).fiber_velocity.is_nan());
    assert!(evaluate(&p, &c, 0.3, 0.1, f64::NAN).fiber_velocity.is_nan());
}

#[test]
fn activation_dynamics() {
    let p = tibialis_anterior();
    assert!((activation_rate(&p, 1.0, 0.2) - 0.8 / 0.01).abs() < 1e-12);
    assert!((activation_rate(&p, 0.0, 0.2) + 0.2 / 0.04).abs() < 1e-12);
    assert_eq!(activation_rate(&p, 0.3, 0.3), 0.0);
    // Excitation clamped to [0, 1].
    assert_eq!(activation_rate(&p, 2.0, 0.5), activation_rate(&p, 1.0, 0.5));
    assert_eq!(
        activation_rate(&p, -1.0, 0.5),
        activation_rate(&p, 0.0, 0.5)
    );
}

proptest! {
    #[test]
    fn evaluate_is_finite_and_balanced(
        l_norm in 0.0f64..2.5,
        strain in -0.1f64..0.12,
        a in 0.0f64..1.0,
        which in 0usize..2,
    ) {
        let p = if which == 0 { tibialis_anterior() } else { soleus() };
        let c = MuscleCurves::default();
        let l_ce = l_norm * p.optimal_fiber_length;
        let l_held = l_ce.max(p.min_fiber_length());
        let cos = (1.0 - (p.fiber_thickness() / l_held).powi(2)).sqrt();
        let l_mt = p.tendon_slack_length * (1.0 + strain) + l_held * cos;
        let s = evaluate(&p, &c, l_mt, l_ce, a);
        prop_assert!(s.fiber_velocity.is_finite());
        let g = equilibrium_residual(&p, &c, &s, a);
        // Relative to the largest term: the tendon pull can reach ~1e4 Fmax at 12 % strain,
        // the passive fibre force (balanced by damping when a = 0) ~300 Fmax at l̃ = 2.5.
        let f_pe = c.passive_force_length(s.fiber_length / p.optimal_fiber_length, p.passive_shape, p.passive_strain_at_max_force);
        let scale = 1.0 + s.tendon_force / (p.max_isometric_force * s.cos_pennation) + f_pe;
        prop_assert!(g.abs() <= 1e-12 * scale, "residual {:e} (scale {})", g, scale);
        prop_assert!(s.tendon_force >= 0.0);
    }
}

proptest! {
    /// The lane kernel (four paper-law muscles at once, vector instructions) gives bit for
    /// bit what each muscle's own evaluation gives, in every SIMD build the CPU runs, across held, slack, passive, shortening,
    /// lengthening and guard states, and so do its rates-only and output-row forms in the
    /// fields they write;
    /// and the spline's lane lookup what its binary search gives.
    #[test]
    fn muscle_groups_match_single_evaluations(
        mtu in prop::array::uniform12(0.2f64..0.7),
        fiber in prop::array::uniform12(-0.01f64..0.2),
        act in prop::array::uniform12(-0.1f64..1.1),
    ) {
        let c = MuscleCurves::default();
        let params = [tibialis_anterior(), soleus()];
        let prepared: Vec<PreparedMuscle> = (0..11)
            .map(|m| PreparedMuscle::new(&MuscleLaw::Paper, &params[m % 2], &c))
            .collect();
        let groups = MuscleGroups::new(&prepared);
        let mut out = vec![MuscleState::default(); 11];
        for simd in Simd::supported() {
            groups.evaluate_on(simd, &prepared, &c, &mtu[..11], &fiber[..11], &act[..11], &mut out, true);
            for m in 0..11 {
                let want = prepared[m].evaluate(&c, mtu[m], fiber[m], act[m]);
                prop_assert!(format!("{:?}", out[m]) == format!("{want:?}"), "{simd:?} muscle {m}: {:?} vs {want:?}", out[m]);
            }
            // The rates-only evaluation: the same bits in its four fields, the rest untouched.
            let marker = MuscleState { cos_pennation: 7.0, force_velocity: -3.0, ..MuscleState::default() };
            let mut rates = vec![marker; 11];
            groups.evaluate_on(simd, &prepared, &c, &mtu[..11], &fiber[..11], &act[..11], &mut rates, false);
            for m in 0..11 {
                let (got, want) = (&rates[m], &out[m]);
                let expect = MuscleState {
                    tendon_force: want.tendon_force,
                    fiber_velocity: want.fiber_velocity,
                    tendon_strain: want.tendon_strain,
                    normalized_velocity: want.normalized_velocity,
                    ..marker
                };
                prop_assert!(format!("{got:?}") == format!("{expect:?}"), "{simd:?} muscle {m} rates: {got:?} vs {expect:?}");
            }
            // The output-row evaluation: fibre length and tendon force only, likewise.
            let mut tendons = vec![marker; 11];
            groups.evaluate_tendons_on(simd, &prepared, &c, &mtu[..11], &fiber[..11], &act[..11], &mut tendons);
            for m in 0..11 {
                let (got, want) = (&tendons[m], &out[m]);
                let expect = MuscleState {
                    fiber_length: want.fiber_length,
                    tendon_force: want.tendon_force,
                    ..marker
                };
                prop_assert!(format!("{got:?}") == format!("{expect:?}"), "{simd:?} muscle {m} tendons: {got:?} vs {expect:?}");
            }
        }
        let x: [f64; 4] = [fiber[0] * 10.0, fiber[1] * 10.0, mtu[2] * 3.0, f64::NAN];
        let lanes = c.force_length.eval_lanes(x);
        for i in 0..4 {
            prop_assert_eq!(lanes[i].to_bits(), c.force_length.eval(x[i]).to_bits());
        }
    }
}

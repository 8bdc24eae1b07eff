//! Muscle curves: force-velocity, force-length, passive and tendon curves, validation.

use super::*;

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

//! The natural cubic spline: hand computations, exact reproduction, knots, serde.

use super::*;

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

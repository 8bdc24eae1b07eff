//! The muscle-tendon unit: geometry, the fibre-velocity equilibrium, static equilibrium,
//! activation dynamics, lane groups against single evaluations.

use super::*;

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
            groups.evaluate_on(simd, &c, &mtu[..11], &fiber[..11], &act[..11], &mut out, true);
            for m in 0..11 {
                let want = prepared[m].evaluate(&c, mtu[m], fiber[m], act[m]);
                prop_assert!(format!("{:?}", out[m]) == format!("{want:?}"), "{simd:?} muscle {m}: {:?} vs {want:?}", out[m]);
            }
            // The rates-only evaluation: the same bits in its four fields, the rest untouched.
            let marker = MuscleState { cos_pennation: 7.0, force_velocity: -3.0, ..MuscleState::default() };
            let mut rates = vec![marker; 11];
            groups.evaluate_on(simd, &c, &mtu[..11], &fiber[..11], &act[..11], &mut rates, false);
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
            groups.evaluate_tendons_on(simd, &mtu[..11], &fiber[..11], &act[..11], &mut tendons);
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

proptest! {
    /// A model mixing the curve sets (gait2392-style: Thelen2003 muscles, some paper-law ones
    /// among them, in no particular order): the Thelen2003 lane groups give bit for bit each
    /// muscle's own evaluation, in every SIMD build, complete and in the output-row form.
    #[test]
    fn thelen_groups_match_single_evaluations(
        mtu in prop::array::uniform12(0.15f64..0.6),
        fiber in prop::array::uniform12(-0.01f64..0.2),
        act in prop::array::uniform12(-0.1f64..1.1),
        af in 0.15f64..0.4,
    ) {
        let c = MuscleCurves::default();
        let params = [tibialis_anterior(), soleus()];
        let thelen = MuscleLaw::Thelen2003(ThelenParams { af, ..ThelenParams::default() });
        let laws = |m: usize| if m % 5 == 2 { MuscleLaw::Paper } else { thelen };
        let prepared: Vec<PreparedMuscle> = (0..11)
            .map(|m| PreparedMuscle::new(&laws(m), &params[m % 2], &c))
            .collect();
        let groups = MuscleGroups::new(&prepared);
        for simd in Simd::supported() {
            let mut out = vec![MuscleState::default(); 11];
            groups.evaluate_on(simd, &c, &mtu[..11], &fiber[..11], &act[..11], &mut out, true);
            let mut rows = vec![MuscleState::default(); 11];
            groups.evaluate_tendons_on(simd, &mtu[..11], &fiber[..11], &act[..11], &mut rows);
            for m in 0..11 {
                let want = prepared[m].evaluate(&c, mtu[m], fiber[m], act[m]);
                prop_assert!(format!("{:?}", out[m]) == format!("{want:?}"), "{simd:?} muscle {m}: {:?} vs {want:?}", out[m]);
                prop_assert_eq!(rows[m].tendon_force.to_bits(), want.tendon_force.to_bits());
                prop_assert_eq!(rows[m].fiber_length.to_bits(), want.fiber_length.to_bits());
            }
        }
    }
}

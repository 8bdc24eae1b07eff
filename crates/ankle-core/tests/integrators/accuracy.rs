//! Accuracy: nominal orders, tolerance proportionality, stiff references (Van der Pol,
//! Robertson), dense output, linear systems against the matrix exponential, SIMD builds.

use super::*;

/// Observed order from errors at step sizes h, h/2, h/4, ...
fn observed_orders(errs: &[f64]) -> Vec<f64> {
    errs.windows(2).map(|w| (w[0] / w[1]).log2()).collect()
}

#[test]
fn fixed_step_orders_are_nominal() {
    for method in METHODS {
        let mut errs = Vec::new();
        for h in [0.5, 0.25, 0.125, 0.0625] {
            let o = Options {
                h_init: Some(h),
                h_max: h,
                ..opts(1e3, 1e3)
            };
            let (st, out) = ok(method, &mut Oscillator, 0.0, &[1.0, 0.0], &[10.0], &[], &o);
            assert_eq!(
                st.accepted,
                (10.0 / h).round() as usize,
                "{method}: constant steps"
            );
            assert_eq!(st.rejected, 0);
            errs.push(
                ((out[0][0] - 10f64.cos()).powi(2) + (out[0][1] + 10f64.sin()).powi(2)).sqrt(),
            );
        }
        let q = nominal_order(method);
        for p in observed_orders(&errs) {
            assert!(
                (q - 0.5..=q + 1.5).contains(&p),
                "{method}: observed order {p} from errors {errs:?} (nominal {q})"
            );
        }
    }
}

#[test]
fn fixed_step_order_forced_problem() {
    for method in METHODS {
        let mut errs = Vec::new();
        for h in [0.4, 0.2, 0.1] {
            let o = Options {
                h_init: Some(h),
                h_max: h,
                ..opts(1e3, 1e3)
            };
            let (_, out) = ok(method, &mut Forced, 0.0, &[2.0], &[4.0], &[], &o);
            errs.push((out[0][0] - forced_exact(4.0, 2.0)).abs());
        }
        let q = nominal_order(method);
        for p in observed_orders(&errs) {
            assert!(
                (q - 0.5..=q + 1.5).contains(&p),
                "{method}: observed order {p} from errors {errs:?} (nominal {q})"
            );
        }
    }
}

#[test]
fn dopri5_error_is_proportional_to_tolerance() {
    let tols = [1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10];
    let errs: Vec<f64> = tols
        .iter()
        .map(|&tol| {
            let (_, out) = ok(
                Method::Rk45,
                &mut Forced,
                0.0,
                &[2.0],
                &[10.0],
                &[],
                &opts(tol, tol),
            );
            (out[0][0] - forced_exact(10.0, 2.0)).abs()
        })
        .collect();
    // Least-squares slope of log(err) against log(tol).
    let xs: Vec<f64> = tols.iter().map(|t| t.log10()).collect();
    let ys: Vec<f64> = errs.iter().map(|e| e.log10()).collect();
    let (mx, my) = (xs.iter().sum::<f64>() / 6.0, ys.iter().sum::<f64>() / 6.0);
    let slope = xs
        .iter()
        .zip(&ys)
        .map(|(x, y)| (x - mx) * (y - my))
        .sum::<f64>()
        / xs.iter().map(|x| (x - mx).powi(2)).sum::<f64>();
    assert!(
        (0.8..=1.25).contains(&slope),
        "slope {slope}, errors {errs:?}"
    );
    for (tol, e) in tols.iter().zip(&errs) {
        assert!(*e < 20.0 * tol, "error {e} at tol {tol}");
    }
}

#[test]
fn van_der_pol_stiff_radau_matches_reference() {
    // mu = 1000 is Hairer's VDPOL with eps = 1e-6 on t/1000; reference at t = 1000, 2000, 3000.
    let refs = [
        (1000.0, -1.863_646_254_808_13, 0.753_543_086_543_546e-3),
        (2000.0, 1.706167732170469, -0.8928097010248125e-3),
        (3000.0, -1.510606936744095, 1.178380000730945e-3),
    ];
    let t_out: Vec<f64> = refs.iter().map(|r| r.0).collect();
    let mut counts = Vec::new();
    for analytic in [true, false] {
        let mut sys = VanDerPol {
            mu: 1000.0,
            analytic,
        };
        let (st, out) = ok(
            Method::Implicit,
            &mut sys,
            0.0,
            &[2.0, 0.0],
            &t_out,
            &[],
            &opts(1e-6, 1e-6),
        );
        assert!(st.steps < 5000, "{st:?}");
        for ((_, y1, y2), y) in refs.iter().zip(&out) {
            assert!((y[0] - y1).abs() <= 1e-4 * y1.abs(), "y1 {} vs {y1}", y[0]);
            assert!((y[1] - y2).abs() <= 1e-3 * y2.abs(), "y2 {} vs {y2}", y[1]);
        }
        assert!(
            st.jacobian_evals < st.accepted,
            "Jacobians are reused: {st:?}"
        );
        assert!(st.lu_decompositions <= st.steps);
        counts.push(st);
    }
    // Finite differences cost dim extra rhs calls per Jacobian.
    assert!(counts[1].rhs_evals > counts[0].rhs_evals);
}

#[test]
fn van_der_pol_stiff_dopri5_needs_far_more_steps() {
    let o = Options {
        max_steps: 200_000,
        ..opts(1e-6, 1e-6)
    };
    let mut sys = VanDerPol {
        mu: 1000.0,
        analytic: true,
    };
    let (explicit, _) = ok(Method::Rk45, &mut sys, 0.0, &[2.0, 0.0], &[10.0], &[], &o);
    let (implicit, _) = ok(
        Method::Implicit,
        &mut sys,
        0.0,
        &[2.0, 0.0],
        &[10.0],
        &[],
        &o,
    );
    assert!(
        explicit.steps > 20 * implicit.steps,
        "dopri5 {explicit:?} radau5 {implicit:?}"
    );
    let capped = Options {
        max_steps: 100,
        ..o
    };
    let (res, _) = run(
        Method::Rk45,
        &mut sys,
        0.0,
        &[2.0, 0.0],
        &[10.0],
        &[],
        &capped,
    );
    match res {
        Err(AnkleError::Integration {
            reason: IntegrationFailure::TooManySteps,
            state,
            time,
        }) => {
            assert!(time > 0.0 && time < 10.0 && state.len() == 2);
        }
        other => panic!("expected TooManySteps, got {other:?}"),
    }
}

#[test]
fn robertson_matches_reference_and_conserves_mass() {
    // t = 40 from the classic CVODE example; the others from the IVP test-set reference run.
    let refs: [(f64, [f64; 3]); 4] = [
        (40.0, [0.7158271, 9.185535e-6, 0.2841637]),
        (
            100.0,
            [
                0.6172348823960878,
                0.6153591274639123e-5,
                0.3827589640126376,
            ],
        ),
        (
            1e5,
            [
                0.1786592114209946e-1,
                0.7274751468436319e-7,
                0.9821340061103859,
            ],
        ),
        (
            1e11,
            [
                0.2083340149701284e-7,
                0.8333360770334744e-13,
                0.9999999791665152,
            ],
        ),
    ];
    let t_out: Vec<f64> = refs.iter().map(|r| r.0).collect();
    let (st, out) = ok(
        Method::Implicit,
        &mut Robertson,
        0.0,
        &[1.0, 0.0, 0.0],
        &t_out,
        &[],
        &opts(1e-8, 1e-14),
    );
    assert!(st.steps < 2000, "{st:?}");
    for ((t, r), y) in refs.iter().zip(&out) {
        let mass: f64 = y.iter().sum();
        assert!((mass - 1.0).abs() < 1e-10, "mass {mass} at t = {t}");
        let tol = if *t == 40.0 {
            [1e-6, 1e-5, 1e-6]
        } else {
            [1e-5, 1e-4, 1e-5]
        };
        for i in 0..3 {
            // y1 at 1e11 is tiny next to the tolerance scale of the others.
            let scale = if *t == 1e11 && i == 0 { 1e-3 } else { tol[i] };
            assert!(
                (y[i] - r[i]).abs() <= scale * r[i].abs(),
                "t = {t}: y[{i}] = {} vs {}",
                y[i],
                r[i]
            );
        }
    }
}

#[test]
fn dense_output_matches_analytic_solution() {
    let t_out = linspace(0.0, 10.0, 401);
    // Radau5's dense output is its collocation polynomial, of order 3 inside the step (5 at the
    // step ends), so its interior error grows like rtol^(2/3): compare it at a moderate rtol.
    for (method, rtol) in [(Method::Rk45, 1e-8), (Method::Implicit, 1e-6)] {
        let (st, out) = ok(
            method,
            &mut Oscillator,
            0.0,
            &[1.0, 0.0],
            &t_out,
            &[],
            &opts(rtol, 1e-10),
        );
        assert!(
            st.accepted < 400,
            "{method}: outputs are interpolated, not stepped to: {st:?}"
        );
        let worst = t_out
            .iter()
            .zip(&out)
            .map(|(t, y)| (y[0] - t.cos()).abs().max((y[1] + t.sin()).abs()))
            .fold(0.0, f64::max);
        assert!(worst < 3.0 * rtol, "{method}: worst dense error {worst}");
    }
}

/// y' = A y for a constant 2×2 matrix.
struct Linear(Matrix2<f64>);

impl OdeSystem for Linear {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&mut self, _: f64, y: &[f64], dy: &mut [f64]) {
        let v = self.0 * Vector2::new(y[0], y[1]);
        dy.copy_from_slice(v.as_slice());
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]
    #[test]
    fn linear_systems_match_matrix_exponential(
        a in -5.0f64..5.0, b in -5.0f64..5.0, c in -5.0f64..5.0, d in -5.0f64..5.0,
        y1 in -2.0f64..2.0, y2 in -2.0f64..2.0,
    ) {
        // Both eigenvalues have negative real part iff trace < 0 and det > 0.
        prop_assume!(a + d < -0.1 && a * d - b * c > 0.01);
        let m = Matrix2::new(a, b, c, d);
        let t_end = 3.0;
        let exact = (m * t_end).exp() * Vector2::new(y1, y2);
        let rtol = 1e-8;
        for method in METHODS {
            let (_, out) = ok(method, &mut Linear(m), 0.0, &[y1, y2], &[t_end], &[], &opts(rtol, 1e-10));
            let scale = y1.abs().max(y2.abs()).max(1e-2);
            for i in 0..2 {
                prop_assert!((out[0][i] - exact[i]).abs() <= 100.0 * rtol * scale,
                    "{}: {:?} vs {:?}", method, out[0], exact);
            }
        }
    }
}

/// Every SIMD build of Radau5's loops and solves gives bit for bit the same run, on the ankle
/// model (bordered LU) and on Van der Pol (dense LU).
#[test]
fn radau5_builds_agree_bit_for_bit() {
    use ankle_core::inputs::Inputs;
    use ankle_core::simd::Simd;
    use ankle_core::simulate::rest_state;
    use ankle_core::system::AnkleSystem;
    let m = ankle_core::Model::default_model();
    let mut u = vec![0.0; m.n_muscles()];
    u[m.muscle_index("tib_ant").unwrap()] = 0.5;
    let inputs = Inputs::constant(&u, [0.0; 3]);
    let x0 = rest_state(&m, &Inputs::none(m.n_muscles()), 0.0, [0.0, 0.0]).unwrap();
    let t_out = linspace(0.0, 0.3, 7);
    let run_with = |simd: Simd, ankle: bool| {
        let mut out = Vec::new();
        let o = opts(1e-6, 1e-6);
        let stats = if ankle {
            let mut sys = AnkleSystem::new(&m, &inputs);
            let p = Problem {
                t0: 0.0,
                y0: &x0,
                t_out: &t_out,
                knots: &[],
                continuous_at_knots: false,
            };
            Radau5::new(x0.len())
                .with_simd(simd)
                .integrate(&mut sys, &p, &o, &mut |_, _, y| out.push(y.to_vec()))
        } else {
            let p = Problem {
                t0: 0.0,
                y0: &[2.0, 0.0],
                t_out: &t_out,
                knots: &[],
                continuous_at_knots: false,
            };
            Radau5::new(2).with_simd(simd).integrate(
                &mut VanDerPol {
                    mu: 100.0,
                    analytic: false,
                },
                &p,
                &o,
                &mut |_, _, y| out.push(y.to_vec()),
            )
        };
        (format!("{:?}", stats.unwrap()), out)
    };
    for ankle in [true, false] {
        let portable = run_with(Simd::Portable, ankle);
        for simd in Simd::supported() {
            assert_eq!(
                run_with(simd, ankle),
                portable,
                "{simd:?}, ankle model {ankle}"
            );
        }
    }
}

/// At loose tolerances DOPRI5's steps on a stiff problem are held at its stability boundary
/// (the stiffness estimate): the solution stays near the slow one instead of being accepted
/// as it grows, and the step count is the boundary's, λ·T/3.3, not a multiple of it.
#[test]
fn a_stiff_problem_at_loose_tolerance_stays_on_its_slow_solution() {
    let lambda = 1e4;
    let t_out = linspace(0.0, 2.0, 41);
    for tol in [1e-1, 3e-2, 1e-2, 1e-3] {
        for method in METHODS {
            let mut sys = StiffDecay { lambda };
            let (st, out) = ok(method, &mut sys, 0.0, &[1.0], &t_out, &[], &opts(tol, tol));
            for (t, y) in t_out.iter().zip(&out) {
                assert!(
                    (y[0] - t.cos()).abs() < 10.0 * tol,
                    "{method} {tol:e} at t = {t}: {} vs {}",
                    y[0],
                    t.cos()
                );
            }
            if method == Method::Rk45 {
                let boundary = lambda * 2.0 / 3.3;
                assert!(
                    (st.accepted as f64) < 1.5 * boundary,
                    "{tol:e}: {st:?} (the boundary allows {boundary:.0} steps)"
                );
            }
        }
    }
}

//! Behaviour of the DOPRI5 and Radau5 integrators through the public API only.

use ankle_core::integrate::*;
use ankle_core::{AnkleError, IntegrationFailure};
use nalgebra::{DMatrix, Matrix2, Vector2};
use proptest::prelude::*;

const METHODS: [Method; 2] = [Method::Rk45, Method::Implicit];

/// Runs `solve`, checking the observer contract (order, times, finiteness) on the way.
fn run<S: OdeSystem>(
    method: Method,
    sys: &mut S,
    t0: f64,
    y0: &[f64],
    t_out: &[f64],
    knots: &[f64],
    opts: &Options,
) -> (Result<Stats, AnkleError>, Vec<Vec<f64>>) {
    let mut seen = Vec::new();
    let problem = Problem {
        t0,
        y0,
        t_out,
        knots,
    };
    let res = solve(method, sys, &problem, opts, &mut |k, t, y| {
        assert_eq!(k, seen.len(), "outputs in order");
        assert_eq!(t, t_out[k]);
        assert!(
            y.iter().all(|v| v.is_finite()),
            "observer got a non-finite state at t = {t}"
        );
        seen.push(y.to_vec());
    });
    if let Ok(st) = &res {
        assert_eq!(seen.len(), t_out.len());
        assert_eq!(st.steps, st.accepted + st.rejected);
    }
    (res, seen)
}

fn ok<S: OdeSystem>(
    method: Method,
    sys: &mut S,
    t0: f64,
    y0: &[f64],
    t_out: &[f64],
    knots: &[f64],
    opts: &Options,
) -> (Stats, Vec<Vec<f64>>) {
    let (res, out) = run(method, sys, t0, y0, t_out, knots, opts);
    (res.unwrap_or_else(|e| panic!("{method}: {e}")), out)
}

fn opts(rtol: f64, atol: f64) -> Options {
    Options {
        rtol,
        atol,
        ..Options::default()
    }
}

fn linspace(a: f64, b: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| a + (b - a) * i as f64 / (n - 1) as f64)
        .collect()
}

/// y' = -y + sin t; y(t) = (sin t - cos t)/2 + (y0 + 1/2) e^{-t}.
struct Forced;
impl OdeSystem for Forced {
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) {
        dy[0] = -y[0] + t.sin();
    }
    fn jacobian(&mut self, _: f64, _: &[f64], _: &[f64], j: &mut DMatrix<f64>) -> bool {
        j[(0, 0)] = -1.0;
        true
    }
}
fn forced_exact(t: f64, y0: f64) -> f64 {
    0.5 * (t.sin() - t.cos()) + (y0 + 0.5) * (-t).exp()
}

/// y'' = -y as a system; from (1, 0) the solution is (cos t, -sin t).
struct Oscillator;
impl OdeSystem for Oscillator {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&mut self, _: f64, y: &[f64], dy: &mut [f64]) {
        dy[0] = y[1];
        dy[1] = -y[0];
    }
    fn jacobian(&mut self, _: f64, _: &[f64], _: &[f64], j: &mut DMatrix<f64>) -> bool {
        j.copy_from_slice(&[0.0, -1.0, 1.0, 0.0]);
        true
    }
}

/// Van der Pol in Liénard-free form y'' - mu (1 - y²) y' + y = 0 (MATLAB's vdp1000 for mu = 1000).
struct VanDerPol {
    mu: f64,
    analytic: bool,
}
impl OdeSystem for VanDerPol {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&mut self, _: f64, y: &[f64], dy: &mut [f64]) {
        dy[0] = y[1];
        dy[1] = self.mu * (1.0 - y[0] * y[0]) * y[1] - y[0];
    }
    fn jacobian(&mut self, _: f64, y: &[f64], _: &[f64], j: &mut DMatrix<f64>) -> bool {
        if self.analytic {
            j[(0, 0)] = 0.0;
            j[(0, 1)] = 1.0;
            j[(1, 0)] = -2.0 * self.mu * y[0] * y[1] - 1.0;
            j[(1, 1)] = self.mu * (1.0 - y[0] * y[0]);
        }
        self.analytic
    }
}

struct Robertson;
impl OdeSystem for Robertson {
    fn dim(&self) -> usize {
        3
    }
    fn rhs(&mut self, _: f64, y: &[f64], dy: &mut [f64]) {
        let a = 0.04 * y[0];
        let b = 1e4 * y[1] * y[2];
        let c = 3e7 * y[1] * y[1];
        dy[0] = -a + b;
        dy[1] = a - b - c;
        dy[2] = c;
    }
    fn jacobian(&mut self, _: f64, y: &[f64], _: &[f64], j: &mut DMatrix<f64>) -> bool {
        let rows = [
            [-0.04, 1e4 * y[2], 1e4 * y[1]],
            [0.04, -1e4 * y[2] - 6e7 * y[1], -1e4 * y[1]],
            [0.0, 6e7 * y[1], 0.0],
        ];
        for (i, r) in rows.iter().enumerate() {
            for (k, v) in r.iter().enumerate() {
                j[(i, k)] = *v;
            }
        }
        true
    }
}

/// Observed order from errors at step sizes h, h/2, h/4, ...
fn observed_orders(errs: &[f64]) -> Vec<f64> {
    errs.windows(2).map(|w| (w[0] / w[1]).log2()).collect()
}

#[test]
fn fixed_step_orders_are_five() {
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
        for p in observed_orders(&errs) {
            assert!(
                (4.5..=6.5).contains(&p),
                "{method}: observed order {p} from errors {errs:?}"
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
        for p in observed_orders(&errs) {
            assert!(
                (4.5..=6.5).contains(&p),
                "{method}: observed order {p} from errors {errs:?}"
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

/// The oscillator that asks to stop once it has made `stop_after` right-hand-side calls.
struct Interrupted {
    calls: usize,
    stop_after: usize,
}

impl OdeSystem for Interrupted {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) {
        self.calls += 1;
        Oscillator.rhs(t, y, dy);
    }
    fn cancelled(&self) -> bool {
        self.calls >= self.stop_after
    }
}

#[test]
fn a_cancelled_system_stops_at_its_next_step_with_the_last_accepted_state() {
    for method in METHODS {
        let mut sys = Interrupted {
            calls: 0,
            stop_after: 60,
        };
        let t_out = linspace(0.0, 100.0, 11);
        let (res, seen) = run(
            method,
            &mut sys,
            0.0,
            &[1.0, 0.0],
            &t_out,
            &[],
            &opts(1e-8, 1e-8),
        );
        match res {
            Err(AnkleError::Integration {
                reason: IntegrationFailure::Cancelled,
                time,
                state,
            }) => {
                assert!(time > 0.0 && time < 100.0, "{method}: stopped at {time}");
                // A state of the exact solution (cos t, −sin t), to the tolerance.
                assert!((state[0] - time.cos()).abs() < 1e-5, "{method}: {state:?}");
                assert!(seen.len() < t_out.len());
            }
            other => panic!("{method}: expected Cancelled, got {other:?}"),
        }
        // One step's evaluations at most after the request: the check precedes every step.
        assert!(sys.calls < 60 + 40, "{method}: {} calls", sys.calls);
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

/// y' = 1 before t = 1 and -1 from t = 1 on; records every time handed to rhs.
struct Switch {
    times: Vec<f64>,
}
impl OdeSystem for Switch {
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&mut self, t: f64, _: &[f64], dy: &mut [f64]) {
        self.times.push(t);
        dy[0] = if t < 1.0 { 1.0 } else { -1.0 };
    }
}

#[test]
fn knots_are_hit_exactly() {
    for method in METHODS {
        let mut sys = Switch { times: Vec::new() };
        let t_out = [0.5, 1.0, 1.5, 2.0];
        let (st, out) = ok(
            method,
            &mut sys,
            0.0,
            &[0.0],
            &t_out,
            &[1.0],
            &opts(1e-6, 1e-8),
        );
        for (y, exact) in out.iter().zip([0.5, 1.0, 0.5, 0.0]) {
            assert!(
                (y[0] - exact).abs() < 1e-12,
                "{method}: {} vs {exact}",
                y[0]
            );
        }
        // No step crosses the knot: the first call at t >= 1 is the restart at exactly 1.
        let first_after = sys.times.iter().find(|&&t| t >= 1.0);
        assert_eq!(
            first_after,
            Some(&1.0),
            "{method}: the step restarts at the knot"
        );
        assert!(sys.times.iter().all(|&t| (0.0..=2.0).contains(&t)));
        assert!(st.rejected == 0, "{method}: {st:?}");

        // Without the knot the jump is smeared and steps get rejected.
        let mut sys = Switch { times: Vec::new() };
        let (st2, out2) = ok(
            method,
            &mut sys,
            0.0,
            &[0.0],
            &t_out,
            &[],
            &opts(1e-6, 1e-8),
        );
        assert!(
            st2.rejected > 0 || (out2[3][0]).abs() > 1e-12,
            "{method}: {st2:?}"
        );
    }
}

#[test]
fn knots_outside_the_span_and_repeated_outputs() {
    for method in METHODS {
        let t_out = [0.0, 0.0, 1.0, 1.0, 3.0];
        let knots = [-1.0, 0.0, 1.0, 2.0, 3.0, 7.0];
        let (_, out) = ok(
            method,
            &mut Forced,
            0.0,
            &[2.0],
            &t_out,
            &knots,
            &opts(1e-9, 1e-12),
        );
        assert_eq!(out[0], vec![2.0]);
        assert_eq!(out[1], vec![2.0]);
        assert_eq!(out[2], out[3]);
        for (t, y) in t_out.iter().zip(&out) {
            assert!(
                (y[0] - forced_exact(*t, 2.0)).abs() < 1e-7,
                "{method} at {t}"
            );
        }
        let (st, out) = ok(
            method,
            &mut Forced,
            0.0,
            &[2.0],
            &[],
            &[],
            &Options::default(),
        );
        assert_eq!((st, out.len()), (Stats::default(), 0));
        let (st, out) = ok(
            method,
            &mut Forced,
            0.5,
            &[2.0],
            &[0.5],
            &[],
            &Options::default(),
        );
        assert_eq!((st.steps, out), (0, vec![vec![2.0]]));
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

#[test]
fn workspaces_are_reusable() {
    let p = Problem {
        t0: 0.0,
        y0: &[1.0, 0.0],
        t_out: &[1.0, 2.0],
        knots: &[1.5],
    };
    let o = opts(1e-8, 1e-10);
    let mut a = Vec::new();
    let mut d = Dopri5::new(2);
    let mut r = Radau5::new(2);
    for _ in 0..2 {
        let s1 = d
            .integrate(&mut Oscillator, &p, &o, &mut |_, _, y| a.push(y.to_vec()))
            .unwrap();
        let s2 = r
            .integrate(&mut Oscillator, &p, &o, &mut |_, _, y| a.push(y.to_vec()))
            .unwrap();
        assert!(s1.lu_decompositions == 0 && s2.lu_decompositions > 0);
    }
    assert_eq!(a[0..4], a[4..8]);
    // A workspace of another dimension adapts.
    let mut d1 = Dopri5::new(5);
    d1.integrate(
        &mut Forced,
        &Problem {
            t0: 0.0,
            y0: &[2.0],
            t_out: &[1.0],
            knots: &[],
        },
        &o,
        &mut |_, _, _| {},
    )
    .unwrap();
}

/// y' = -y, but NaN after t = 0.5.
struct NanAfterHalf;
impl OdeSystem for NanAfterHalf {
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) {
        dy[0] = if t > 0.5 { f64::NAN } else { -y[0] };
    }
}

#[test]
fn non_finite_rhs_fails_cleanly() {
    let t_out = linspace(0.0, 1.0, 11);
    for method in METHODS {
        let (res, out) = run(
            method,
            &mut NanAfterHalf,
            0.0,
            &[1.0],
            &t_out,
            &[],
            &opts(1e-6, 1e-8),
        );
        match res {
            Err(AnkleError::Integration {
                time,
                state,
                reason,
            }) => {
                assert_eq!(reason, IntegrationFailure::NonFiniteState, "{method}");
                assert!(
                    time <= 0.5 && time > 0.5 - 1e-6,
                    "{method}: failed at {time}"
                );
                assert!(
                    (state[0] - (-time).exp()).abs() < 1e-5,
                    "{method}: state {state:?}"
                );
                let reached = t_out.iter().filter(|&&t| t <= time).count();
                assert_eq!(
                    out.len(),
                    reached,
                    "{method}: outputs up to the failure only"
                );
            }
            other => panic!("{method}: expected an integration error, got {other:?}"),
        }
    }
}

struct BlowUp;
impl OdeSystem for BlowUp {
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&mut self, _: f64, y: &[f64], dy: &mut [f64]) {
        dy[0] = y[0] * y[0];
    }
}

#[test]
fn blow_up_fails_instead_of_hanging() {
    for method in METHODS {
        let (res, _) = run(
            method,
            &mut BlowUp,
            0.0,
            &[1.0],
            &[0.5, 2.0],
            &[],
            &Options::default(),
        );
        match res {
            Err(AnkleError::Integration { time, reason, .. }) => {
                // The numerical blow-up time differs from 1 by about the tolerance.
                assert!(
                    time > 0.99 && time < 1.001,
                    "{method}: failed at {time} ({reason})"
                );
            }
            other => panic!("{method}: expected an integration error, got {other:?}"),
        }
    }
}

#[test]
fn step_size_floor_h_min_is_enforced() {
    for method in METHODS {
        let o = Options {
            h_min: 1e-3,
            ..Options::default()
        };
        let (res, _) = run(method, &mut BlowUp, 0.0, &[1.0], &[2.0], &[], &o);
        assert!(
            matches!(res, Err(AnkleError::Integration { .. })),
            "{method}: {res:?}"
        );
    }
}

fn input_field(res: Result<Stats, AnkleError>) -> String {
    match res {
        Err(AnkleError::Input { field, .. }) => field,
        other => panic!("expected an input error, got {other:?}"),
    }
}

#[test]
fn invalid_input_is_rejected() {
    let m = Method::Implicit;
    let y0 = [1.0, 0.0];
    let bad = |o: Options| input_field(run(m, &mut Oscillator, 0.0, &y0, &[1.0], &[], &o).0);
    assert_eq!(bad(opts(-1.0, 1e-8)), "rtol");
    assert_eq!(bad(opts(1e-16, 1e-8)), "rtol");
    assert_eq!(bad(opts(f64::INFINITY, 1e-8)), "rtol");
    assert_eq!(bad(opts(1e-6, f64::NAN)), "atol");
    assert_eq!(bad(opts(1e-6, 0.0)), "atol");
    assert_eq!(
        bad(Options {
            h_init: Some(-1.0),
            ..Options::default()
        }),
        "h_init"
    );
    assert_eq!(
        bad(Options {
            h_max: 0.0,
            ..Options::default()
        }),
        "h_max"
    );
    assert_eq!(
        bad(Options {
            h_min: f64::NAN,
            ..Options::default()
        }),
        "h_min"
    );
    assert_eq!(
        bad(Options {
            max_steps: 0,
            ..Options::default()
        }),
        "max_steps"
    );
    assert!(Options::default().validate().is_ok());

    let o = Options::default();
    let field = |t0: f64, y0: &[f64], t_out: &[f64], knots: &[f64]| {
        input_field(run(Method::Rk45, &mut Oscillator, t0, y0, t_out, knots, &o).0)
    };
    assert_eq!(field(0.0, &y0, &[1.0, 0.5], &[]), "t_out[1]");
    assert_eq!(field(0.0, &y0, &[-1.0], &[]), "t_out[0]");
    assert_eq!(field(0.0, &y0, &[f64::NAN], &[]), "t_out[0]");
    assert_eq!(field(0.0, &[1.0], &[1.0], &[]), "y0");
    assert_eq!(field(0.0, &[1.0, f64::NAN], &[1.0], &[]), "y0[1]");
    assert_eq!(field(0.0, &y0, &[1.0], &[0.7, 0.2]), "knots[1]");
    assert_eq!(field(f64::NAN, &y0, &[1.0], &[]), "t0");
}

#[test]
fn method_parsing_and_display() {
    for (s, m) in [
        ("rk45", Method::Rk45),
        ("DOPRI5", Method::Rk45),
        ("implicit", Method::Implicit),
        ("radau5", Method::Implicit),
    ] {
        assert_eq!(s.parse::<Method>().unwrap(), m);
    }
    assert_eq!(Method::Rk45.to_string(), "rk45");
    assert_eq!(Method::Implicit.to_string(), "implicit");
    assert_eq!(
        serde_json::to_string(&Method::Implicit).unwrap(),
        "\"implicit\""
    );
    assert_eq!(
        serde_json::from_str::<Method>("\"rk45\"").unwrap(),
        Method::Rk45
    );
    match "euler".parse::<Method>() {
        Err(AnkleError::Input { field, message }) => {
            assert_eq!(field, "method");
            assert!(
                message.contains("rk45") && message.contains("implicit"),
                "{message}"
            );
        }
        other => panic!("{other:?}"),
    }
    let mut s = Stats {
        steps: 1,
        rhs_evals: 2,
        ..Stats::default()
    };
    s += Stats {
        steps: 3,
        newton_failures: 1,
        ..Stats::default()
    };
    assert_eq!((s.steps, s.rhs_evals, s.newton_failures), (4, 2, 1));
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

/// y' = 1 + 10·max(y − 1, 0) from y(0) = 0: a kink in f at y = 1 (t = 1), and
/// y(t) = 1 + (e^{10(t−1)} − 1)/10 after it. `switch` exposes y − 1 as its switching function.
struct Kink {
    switch: bool,
    ys: Vec<f64>,
}
impl OdeSystem for Kink {
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&mut self, _: f64, y: &[f64], dy: &mut [f64]) {
        self.ys.push(y[0]);
        dy[0] = 1.0 + 10.0 * (y[0] - 1.0).max(0.0);
    }
    fn n_switches(&self) -> usize {
        usize::from(self.switch)
    }
    fn switches(&mut self, _: f64, y: &[f64], s: &mut [f64]) {
        s[0] = y[0] - 1.0;
    }
}

#[test]
fn steps_stop_at_kinks_at_tight_tolerances() {
    let exact = 1.0 + (10f64.exp() - 1.0) / 10.0;
    assert!(locates_kinks(1e-9) && !locates_kinks(1e-5));
    for method in METHODS {
        let mut errors = [0.0; 2];
        for (k, switch) in [true, false].into_iter().enumerate() {
            let mut sys = Kink {
                switch,
                ys: Vec::new(),
            };
            let (st, out) = ok(
                method,
                &mut sys,
                0.0,
                &[0.0],
                &[2.0],
                &[],
                &opts(1e-9, 1e-12),
            );
            errors[k] = (out[0][0] - exact).abs() / exact;
            if switch {
                // A step ended at the kink: the next one starts within 1e-6 past y = 1.
                assert!(
                    sys.ys.iter().any(|y| *y > 1.0 && *y - 1.0 < 1e-6),
                    "{method}: no stop at the kink ({st:?})"
                );
            }
        }
        eprintln!("{method}: relative error located / straddled {errors:?}");
        assert!(
            errors[0] < 1e-8,
            "{method}: error {:.2e} with the kink located",
            errors[0]
        );
        assert!(
            errors[1] > 10.0 * errors[0],
            "{method}: locating the kink should matter here ({errors:?})"
        );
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

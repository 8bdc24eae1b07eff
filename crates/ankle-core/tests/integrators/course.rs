//! Where steps end: input knots, output times, kinks; workspaces reused across runs.

use super::*;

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
fn workspaces_are_reusable() {
    let p = Problem {
        t0: 0.0,
        y0: &[1.0, 0.0],
        t_out: &[1.0, 2.0],
        knots: &[1.5],
        continuous_at_knots: false,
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
            continuous_at_knots: false,
        },
        &o,
        &mut |_, _, _| {},
    )
    .unwrap();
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
        // A third-order method's own global error at rtol 1e-9 is ~10 rtol (measured 1.3e-8
        // located, 2.0e-8 straddled): the kink's share is smaller than for the fifth-order ones.
        let (bound, gain) = if nominal_order(method) < 4.0 {
            (5e-8, 1.2)
        } else {
            (1e-8, 10.0)
        };
        assert!(
            errors[0] < bound,
            "{method}: error {:.2e} with the kink located",
            errors[0]
        );
        assert!(
            errors[1] > gain * errors[0],
            "{method}: locating the kink should matter here ({errors:?})"
        );
    }
}

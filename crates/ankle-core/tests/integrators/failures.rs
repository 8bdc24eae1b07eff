//! Failures and bad input: cancellation, non-finite states, blow-up, the step-size floor,
//! invalid options, method names.

use super::*;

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

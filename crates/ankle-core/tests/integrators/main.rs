//! Behaviour of the DOPRI5 and Radau5 integrators through the public API only.

use ankle_core::experiments::linspace;
use ankle_core::integrate::*;
use ankle_core::{AnkleError, IntegrationFailure};
use nalgebra::{DMatrix, Matrix2, Vector2};
use proptest::prelude::*;

mod accuracy;
mod course;
mod failures;
mod problems;

use problems::*;

const METHODS: [Method; 3] = [Method::Rk45, Method::Rk23, Method::Implicit];

/// The order of a method's propagated solution.
fn nominal_order(method: Method) -> f64 {
    match method {
        Method::Rk23 => 3.0,
        _ => 5.0,
    }
}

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
        continuous_at_knots: false,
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

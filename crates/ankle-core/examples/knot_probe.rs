//! Work and accuracy of random-excitation runs (each muscle's excitation uniform 0-0.5,
//! resampled every 10 ms, 1 s from rest) with and without steps ending at the input knots:
//! `cargo run --release -p ankle-core --example knot_probe [osim] [N] [rk45|rk23|implicit]
//! [stops|free|auto] [rtol ...]`. Per method, tolerance (rtol = atol) and knot policy: median
//! and largest RHS count, median and largest joint-angle error (largest |Δqa|, |Δqs| on the
//! 10 ms grid against Radau at 1e-10 with knot stops, degrees), worst/median, failed runs,
//! wall ms per trajectory (one thread), and the median RHS of the same trajectories with
//! each excitation held at its mean (the constant-input work at that tolerance).
mod common;

use std::time::Instant;

use ankle_core::inputs::Inputs;
use ankle_core::integrate::{KnotStops, Method};
use ankle_core::simulate::{rest_state, simulate, InitialState, SimulationResult};
use ankle_core::Model;
use common::*;

/// Excitations uniform in [0, 0.5] at every 10 ms for 1 s (xorshift, seeded per trajectory).
pub fn random_inputs(m: &Model, seed: u64) -> Inputs {
    let mut s = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
    let mut next = || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    let nm = m.n_muscles();
    let times: Vec<f64> = (0..=100).map(|k| k as f64 * 0.01).collect();
    let excitation = (0..times.len() * nm).map(|_| 0.5 * next()).collect();
    Inputs {
        times,
        n_muscles: nm,
        excitation,
        moment: vec![],
    }
}

/// The same table with each muscle held at its mean excitation.
fn held_at_mean(inp: &Inputs) -> Inputs {
    let (nm, nt) = (inp.n_muscles, inp.times.len());
    let mean: Vec<f64> = (0..nm)
        .map(|c| (0..nt).map(|k| inp.excitation[k * nm + c]).sum::<f64>() / nt as f64)
        .collect();
    Inputs::constant(&mean, [0.0; 3])
}

fn joint_error_deg(r: &SimulationResult, reference: &SimulationResult) -> f64 {
    let e = largest_difference(r, reference, "qa").max(largest_difference(r, reference, "qs"));
    e.to_degrees()
}

fn largest_difference(a: &SimulationResult, b: &SimulationResult, c: &str) -> f64 {
    let (x, y) = (a.column(c).unwrap(), b.column(c).unwrap());
    x.iter()
        .zip(y)
        .fold(0.0, |m: f64, (p, q)| m.max((p - q).abs()))
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    if v.is_empty() {
        f64::NAN
    } else {
        v[v.len() / 2]
    }
}

// Long: a measurement script read top to bottom (arguments, runs, the table it prints).
fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let osim = args.iter().any(|a| a == "osim");
    let n: usize = args
        .iter()
        .find_map(|a| a.parse::<usize>().ok())
        .unwrap_or(20);
    let rtols: Vec<f64> = args
        .iter()
        .filter(|a| a.contains('e') || a.contains('.'))
        .filter_map(|a| a.parse().ok())
        .collect();
    let rtols = if rtols.is_empty() {
        vec![1e-1, 1e-2, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8]
    } else {
        rtols
    };
    let methods: Vec<Method> = [Method::Rk45, Method::Rk23, Method::Implicit]
        .into_iter()
        .filter(|m| {
            !args.iter().any(|a| a.parse::<Method>().is_ok()) || args.contains(&m.to_string())
        })
        .collect();
    let policies: Vec<KnotStops> = [
        ("stops", KnotStops::Always),
        ("free", KnotStops::Never),
        ("auto", KnotStops::Auto),
    ]
    .into_iter()
    .filter(|(name, _)| {
        args.iter().any(|a| a == name)
            || (!args
                .iter()
                .any(|a| a == "stops" || a == "free" || a == "auto")
                && *name != "auto")
    })
    .map(|(_, p)| p)
    .collect();
    let (m, _) = benchmark_model(osim);
    let t: Vec<f64> = (0..=100).map(|k| k as f64 * 0.01).collect();
    let inputs: Vec<Inputs> = (0..n as u64).map(|s| random_inputs(&m, s + 1)).collect();
    let starts: Vec<Vec<f64>> = inputs
        .iter()
        .map(|inp| rest_state(&m, inp, 0.0, [0.0, 0.0]).unwrap())
        .collect();
    let run = |method, tol: f64, stops, k: usize, inp: &Inputs| {
        let mut o = options(method, tol, tol, InitialState::Given(starts[k].clone()));
        o.integrator.knot_stops = stops;
        simulate(&m, inp, &t, &o)
    };
    let refs: Vec<SimulationResult> = (0..n)
        .map(|k| run(Method::Implicit, 1e-10, KnotStops::Always, k, &inputs[k]).unwrap())
        .collect();
    println!(
        "{} model, {n} trajectories; error: largest joint-angle difference (deg) vs Radau 1e-10",
        if osim { "gait2392" } else { "default" }
    );
    println!("method   rtol   knots | RHS med   max | err med    max      worst/med | fail | ms/traj | const RHS");
    for &method in &methods {
        for &tol in &rtols {
            for &stops in &policies {
                let (mut rhs, mut errs, mut fail) = (Vec::new(), Vec::new(), 0);
                let clock = Instant::now();
                for (k, inp) in inputs.iter().enumerate() {
                    match run(method, tol, stops, k, inp) {
                        Ok(r) => {
                            rhs.push(r.stats.rhs_evals as f64);
                            errs.push(joint_error_deg(&r, &refs[k]));
                        }
                        Err(e) => {
                            if fail == 0 {
                                eprintln!("{method} {tol:e}: {e}");
                            }
                            fail += 1
                        }
                    }
                }
                let ms = clock.elapsed().as_secs_f64() * 1e3 / n as f64;
                let mut constant: Vec<f64> = inputs
                    .iter()
                    .enumerate()
                    .filter_map(|(k, inp)| run(method, tol, stops, k, &held_at_mean(inp)).ok())
                    .map(|r| r.stats.rhs_evals as f64)
                    .collect();
                let (rmax, emax) = (
                    rhs.iter().fold(0.0f64, |a, &b| a.max(b)),
                    errs.iter().fold(0.0f64, |a, &b| a.max(b)),
                );
                let (rmed, emed) = (median(&mut rhs), median(&mut errs));
                println!(
                    "{method:8} {tol:5.0e} {:6} | {rmed:7.0} {rmax:7.0} | {emed:8.2e} {emax:8.2e} {:6.1} | {fail:4} | {ms:7.3} | {:7.0}",
                    format!("{stops:?}").to_lowercase(),
                    emax / emed,
                    median(&mut constant)
                );
            }
        }
    }
}

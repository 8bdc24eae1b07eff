//! Work and global error (largest |qa − reference| on a 0.1 s grid, reference: Radau5 at
//! 1e-11) of one simulated second of case (b), TA 0.5 from rest, with both integrators:
//! `cargo run --release -p ankle-core --example accuracy_probe [rtol] [atol] [spread]`; with
//! `OSIM=1` on the imported gait2392 ankle (others at 0.01) instead of the default model.
//! `spread`: the implicit method only, over ten TA levels 0.3-0.7 (median and largest error,
//! total RHS), since one run's error moves by an order of magnitude with its step sequence,
//! and the largest error of any output column relative to that column's largest value (the
//! muscles' forces can move where qa does not).
mod common;

use ankle_core::integrate::Method;
use ankle_core::simulate::{simulate, InitialState, SimulationResult};
use common::*;

fn main() {
    let spread = std::env::args().any(|a| a == "spread");
    let a: Vec<f64> = std::env::args()
        .skip(1)
        .filter_map(|s| s.parse().ok())
        .collect();
    let (rtol, atol) = (
        a.first().copied().unwrap_or(1e-5),
        a.get(1).copied().unwrap_or(1e-5),
    );
    let (m, rest) = benchmark_model(std::env::var_os("OSIM").is_some());
    let t = one_second();
    let levels: Vec<f64> = if spread {
        (0..10).map(|k| 0.3 + 0.4 * k as f64 / 9.0).collect()
    } else {
        vec![0.5]
    };
    let methods: &[Method] = if spread {
        &[Method::Implicit]
    } else {
        &[Method::Implicit, Method::Rk45]
    };
    for &method in methods {
        let (mut errs, mut worst, mut rhs) = (Vec::new(), Vec::new(), 0);
        for &ta in &levels {
            let (x0, inputs) = case_b(&m, rest, ta);
            let run = |method, rtol, atol| {
                let o = options(method, rtol, atol, InitialState::Given(x0.clone()));
                simulate(&m, &inputs, &t, &o).unwrap()
            };
            let reference = run(Method::Implicit, 1e-11, 1e-11);
            let r = run(method, rtol, atol);
            let err = largest_difference(&r, &reference, "qa");
            // qa alone hides the muscles: also every column, relative to its largest value.
            worst.push(
                r.columns
                    .iter()
                    .map(|c| {
                        let scale = reference
                            .column(c)
                            .unwrap()
                            .iter()
                            .fold(0.0, |s: f64, v| s.max(v.abs()));
                        (
                            largest_difference(&r, &reference, c) / scale.max(1e-12),
                            c.clone(),
                        )
                    })
                    .max_by(|a, b| a.0.total_cmp(&b.0))
                    .unwrap(),
            );
            if !spread {
                println!("{method}: max |qa - ref| = {err:.2e} rad; {:?}", r.stats);
            }
            errs.push(err);
            rhs += r.stats.rhs_evals;
        }
        if spread {
            errs.sort_by(f64::total_cmp);
            worst.sort_by(|a, b| a.0.total_cmp(&b.0));
            println!(
                "{method} rtol {rtol:e} atol {atol:e}: |qa - ref| median {:.2e}, max {:.2e} rad over {} runs; {rhs} RHS",
                errs[errs.len() / 2],
                errs[errs.len() - 1],
                errs.len()
            );
            println!(
                "  worst column / its largest value: median {:.2e}, max {:.2e} ({})",
                worst[worst.len() / 2].0,
                worst[worst.len() - 1].0,
                worst[worst.len() - 1].1
            );
        }
    }
}

/// Largest |a − b| of one output column over the output times.
fn largest_difference(a: &SimulationResult, b: &SimulationResult, column: &str) -> f64 {
    let (x, y) = (a.column(column).unwrap(), b.column(column).unwrap());
    x.iter()
        .zip(&y)
        .map(|(p, q)| (p - q).abs())
        .fold(0.0, f64::max)
}

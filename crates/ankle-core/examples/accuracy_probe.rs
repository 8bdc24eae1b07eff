//! Work and global error (largest |qa − reference| on a 0.1 s grid, reference: Radau5 at
//! 1e-11) of one simulated second of case (b), TA 0.5 from rest, with both integrators:
//! `cargo run --release -p ankle-core --example accuracy_probe [rtol] [atol] [spread]`; with
//! `OSIM=1` on the imported gait2392 ankle (others at 0.01) instead of the default model.
//! `spread`: the implicit method only, over ten TA levels 0.3-0.7 (median and largest error,
//! total RHS), since one run's error moves by an order of magnitude with its step sequence.
mod common;

use ankle_core::integrate::Method;
use ankle_core::simulate::{simulate, InitialState};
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
        let (mut errs, mut rhs) = (Vec::new(), 0);
        for &ta in &levels {
            let (x0, inputs) = case_b(&m, rest, ta);
            let run = |method, rtol, atol| {
                let o = options(method, rtol, atol, InitialState::Given(x0.clone()));
                simulate(&m, &inputs, &t, &o).unwrap()
            };
            let qa_ref = run(Method::Implicit, 1e-11, 1e-11).column("qa").unwrap();
            let r = run(method, rtol, atol);
            let qa = r.column("qa").unwrap();
            let err = qa
                .iter()
                .zip(&qa_ref)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            if !spread {
                println!("{method}: max |qa - ref| = {err:.2e} rad; {:?}", r.stats);
            }
            errs.push(err);
            rhs += r.stats.rhs_evals;
        }
        if spread {
            errs.sort_by(f64::total_cmp);
            println!(
                "{method} rtol {rtol:e} atol {atol:e}: |qa - ref| median {:.2e}, max {:.2e} rad over {} runs; {rhs} RHS",
                errs[errs.len() / 2],
                errs[errs.len() - 1],
                errs.len()
            );
        }
    }
}

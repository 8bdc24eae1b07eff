//! Work and global error (largest |qa − reference| on a 0.1 s grid, reference: Radau5 at
//! 1e-11) of one simulated second of case (b), TA 0.5 from rest, with both integrators:
//! `cargo run --release -p ankle-core --example accuracy_probe [rtol] [atol]`; with `OSIM=1`
//! on the imported gait2392 ankle (others at 0.01) instead of the default model.
mod common;

use ankle_core::integrate::Method;
use ankle_core::simulate::{simulate, InitialState};
use common::*;

fn main() {
    let a: Vec<f64> = std::env::args()
        .skip(1)
        .map(|s| s.parse().unwrap())
        .collect();
    let (rtol, atol) = (
        a.first().copied().unwrap_or(1e-5),
        a.get(1).copied().unwrap_or(1e-5),
    );
    let (m, rest) = benchmark_model(std::env::var_os("OSIM").is_some());
    let (x0, inputs) = case_b(&m, rest, 0.5);
    let t = one_second();
    let run = |method, rtol, atol| {
        let o = options(method, rtol, atol, InitialState::Given(x0.clone()));
        simulate(&m, &inputs, &t, &o).unwrap()
    };
    let qa_ref = run(Method::Implicit, 1e-11, 1e-11).column("qa").unwrap();
    for method in [Method::Implicit, Method::Rk45] {
        let r = run(method, rtol, atol);
        let qa = r.column("qa").unwrap();
        let err = qa
            .iter()
            .zip(&qa_ref)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        println!("{method}: max |qa - ref| = {err:.2e} rad; {:?}", r.stats);
    }
}

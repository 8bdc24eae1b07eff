//! Hash of every output bit of forward and prescribed runs, both methods, default and imported
//! gait2392, rtol 1e-5 and 1e-6: a refactor meant to be bit-identical prints the same lines
//! before and after (`cargo run --release -p ankle-core --example out_hash`).
mod common;

use ankle_core::inputs::Inputs;
use ankle_core::integrate::Method;
use ankle_core::simulate::{prescribe, simulate, InitialState};
use common::*;
use std::hash::{Hash, Hasher};
fn h(v: &[f64]) -> u64 {
    let mut s = std::collections::hash_map::DefaultHasher::new();
    for x in v {
        x.to_bits().hash(&mut s);
    }
    s.finish()
}
fn main() {
    for osim in [false, true] {
        let (m, rest) = benchmark_model(osim);
        for method in [Method::Implicit, Method::Rk45] {
            for rtol in [1e-5, 1e-6] {
                let (x0, inputs) = case_b(&m, rest, 0.5);
                let t: Vec<f64> = (0..=100).map(|k| k as f64 * 0.01).collect();
                let o = options(method, rtol, rtol, InitialState::Given(x0));
                let r = simulate(&m, &inputs, &t, &o).unwrap();
                let mo = sweep();
                let p = prescribe(
                    &m,
                    &mo,
                    &Inputs::none(m.n_muscles()),
                    &mo.times,
                    &options(method, rtol, rtol, InitialState::Equilibrium { q: None }),
                )
                .unwrap();
                println!("osim {osim} {method} {rtol:e}: forward {:016x} steps {} | prescribe {:016x} steps {}", h(&r.data), r.stats.steps, h(&p.data), p.stats.steps);
            }
        }
    }
}

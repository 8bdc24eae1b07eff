//! Ten runs of one simulated second of benchmark case (b) (tibialis anterior excitation 0.5
//! from rest, implicit, rtol = atol = 1e-5) for load-independent instruction counts:
//! `valgrind --tool=callgrind target/release/examples/case_b_loop [osim] [spread | criterion]`
//! (`osim`: the imported gait2392 ankle of the OpenSim benchmark, others at 0.01; else the
//! default model; `spread`: TA excitations 0.3 to 0.7 instead of ten times 0.5, since an
//! adaptive step count moves by ~10 % with any small change of the problem; `criterion`: the
//! criterion bench's `one_second/tib_ant_0.5/implicit/atol1e-5`, i.e. from the equilibrium at
//! neutral with TA already excited, reported every 0.01 s). `REPS=N` runs N instead of ten (for
//! `perf record` / `perf stat`, whose samples want a longer run).
mod common;

use ankle_core::inputs::Inputs;
use ankle_core::integrate::{Method, Stats};
use ankle_core::simulate::{simulate, InitialState};
use common::*;

fn main() {
    let spread = std::env::args().any(|a| a == "spread");
    let criterion = std::env::args().any(|a| a == "criterion");
    let (m, rest) = benchmark_model(std::env::args().any(|a| a == "osim"));
    let mut stats = Stats::default();
    let reps: usize = std::env::var("REPS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(10);
    for k in 0..reps {
        let ta = if spread {
            0.3 + 0.4 * (k % 10) as f64 / 9.0
        } else {
            0.5
        };
        let r = if criterion {
            let mut u = vec![0.0; m.n_muscles()];
            u[m.muscle_index("tib_ant").unwrap()] = ta;
            let inputs = Inputs::constant(&u, [0.0; 3]);
            let t: Vec<f64> = (0..=100).map(|k| k as f64 * 0.01).collect();
            let initial = InitialState::Equilibrium {
                q: Some([0.0, 0.0]),
            };
            let o = options(Method::Implicit, 1e-5, 1e-5, initial);
            simulate(&m, &inputs, &t, &o).unwrap()
        } else {
            let (x0, inputs) = case_b(&m, rest, ta);
            let o = options(Method::Implicit, 1e-5, 1e-5, InitialState::Given(x0));
            simulate(&m, &inputs, &one_second(), &o).unwrap()
        };
        stats += r.stats;
    }
    println!("totals of ten runs: {stats:?}");
}

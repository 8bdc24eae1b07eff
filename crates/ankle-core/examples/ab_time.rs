//! Median wall time of one simulated second: default model case b (implicit, rtol = atol =
//! 1e-5), imported gait2392 case b and case c (7 s sweep), 31 runs each. For a before/after
//! comparison build it in a worktree of the older commit too and run the two binaries
//! alternately (the shared machine's speed changes by up to 1.5× from minute to minute).
mod common;

use ankle_core::inputs::Inputs;
use ankle_core::integrate::Method;
use ankle_core::simulate::{prescribe, simulate, InitialState};
use common::*;

/// Median of 31 timed calls after a warm-up (ms).
fn time(f: &mut dyn FnMut()) -> f64 {
    f();
    let mut v: Vec<f64> = (0..31)
        .map(|_| {
            let t0 = std::time::Instant::now();
            f();
            t0.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let t = one_second();
    for (name, osim) in [("default b", false), ("osim b", true)] {
        let (m, rest) = benchmark_model(osim);
        let (x0, inputs) = case_b(&m, rest, 0.5);
        let o = options(Method::Implicit, 1e-5, 1e-5, InitialState::Given(x0));
        let ms = time(&mut || {
            simulate(&m, &inputs, &t, &o).unwrap();
        });
        print!("{name}: {ms:.3} ms  ");
    }
    let (m, rest) = benchmark_model(true);
    let motion = sweep();
    let inputs = Inputs::constant(&vec![rest; m.n_muscles()], [0.0; 3]);
    let o = options(
        Method::Implicit,
        1e-5,
        1e-5,
        InitialState::Equilibrium { q: None },
    );
    let ms = time(&mut || {
        prescribe(&m, &motion, &inputs, &motion.times, &o).unwrap();
    });
    println!("osim c (per s): {:.3} ms", ms / 7.0);
}

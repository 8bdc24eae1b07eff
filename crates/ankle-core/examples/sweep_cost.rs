//! Case (c), the 10 deg/s prescribed sweep, five times (instruction counts under callgrind).
mod common;
use ankle_core::inputs::Inputs;
use ankle_core::integrate::Method;
use ankle_core::simulate::{prescribe, InitialState};
use common::*;
fn main() {
    let (m, _) = benchmark_model(false);
    let mo = sweep();
    for _ in 0..5 {
        let o = options(
            Method::Implicit,
            1e-5,
            1e-5,
            InitialState::Equilibrium { q: None },
        );
        std::hint::black_box(
            prescribe(&m, &mo, &Inputs::none(m.n_muscles()), &mo.times, &o).unwrap(),
        );
    }
}

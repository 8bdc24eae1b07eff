//! Solver statistics and wall time for one simulated second of the two benchmark cases:
//! `cargo run --release -p ankle-core --example solver_stats`
use ankle_core::inputs::Inputs;
use ankle_core::integrate::{Method, Options};
use ankle_core::simulate::{simulate, InitialState, SimulationOptions};
use ankle_core::Model;
fn main() {
    let m = Model::default_model();
    let mut u = vec![0.0; m.n_muscles()];
    u[m.muscle_index("tib_ant").unwrap()] = 0.5;
    let t: Vec<f64> = (0..=100).map(|k| k as f64 * 0.01).collect();
    for (name, inp, q0) in [
        (
            "passive",
            Inputs::none(m.n_muscles()),
            [-std::f64::consts::FRAC_PI_6, 0.0],
        ),
        ("ta", Inputs::constant(&u, [0.0; 3]), [0.0, 0.0]),
    ] {
        for method in [Method::Implicit, Method::Rk45] {
            let o = SimulationOptions {
                method,
                integrator: Options {
                    rtol: 1e-5,
                    atol: 1e-7,
                    ..Default::default()
                },
                initial: InitialState::Equilibrium { q: Some(q0) },
                ..SimulationOptions::default()
            };
            let t0 = std::time::Instant::now();
            let r = simulate(&m, &inp, &t, &o).unwrap();
            println!("{name} {method} {:?} {:?}", t0.elapsed(), r.stats);
        }
    }
}
